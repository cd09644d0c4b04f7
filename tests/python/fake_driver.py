"""Play a real e-puck driver (cyberbotics epuck_ros2) for one robot and watch what our relay
and search node make of it (the swap-in path for real robots).

Publishes, every --period seconds of wall time and stamped with the node's clock:
<ns>/ps0..ps7 (sensor_msgs/Range, INFRARED: ps1 at --near metres, the others +inf, nothing
in range), <ns>/intensity (sensor_msgs/Illuminance = --intensity) and then <ns>/odom
(nav_msgs/Odometry, x = 0.01 * k, y = 0.2, yaw = 0.3), with the sensor-data QoS (best
effort) a driver uses. Publishing starts once the relay and the search node are
discovered. After --nan-odom-at messages one odometry message has a NaN
position. Subscribes <ns>/observation (epuck_interfaces/Observation) and <ns>/cmd_vel
(geometry_msgs/Twist), /tf and /tf_static (tf2_msgs/TFMessage, with tf2_ros's listener QoS)
and prints one JSON line: the odometry sent (stamp -> x), the observations received (stamp,
pose, intensity, proximity), the commands and the transforms received. Exit 0
once --observations observations and as many commands have arrived and the NaN odometry
has been sent, 2 on a timeout.

Run inside the private network namespace, through bin/ros-env (epuck_interfaces, tf2_msgs):
tools/netns-run .venv-ros/bin/ros-env python ...
"""

import argparse
import json
import math
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from epuck_interfaces.msg import Observation
from tf2_msgs.msg import TFMessage
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Illuminance, Range


def stamp_ns(t):
    return t.sec * 1_000_000_000 + t.nanosec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/epuck_2")
    ap.add_argument("--period", type=float, default=0.05)
    ap.add_argument("--near", type=float, default=0.03)
    ap.add_argument("--intensity", type=float, default=42.0)
    ap.add_argument("--nan-odom-at", type=int, default=10)
    ap.add_argument("--observations", type=int, default=20)
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("fake_epuck_driver")
    qos = qos_profile_sensor_data
    ps = [node.create_publisher(Range, f"{args.ns}/ps{k}", qos) for k in range(8)]
    light = node.create_publisher(Illuminance, f"{args.ns}/intensity", qos)
    odom = node.create_publisher(Odometry, f"{args.ns}/odom", qos)
    sent, observations, commands = {}, [], []

    def on_observation(m):
        observations.append({
            "stamp_ns": stamp_ns(m.header.stamp), "frame": m.header.frame_id,
            "x": m.x_m, "y": m.y_m, "heading": m.heading_rad,
            "intensity": m.intensity, "proximity": list(m.proximity),
            "neighbours": len(m.neighbours),
        })

    def on_cmd(m):
        commands.append([m.linear.x, m.angular.z])

    node.create_subscription(Observation, f"{args.ns}/observation", on_observation, 10)
    node.create_subscription(Twist, f"{args.ns}/cmd_vel", on_cmd, 10)
    tf, tf_static = [], []

    def transforms(into):
        def on_tf(m):
            for t in m.transforms:
                r = t.transform.rotation
                into.append({
                    "parent": t.header.frame_id, "child": t.child_frame_id,
                    "stamp_ns": stamp_ns(t.header.stamp),
                    "x": t.transform.translation.x, "y": t.transform.translation.y,
                    "yaw": math.atan2(2.0 * (r.w * r.z + r.x * r.y), 1.0 - 2.0 * (r.y * r.y + r.z * r.z)),
                })
        return on_tf

    # tf2_ros's TransformListener QoS: /tf reliable, depth 100; /tf_static latched.
    node.create_subscription(TFMessage, "/tf", transforms(tf), 100)
    node.create_subscription(TFMessage, "/tf_static", transforms(tf_static), QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))

    # Publish only once the relay and the search node are discovered (and give their side
    # of discovery a moment), so that the NaN odometry is not lost before the match.
    start = time.monotonic()
    while time.monotonic() - start < args.timeout and not (
            odom.get_subscription_count() >= 1 and ps[7].get_subscription_count() >= 1
            and node.count_publishers(f"{args.ns}/observation") >= 1
            and node.count_publishers(f"{args.ns}/cmd_vel") >= 1):
        rclpy.spin_once(node, timeout_sec=0.05)
    matched_after_s = time.monotonic() - start
    time.sleep(0.5)
    k = 0
    next_at = time.monotonic()
    while time.monotonic() - start < args.timeout:
        # /tf_static is latched: it may arrive after the first observations.
        if (len(observations) >= args.observations and len(commands) >= args.observations
                and k > args.nan_odom_at and tf_static):
            break
        now = time.monotonic()
        if now >= next_at:
            next_at = now + args.period
            stamp = node.get_clock().now().to_msg()
            for i, pub in enumerate(ps):
                r = Range()
                r.header.stamp = stamp
                # As the cyberbotics driver stamps them: frames without a robot prefix.
                r.header.frame_id = f"ps{i}"
                r.radiation_type = Range.INFRARED
                r.min_range, r.max_range = 0.0, 0.07
                r.range = args.near if i == 1 else math.inf
                pub.publish(r)
            lm = Illuminance()
            lm.header.stamp = stamp
            lm.illuminance = args.intensity
            light.publish(lm)
            o = Odometry()
            o.header.stamp = stamp
            o.header.frame_id = "odom"
            o.child_frame_id = "base_link"
            x = 0.01 * k
            o.pose.pose.position.x = math.nan if k == args.nan_odom_at else x
            o.pose.pose.position.y = 0.2
            o.pose.pose.orientation.z = math.sin(0.15)
            o.pose.pose.orientation.w = math.cos(0.15)
            odom.publish(o)
            if k != args.nan_odom_at:
                sent[str(stamp_ns(stamp))] = x
            k += 1
        rclpy.spin_once(node, timeout_sec=0.005)
    done = (len(observations) >= args.observations and len(commands) >= args.observations
            and k > args.nan_odom_at and bool(tf_static))
    print(json.dumps({
        "done": done, "odometry_sent": k, "sent": sent,
        "observations": observations, "commands": commands, "tf": tf, "tf_static": tf_static,
        "matched_after_s": matched_after_s, "after_s": time.monotonic() - start,
    }))
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if done else 2)


if __name__ == "__main__":
    main()
