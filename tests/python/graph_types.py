"""The ROS 2 graph as rclpy sees it: every topic and service with its types.

Polls `get_topic_names_and_types()` and `get_service_names_and_types()` (what `ros2 topic
list -t` and `ros2 service list -t` print) every 0.2 s until every topic named by --expect
is in the graph, then for --settle-s seconds more, or until --timeout. Prints one JSON line:
{"topics": {name: [types...]}, "services": {name: [types...]}, "complete": bool}, where
each list is the union of the types seen for that name over all polls (so a type that was
there only for a moment still counts). Exits 0 when every expected topic was seen, 2 on a
timeout. Prints "ready" first, once its own node exists.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/python graph_types.py
"""

import argparse
import json
import time

import rclpy


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--expect", action="append", default=[],
                    help="a topic that must appear (repeatable)")
    ap.add_argument("--settle-s", type=float, default=2.0)
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("graph_types")
    print("ready", flush=True)
    topics, services = {}, {}
    deadline = time.monotonic() + args.timeout
    settle_until = None
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.2)
        for name, types in node.get_topic_names_and_types():
            topics.setdefault(name, set()).update(types)
        for name, types in node.get_service_names_and_types():
            services.setdefault(name, set()).update(types)
        if settle_until is None and all(t in topics for t in args.expect):
            settle_until = time.monotonic() + args.settle_s
        if settle_until is not None and time.monotonic() >= settle_until:
            break
    complete = all(t in topics for t in args.expect)
    print(json.dumps({
        "topics": {k: sorted(v) for k, v in sorted(topics.items())},
        "services": {k: sorted(v) for k, v in sorted(services.items())},
        "complete": complete,
    }), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if complete else 2


if __name__ == "__main__":
    raise SystemExit(main())
