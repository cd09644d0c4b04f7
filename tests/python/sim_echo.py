"""Echo the simulator node's topics with rclpy and check them (test of epuck_sim_node).

Subscribes with rclpy's *default* QoS (reliable, keep last 10) to /clock
(rosgraph_msgs/Clock), <ns>/odom (nav_msgs/Odometry), <ns>/intensity
(sensor_msgs/Illuminance), <ns>/ps0 (sensor_msgs/Range), /swarm/markers
(visualization_msgs/MarkerArray, at least --markers messages), and, when epuck_interfaces is
importable (run under .venv-ros/bin/ros-env), <ns>/relative_localisation and
/swarm/status. Collects until every topic has --count messages (or --timeout wall
seconds), checks the values are plausible, prints one JSON line and exits 0 on success,
1 on a failed check, 2 on a timeout.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/ros-env python ...
"""

import argparse
import json
import math
import sys
import time

import rclpy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Illuminance, Range
from visualization_msgs.msg import Marker, MarkerArray

try:
    from epuck_interfaces.msg import RelativeLocalisation, SwarmStatus
except ImportError:  # plain venv without the colcon-built package
    RelativeLocalisation = SwarmStatus = None


def stamp(t):
    return t.sec + t.nanosec * 1e-9


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/epuck_0")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--arena", type=float, default=4.0)
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--rate", type=float, default=0.0,
                    help="expected sim/wall rate (real-time mode); 0 = do not check")
    ap.add_argument("--markers", type=int, default=3)
    ap.add_argument("--require-epuck-interfaces", action="store_true")
    args = ap.parse_args()
    if args.require_epuck_interfaces and RelativeLocalisation is None:
        print("epuck_interfaces is not importable: run under .venv-ros/bin/ros-env", file=sys.stderr)
        return 1

    rclpy.init()
    node = rclpy.create_node("sim_echo")
    got = {"clock": [], "odom": [], "intensity": [], "ps0": []}
    arrival = {"clock": []}

    def keep(key):
        def cb(msg):
            got[key].append(msg)
            if key == "clock":
                arrival["clock"].append(time.monotonic())
        return cb

    node.create_subscription(Clock, "/clock", keep("clock"), 10)
    node.create_subscription(Odometry, args.ns + "/odom", keep("odom"), 10)
    node.create_subscription(Illuminance, args.ns + "/intensity", keep("intensity"), 10)
    node.create_subscription(Range, args.ns + "/ps0", keep("ps0"), 10)
    markers = []
    node.create_subscription(MarkerArray, "/swarm/markers", markers.append, 10)
    if RelativeLocalisation is not None:
        got["relative_localisation"] = []
        got["status"] = []
        node.create_subscription(RelativeLocalisation, args.ns + "/relative_localisation",
                                 keep("relative_localisation"), 10)
        node.create_subscription(SwarmStatus, "/swarm/status", keep("status"), 10)

    start = time.monotonic()
    first = {}
    while time.monotonic() - start < args.timeout:
        rclpy.spin_once(node, timeout_sec=0.05)
        for k, v in got.items():
            if v and k not in first:
                first[k] = time.monotonic() - start
        if all(len(v) >= args.count for v in got.values()) and len(markers) >= args.markers:
            break
    counts = {k: len(v) for k, v in got.items()}
    counts["markers"] = len(markers)
    result = {"counts": counts, "first_message_after_s": first}
    if not all(len(v) >= args.count for v in got.values()) or len(markers) < args.markers:
        result["error"] = "timed out waiting for messages"
        print(json.dumps(result))
        return 2

    errors = []

    def check(cond, what):
        if not cond:
            errors.append(what)

    clocks = [stamp(m.clock) for m in got["clock"]]
    check(all(b > a for a, b in zip(clocks, clocks[1:])), "/clock not strictly increasing")
    steps = [round((b - a) / 0.064, 6) for a, b in zip(clocks, clocks[1:])]
    check(all(abs(s - round(s)) < 1e-6 for s in steps), "/clock increments not whole 64-ms steps")
    result["clock_first_s"], result["clock_last_s"] = clocks[0], clocks[-1]
    if args.rate > 0:
        wall = arrival["clock"][-1] - arrival["clock"][0]
        rate = (clocks[-1] - clocks[0]) / wall
        result["measured_rate"] = rate
        check(0.6 * args.rate <= rate <= 1.4 * args.rate,
              f"sim/wall rate {rate:.2f} far from {args.rate}")

    robot = int(args.ns.rsplit("_", 1)[1])
    for m in got["odom"]:
        p = m.pose.pose.position
        q = m.pose.pose.orientation
        check(0.0 < p.x < args.arena and 0.0 < p.y < args.arena and p.z == 0.0,
              f"odom outside the arena: {p}")
        check(abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) < 1e-9, "odom quaternion not unit")
        check(m.header.frame_id == "odom", f"odom frame {m.header.frame_id!r}")
        check(m.child_frame_id == f"{args.ns.lstrip('/')}/base_link", f"child frame {m.child_frame_id!r}")
    odom_t = [stamp(m.header.stamp) for m in got["odom"]]
    check(all(b > a for a, b in zip(odom_t, odom_t[1:])), "odom stamps not increasing")
    result["odom_last"] = [got["odom"][-1].pose.pose.position.x, got["odom"][-1].pose.pose.position.y]

    intensities = [m.illuminance for m in got["intensity"]]
    check(all(math.isfinite(v) and 0.0 <= v <= 255.0 for v in intensities), "intensity outside [0, 255]")
    check(len(set(intensities)) > 1, "intensity never changes (the noise should make it)")
    result["intensity_mean"] = sum(intensities) / len(intensities)

    for m in got["ps0"]:
        check(m.radiation_type == Range.INFRARED, "ps0 not INFRARED")
        check(m.min_range == 0.0 and abs(m.max_range - 0.07) < 1e-6, f"ps0 limits {m.min_range}..{m.max_range}")
        check(m.range == math.inf or 0.0 <= m.range <= m.max_range, f"ps0 range {m.range}")
        check(m.header.frame_id == f"{args.ns.lstrip('/')}/ps0", f"ps0 frame {m.header.frame_id!r}")

    last_markers = markers[-1].markers
    by_ns = {}
    for mk in last_markers:
        if mk.action == Marker.ADD:
            by_ns[mk.ns] = by_ns.get(mk.ns, 0) + 1
    result["markers_last"] = by_ns
    check(by_ns.get("robots") == args.robots and by_ns.get("headings") == args.robots,
          f"markers: {by_ns}")
    check(by_ns.get("arena") == 1 and by_ns.get("targets", 0) >= 1, f"markers: {by_ns}")
    check(all(mk.header.frame_id == "odom" for mk in last_markers), "marker frames")

    if "relative_localisation" in got:
        for m in got["relative_localisation"]:
            ids = [r.robot_id for r in m.neighbours]
            check(robot not in ids, "a robot sees itself")
            check(all(0 <= i < args.robots for i in ids), f"unknown robot ids {ids}")
            check(all(0.0 < r.range_m <= 3.9 and -math.pi < r.bearing_rad <= math.pi for r in m.neighbours),
                  "neighbour reading out of range")
        result["neighbours_last"] = len(got["relative_localisation"][-1].neighbours)
        sts = got["status"]
        check(all(b.sim_time_s > a.sim_time_s for a, b in zip(sts, sts[1:])), "status time not increasing")
        check(all(s.targets_found >= s.targets_found_in_evaluation for s in sts), "status targets inconsistent")
        check(all(abs(stamp(s.stamp) - s.sim_time_s) < 1e-6 for s in sts), "status stamp != sim_time_s")
        result["status_last"] = {"iteration": sts[-1].iteration, "targets_found": sts[-1].targets_found,
                                 "real_time_factor": sts[-1].real_time_factor}

    result["errors"] = errors
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
