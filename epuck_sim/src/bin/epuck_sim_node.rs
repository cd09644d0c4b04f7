//! The e-puck simulator as a ROS 2 node: see [`epuck_sim::node`].

fn main() -> std::process::ExitCode {
    epuck_sim::node::main()
}
