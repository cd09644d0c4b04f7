"""Real e-pucks instead of the simulator: `ros2 launch launch_scripts real_robots.launch.py`.

Per robot i, in the namespace /epuck_<i> where its driver (cyberbotics epuck_ros2, with
`odom`, `ps0`..`ps7`, `cmd_vel` relative to the namespace) already runs: the relay
`observation_relay` (epuck_relay_node), which assembles the search node's `observation`
from the driver's topics, the intensity topic (`intensity_topic:=`, sensor_msgs/Illuminance)
and, if present, `relative_localisation`; the search node `epuck_search` and the PSO adapter
`pso_adapter`, exactly as in swarm.launch.py. No simulator, so no /clock and no
/swarm/status: time is the driver's stamps, evaluations are `evaluation_s` of them.
A test (launch_scripts/tests/launch_files.rs) checks the executables, names, namespaces,
flags and parameters against the binaries and against swarm.launch.py.

    ros2 launch launch_scripts real_robots.launch.py robots:=5 seed:=1 intensity_topic:=ls0

`origins:=` gives each robot's odometry frame in the arena as "x,y,heading;x,y,heading;..."
(metres, radians; default: every robot at 0,0,0).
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
    seed = LaunchConfiguration("seed").perform(context)
    config = LaunchConfiguration("config").perform(context)
    params = LaunchConfiguration("search_params").perform(context)
    intensity = LaunchConfiguration("intensity_topic").perform(context)
    origins = [o for o in LaunchConfiguration("origins").perform(context).split(";") if o]
    if origins and len(origins) != robots:
        raise RuntimeError("origins:= needs one x,y,heading per robot (%d), got %d"
                           % (robots, len(origins)))
    # Every node reads the same experiment: the file and the same overrides.
    experiment = (["--config", config] if config else []) + [
        "--robots", str(robots), "--seed", seed]
    nodes = []
    for i in range(robots):
        ns = "/%s_%d" % (NAMESPACE_PREFIX, i)
        origin = origins[i] if origins else "0,0,0"
        nodes.append(
            Node(package="epuck_sim", executable="epuck_relay_node", name="observation_relay",
                 namespace=ns,
                 arguments=["--robot-id", str(i), "--intensity-topic", intensity,
                            "--odom-origin", origin] + experiment))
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
        DeclareLaunchArgument("seed", default_value="1", description="master seed"),
        DeclareLaunchArgument("config", default_value="",
                              description="experiment TOML (swarm config); empty = defaults"),
        DeclareLaunchArgument("search_params",
                              default_value=os.path.join(share, "config", "search_params.yaml"),
                              description="initial ROS parameters of the search nodes"),
        DeclareLaunchArgument("intensity_topic", default_value="intensity",
                              description="sensor_msgs/Illuminance topic with the target signal"),
        DeclareLaunchArgument("origins", default_value="",
                              description="each robot's odometry origin: x,y,heading;..."),
        OpaqueFunction(function=robot_nodes),
    ])
