"""Publish std_msgs/String on a topic for a while (reliable, depth 10), then print one JSON
line: how many were sent and the most subscriptions that were matched at once.

Used by security/tests/secure_chatter.rs as the rclpy talker: without ROS_SECURITY_* in the
environment it is an unauthenticated participant that a secured subscriber must not hear;
with them (and `--ros-args --enclave /x`) it tries SROS2. Starts a DDS participant: run it
inside tools/netns-run (the test does).

    python string_talker.py --topic secure_chatter --prefix rclpy --seconds 6 [--ros-args ...]
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, DurabilityPolicy
from std_msgs.msg import String


def main():
    args = rclpy.utilities.remove_ros_args(sys.argv)
    p = argparse.ArgumentParser()
    p.add_argument("--topic", default="secure_chatter")
    p.add_argument("--prefix", default="rclpy")
    p.add_argument("--seconds", type=float, default=6.0)
    p.add_argument("--period", type=float, default=0.1)
    a = p.parse_args(args[1:])
    rclpy.init(args=sys.argv)
    node = Node("string_talker")
    qos = QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST,
        depth=10,
    )
    pub = node.create_publisher(String, a.topic, qos)
    sent = 0
    matched = 0
    end = time.monotonic() + a.seconds
    while time.monotonic() < end:
        pub.publish(String(data=f"{a.prefix} {sent}"))
        sent += 1
        matched = max(matched, pub.get_subscription_count())
        rclpy.spin_once(node, timeout_sec=a.period)
    print(json.dumps({"sent": sent, "max_matched": matched}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
