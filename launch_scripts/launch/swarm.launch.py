"""The adaptive search swarm for `ros2 launch launch_scripts swarm.launch.py`.

The same nodes as `swarm launch --processes per-robot` (a process per node here):
`/epuck_sim` (epuck_sim_node), and per robot i, in the namespace /epuck_<i>, the search
node `epuck_search` (epuck_search_node) and the PSO adapter `pso_adapter`
(pso_adapter_node). Every node reads the same experiment file (`config:=`, the format of
`swarm config`; empty = the paper's defaults) with the same overrides (robots, iterations,
master seed), so the run is the one `swarm launch` and `swarm adapt` make with that file. The search nodes' initial ROS
parameters come from config/search_params.yaml (the adapters replace them at the first
evaluation). A test (launch_scripts/tests/launch_files.rs) checks that this file names the
launcher's executables, node names, namespaces, flags and parameters.

    ros2 launch launch_scripts swarm.launch.py robots:=50 iterations:=100 seed:=1

`swarm launch` also writes iterations.csv; with this file, record the run with
`swarm record --out BAG` (a rosbag2 MCAP bag of every topic, in sim time) or
`ros2 bag record -s mcap`, and play a bag back with `swarm replay BAG`.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# Robot i lives in /<NAMESPACE_PREFIX>_<i> (launch_scripts::launch::plan::NAMESPACE_PREFIX).
NAMESPACE_PREFIX = "epuck"


def robot_nodes(context):
    robots = int(LaunchConfiguration("robots").perform(context))
    iterations = LaunchConfiguration("iterations").perform(context)
    seed = LaunchConfiguration("seed").perform(context)
    config = LaunchConfiguration("config").perform(context)
    params = LaunchConfiguration("search_params").perform(context)
    # Every node reads the same experiment: the file and the same overrides.
    experiment = (["--config", config] if config else []) + [
        "--robots", str(robots), "--iterations", iterations, "--seed", seed]
    nodes = [
        Node(package="epuck_sim", executable="epuck_sim_node", name="epuck_sim",
             arguments=["--wait-for-robots", str(robots),
                        "--wait-for-readers", "observation:2"] + experiment,
             output="screen"),
    ]
    for i in range(robots):
        ns = "/%s_%d" % (NAMESPACE_PREFIX, i)
        nodes.append(
            Node(package="epuck_search", executable="epuck_search_node", name="epuck_search",
                 namespace=ns,
                 arguments=["--robot-id", str(i)] + experiment,
                 parameters=[params]))
        nodes.append(
            Node(package="pso_adapter", executable="pso_adapter_node", name="pso_adapter",
                 namespace=ns,
                 arguments=["--robot-id", str(i), "--fitness-from", "observation"]
                 + experiment))
    return nodes


def generate_launch_description():
    share = get_package_share_directory("launch_scripts")
    return LaunchDescription([
        DeclareLaunchArgument("robots", default_value="50",
                              description="swarm size (one particle per robot, paper 4.1)"),
        DeclareLaunchArgument("iterations", default_value="100",
                              description="PSO iterations of two evaluations each"),
        DeclareLaunchArgument("seed", default_value="1", description="master seed"),
        DeclareLaunchArgument("config", default_value="",
                              description="experiment TOML (swarm config); empty = defaults"),
        DeclareLaunchArgument("search_params",
                              default_value=os.path.join(share, "config", "search_params.yaml"),
                              description="initial ROS parameters of the search nodes"),
        OpaqueFunction(function=robot_nodes),
    ])
