//! One robot's PSO adapter as a ROS 2 node: see [`pso_adapter::node`].

fn main() -> std::process::ExitCode {
    pso_adapter::node::main()
}
