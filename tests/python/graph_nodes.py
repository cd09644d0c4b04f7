"""Which ROS 2 nodes rclpy discovers (what `ros2 node list` prints).

Polls get_node_names_and_namespaces() every 0.2 s until every node named by --expect has
been seen, then --settle-s seconds more, or until --timeout. Prints one JSON line:
{"nodes": [every fully qualified name seen in any poll], "complete": bool}; exits 0 when
every expected node was seen, 2 otherwise.

Run inside a private network namespace (tools/netns-run).
"""

import argparse
import json
import time

import rclpy


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--expect", action="append", default=[])
    ap.add_argument("--settle-s", type=float, default=5.0)
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("graph_nodes")
    seen = set()
    deadline = time.monotonic() + args.timeout
    settle_until = None
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.2)
        for name, ns in node.get_node_names_and_namespaces():
            seen.add(ns.rstrip("/") + "/" + name)
        if settle_until is None and all(e in seen for e in args.expect):
            settle_until = time.monotonic() + args.settle_s
        if settle_until is not None and time.monotonic() >= settle_until:
            break
    complete = all(e in seen for e in args.expect)
    print(json.dumps({"nodes": sorted(seen), "complete": complete}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if complete else 2


if __name__ == "__main__":
    raise SystemExit(main())
