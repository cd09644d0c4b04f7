//! The simulator as a ROS 2 node (cargo feature `ros`, binary `epuck_sim_node`).
//!
//! The node owns the [`World`](crate::World) and the clock. It has the shape of every node
//! of the project: flags, the experiment's part and the checked settings in [`settings`],
//! everything that needs no DDS in [`core`] (world state → messages, the stepping
//! protocol's bookkeeping, the experiment clock, who reads what), and the DDS loop in
//! [`dds`] (ros2-client 0.12 over rustdds, one node `/epuck_sim`).
//!
//! # Topics
//!
//! Robot `i` lives under the namespace `/<prefix>_<i>` (`--namespace-prefix`, default
//! `epuck`, so `/epuck_7`), with the relative names of the cyberbotics `epuck_ros2` driver
//! where it has a topic for the same thing, so a real e-puck can take a simulated robot's
//! place:
//!
//! | topic | type | direction | content |
//! | --- | --- | --- | --- |
//! | `/clock` | rosgraph_msgs/Clock | out | sim time of the current step |
//! | `/swarm/status` | epuck_interfaces/SwarmStatus | out | iteration, evaluation, targets found (group fitness), sim time, real-time factor |
//! | `/swarm/unresponsive_robots` | epuck_interfaces/UnresponsiveRobots | out | the robots no longer waited for in lockstep (no command for `--give-up-after-steps` steps; they stand still), on every change; reliable, transient local |
//! | `/swarm/markers` | visualization_msgs/MarkerArray | out, 10 Hz wall | arena, robots, headings, targets (frame `odom`) |
//! | `/tf` | tf2_msgs/TFMessage | out | every robot's `odom → <ns>/base_link` at its `odom` pose, one message per step (while read) |
//! | `/tf_static` | tf2_msgs/TFMessage | out, latched | every robot's `<ns>/base_link → <ns>/ps0..ps7` at the IR sensors' mounts (transient local, once) |
//! | `<ns>/odom` | nav_msgs/Odometry | out | ground-truth pose in frame `odom` (the arena), body twist, child frame `<ns>/base_link` |
//! | `<ns>/intensity` | sensor_msgs/Illuminance | out | `illuminance` = perceived emission intensity (§4.1) |
//! | `<ns>/ps0`..`ps7` | sensor_msgs/Range | out | IR proximity as a distance from the sensor (INFRARED; `+inf` = nothing in range) |
//! | `<ns>/relative_localisation` | epuck_interfaces/RelativeLocalisation | out | every other robot within the board's range: id, range, bearing, shared intensity, reported best place |
//! | `<ns>/observation` | epuck_interfaces/Observation | out | all of the above in one message, unrounded (raw IR values): what a search node reads |
//! | `<ns>/cmd_vel` | geometry_msgs/Twist | in | `linear.x`, `angular.z`; non-finite commands rejected |
//!
//! Every message of a step carries the step's sim time as its stamp, and every `frame_id`
//! is in the TF tree (REP 105, one tree for the swarm, robots told apart by the frame
//! prefix `<ns>/` without the leading `/`: `odom` → `epuck_7/base_link` → `epuck_7/ps3`;
//! [`core::convert`]). A per-robot topic is
//! written only while discovery shows a reader for it (checked every 100 ms; a new reader
//! misses at most that much), because writing 600 unread topics per step costs the loop
//! more than the world does; `--publish-unread` writes them all.
//!
//! # QoS
//!
//! Writers: reliable, volatile, keep last 10 ([`dds::writer_qos`]). A reliable writer serves
//! rclpy subscribers with the default profile (reliable) and sensor-data ones (best effort)
//! alike. Reader (`cmd_vel`): reliable, volatile, keep last 10 ([`dds::reader_qos`]),
//! matching rclpy's default publisher; a best-effort `cmd_vel` publisher does not match
//! (unless `--best-effort-commands`).
//!
//! # Stepping
//!
//! *Lockstep* (default): publish step k; wait until every robot with a controller has sent
//! a command after that publish (DDS source timestamp; `--answers-by arrival` for
//! controllers whose clocks are not synchronised with ours), or until `--lockstep-timeout-ms`
//! (200 ms); step with the latest commands (late robots keep their last one, robots that
//! never sent one stand still); repeat. A robot has a controller when discovery shows a
//! reliable Twist writer on its `cmd_vel` or it has sent a command; one that misses
//! `--give-up-after-steps` (5) steps in a row is no longer waited for until it sends again.
//! So a partly driven swarm runs as fast as its controllers, and a vanished controller
//! costs five timeouts once. `--wait-for-robots N` holds step 0 until N robots are
//! connected (a controller, and a reader on `odom`).
//! *Real time*: step every `control_step_s / --rate` wall seconds with the latest commands.
//!
//! Input: a `cmd_vel` with a non-finite `linear.x` or `angular.z` is rejected (the robot
//! keeps its last valid command; the rejection still counts as the robot's answer); a
//! sample that does not decode as a Twist is dropped and is no answer. Both are counted and
//! the first ten of each (then every 1000th) are logged; nothing a peer sends can stop the
//! node.
//!
//! # Parameters and log
//!
//! Every setting is a read-only ROS parameter ([`Settings::ros_parameters`]: `world.*`,
//! `scenario.*`, `options.*`, ...), served by `epuck_interfaces::ros_params`; records go to
//! stderr and `/rosout` (`epuck_interfaces::ros_log`, `--ros-args --log-level`): a robot
//! lost (warn) or rejoined (info), phase switches, rejected commands.
//! `ROS_DOMAIN_ID` is read from the environment (ros2-client does not).
//!
//! Scenario phases switch and (with `between_evaluations = "respawn"`) robots are placed
//! again at evaluation boundaries counted in steps, as in the in-process run
//! ([`core::session`]).

pub mod core;
pub mod dds;
pub mod settings;

use std::process::ExitCode;

pub use core::{RobotEvent, Summary};
pub use settings::{Args, NODE_NAME, Options, Settings};

/// The binary's entry point: flags, experiment file and `ROS_DOMAIN_ID`, then the loop.
pub fn main() -> ExitCode {
    epuck_interfaces::dds::node_main(|context, settings: Settings, stop| {
        dds::run(context, settings, stop, None)
    })
}
