//! One e-puck's search controller as a ROS 2 node: see [`epuck_search::node`].

fn main() -> std::process::ExitCode {
    epuck_search::node::main()
}
