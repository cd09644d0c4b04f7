"""Watch the simulator's TF tree with rclpy, as RViz and tf2 listeners see it.

Subscribes /tf and /tf_static (tf2_msgs/TFMessage, with tf2_ros's TransformListener QoS:
/tf reliable, depth 100; /tf_static reliable, transient local, depth 1), every robot's
<prefix>_<i>/odom, and robot 0's ps0..ps7, intensity, relative_localisation, observation
and /swarm/markers. Drives robot 0 (geometry_msgs/Twist on /<prefix>_0/cmd_vel: --speed,
--turn) so that its transforms change. Stops after --tf messages on /tf (or --timeout) and
prints one JSON line:

    {"tf": [[parent, child, stamp_ns, x, y, yaw], ...],
     "tf_static": [[parent, child, stamp_ns, x, y, yaw], ...],
     "odom": [[child_frame, stamp_ns, x, y, yaw], ...],
     "frames": {topic: [frame ids seen], ...}}

Exit 0 when --tf messages arrived and /tf_static did, 2 on a timeout.

Run inside the private network namespace, through bin/ros-env (tf2_msgs, epuck_interfaces):
tools/netns-run .venv-ros/bin/ros-env python tf_echo.py
"""

import argparse
import json
import math
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from epuck_interfaces.msg import Observation, RelativeLocalisation
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Illuminance, Range
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray


def stamp_ns(t):
    return t.sec * 1_000_000_000 + t.nanosec


def yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--prefix", default="/epuck")
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--tf", type=int, default=30)
    ap.add_argument("--speed", type=float, default=0.1)
    ap.add_argument("--turn", type=float, default=1.0)
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("tf_echo")
    tf, tf_static, odom = [], [], []
    tf_messages = [0]
    frames = {}

    def saw(topic, frame):
        frames.setdefault(topic, set()).add(frame)

    def transforms(into, count=None):
        def on_tf(m):
            if count is not None:
                count[0] += 1
            for t in m.transforms:
                into.append([t.header.frame_id, t.child_frame_id, stamp_ns(t.header.stamp),
                             t.transform.translation.x, t.transform.translation.y,
                             yaw(t.transform.rotation)])
        return on_tf

    node.create_subscription(TFMessage, "/tf", transforms(tf, tf_messages), 100)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(TFMessage, "/tf_static", transforms(tf_static), latched)

    def on_odom(topic):
        def f(m):
            saw(topic, m.header.frame_id)
            saw(topic, m.child_frame_id)
            p = m.pose.pose
            odom.append([m.child_frame_id, stamp_ns(m.header.stamp), p.position.x,
                         p.position.y, yaw(p.orientation)])
        return f

    for i in range(args.robots):
        topic = f"{args.prefix}_{i}/odom"
        node.create_subscription(Odometry, topic, on_odom(topic), 100)
    ns0 = f"{args.prefix}_0"

    def header_of(topic):
        return lambda m: saw(topic, m.header.frame_id)

    for k in range(8):
        topic = f"{ns0}/ps{k}"
        node.create_subscription(Range, topic, header_of(topic), 10)
    for kind, name in [(Illuminance, "intensity"), (RelativeLocalisation, "relative_localisation"),
                       (Observation, "observation")]:
        topic = f"{ns0}/{name}"
        node.create_subscription(kind, topic, header_of(topic), 10)

    def on_markers(m):
        for marker in m.markers:
            saw("/swarm/markers", marker.header.frame_id)

    node.create_subscription(MarkerArray, "/swarm/markers", on_markers, 10)
    drive = node.create_publisher(Twist, f"{ns0}/cmd_vel", 10)
    cmd = Twist()
    cmd.linear.x = args.speed
    cmd.angular.z = args.turn

    print("ready", flush=True)
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline and (tf_messages[0] < args.tf or not tf_static):
        drive.publish(cmd)
        rclpy.spin_once(node, timeout_sec=0.02)
    # The odometry of the last /tf stamps may still be in flight.
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.02)
    done = tf_messages[0] >= args.tf and bool(tf_static)
    print(json.dumps({"tf": tf, "tf_static": tf_static, "odom": odom,
                      "frames": {k: sorted(v) for k, v in frames.items()}}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if done else 2)


if __name__ == "__main__":
    main()
