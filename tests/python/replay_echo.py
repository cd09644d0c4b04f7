"""Listen to a replayed bag with rclpy (test of `swarm replay`).

    replay_echo.py --topic /clock=rosgraph_msgs/msg/Clock --topic /epuck_0/odom=nav_msgs/msg/Odometry ...

Subscribes to every --topic (name=pkg/msg/Type; types imported as rclpy imports them, so
epuck_interfaces types need .venv-ros/bin/ros-env) with a reliable, keep-all QoS, prints
the line READY once the subscriptions exist, and collects until no message has come for
--idle wall seconds after the first one (or --timeout). Prints one JSON line: per topic the
count and the stamps in arrival order (header.stamp, or Clock.clock, in nanoseconds; null
for a type without a stamp). Exit 0, or 2 on a timeout before any message.

Run inside the private network namespace.
"""

import argparse
import importlib
import json
import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy


def message_type(name):
    pkg, _, ty = name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), ty)


def stamp_ns(msg):
    for path in (("header", "stamp"), ("clock",), ("stamp",)):
        v = msg
        try:
            for p in path:
                v = getattr(v, p)
            return v.sec * 1_000_000_000 + v.nanosec
        except AttributeError:
            continue
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--topic", action="append", required=True)
    ap.add_argument("--idle", type=float, default=3.0)
    ap.add_argument("--timeout", type=float, default=120.0)
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("replay_echo")
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    got = {}
    last = [None]
    for spec in args.topic:
        name, ty = spec.split("=")
        got[name] = []

        def cb(msg, name=name):
            got[name].append(stamp_ns(msg))
            last[0] = time.monotonic()

        node.create_subscription(message_type(ty), name, cb, qos)
    print("READY", flush=True)
    start = time.monotonic()
    while True:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.monotonic()
        if last[0] is not None and now - last[0] > args.idle:
            break
        if now - start > args.timeout:
            break
    print(json.dumps({t: {"count": len(s), "stamps_ns": s} for t, s in got.items()}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if last[0] is not None else 2)


if __name__ == "__main__":
    main()
