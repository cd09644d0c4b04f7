//! An e-puck driver's topics to the search node's `observation`: see [`epuck_sim::relay`].

fn main() -> std::process::ExitCode {
    epuck_sim::relay::main()
}
