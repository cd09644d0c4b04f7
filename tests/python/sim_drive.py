"""Drive one simulated e-puck from rclpy (the swap-in path) and check it moves as commanded.

An rclpy node with default QoS publishes geometry_msgs/Twist (linear.x = --speed) to
<drive>/cmd_vel, one command in answer to every <drive>/odom it receives (what a
controller does in lockstep), and watches <idle>/odom, a robot nobody commands. After
--sim-seconds of sim time it checks that the driven robot covered speed × sim time
(within --tolerance) along its heading and that the idle robot did not move. With
--nan-first K it first answers K odometry messages with NaN / infinite commands, which the
simulator must reject (the robot stays put) without crashing. Prints one JSON line; exit
0 on success, 1 on a failed check, 2 on a timeout.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/python ...
"""

import argparse
import json
import math
import sys
import time

import rclpy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry


def stamp(t):
    return t.sec + t.nanosec * 1e-9


def yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--drive", default="/epuck_3")
    ap.add_argument("--idle", default="/epuck_5")
    ap.add_argument("--speed", type=float, default=0.1)
    ap.add_argument("--sim-seconds", type=float, default=3.0)
    ap.add_argument("--tolerance", type=float, default=0.05)
    ap.add_argument("--nan-first", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=40.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("sim_drive")
    pub = node.create_publisher(Twist, args.drive + "/cmd_vel", 10)
    start = time.monotonic()
    result = {}
    driven, idle = [], []
    bad_sent = [0]
    # Stamp of the odometry the first valid command answers (it drives the next step).
    first_valid = [None]

    def on_driven(msg):
        driven.append((stamp(msg.header.stamp), msg.pose.pose.position.x, msg.pose.pose.position.y,
                       yaw(msg.pose.pose.orientation), msg.twist.twist.linear.x))
        t = Twist()
        if bad_sent[0] < args.nan_first:
            bad = [math.nan, math.inf, -math.inf][bad_sent[0] % 3]
            t.linear.x = bad
            t.angular.z = bad if bad_sent[0] % 2 else 0.0
            bad_sent[0] += 1
        else:
            t.linear.x = args.speed
            if first_valid[0] is None:
                first_valid[0] = driven[-1][0]
                result["first_valid_command_after_s"] = time.monotonic() - start
        pub.publish(t)

    node.create_subscription(Odometry, args.drive + "/odom", on_driven, 10)
    node.create_subscription(
        Odometry, args.idle + "/odom",
        lambda m: idle.append((stamp(m.header.stamp), m.pose.pose.position.x, m.pose.pose.position.y)), 10)

    while time.monotonic() - start < args.timeout:
        rclpy.spin_once(node, timeout_sec=0.05)
        if first_valid[0] is not None and driven[-1][0] - first_valid[0] >= args.sim_seconds and idle:
            break
    else:
        result["error"] = "timed out"
        result["driven_messages"] = len(driven)
        print(json.dumps(result))
        return 2

    first_valid_t = first_valid[0]
    errors = []
    # Before the first valid command (NaN phase) the robot must not have moved.
    before = [d for d in driven if d[0] <= first_valid_t]
    if len(before) > 1:
        moved = math.hypot(before[-1][1] - before[0][1], before[-1][2] - before[0][2])
        result["moved_during_bad_commands_m"] = moved
        if moved > 1e-9:
            errors.append(f"robot moved {moved} m while sent only NaN/inf commands")
    t0 = next(d for d in driven if d[0] == first_valid_t)
    t1 = driven[-1]
    sim_dt = t1[0] - t0[0]
    dist = math.hypot(t1[1] - t0[1], t1[2] - t0[2])
    expected = args.speed * sim_dt
    along = (t1[1] - t0[1]) * math.cos(t0[3]) + (t1[2] - t0[2]) * math.sin(t0[3])
    result.update({"sim_dt_s": sim_dt, "distance_m": dist, "along_heading_m": along,
                   "expected_m": expected, "odom_linear_x_last": t1[4],
                   "driven_messages": len(driven), "wall_s": time.monotonic() - start,
                   "bad_commands_sent": bad_sent[0]})
    if abs(dist - expected) > args.tolerance * expected:
        errors.append(f"drove {dist:.4f} m in {sim_dt:.3f} s sim, expected {expected:.4f} m")
    if along < (1 - args.tolerance) * expected:
        errors.append(f"only {along:.4f} m along the heading")
    if abs(t1[4] - args.speed) > 1e-9:
        errors.append(f"odom twist linear.x {t1[4]} != commanded {args.speed}")
    idle_moved = math.hypot(idle[-1][1] - idle[0][1], idle[-1][2] - idle[0][2])
    result["idle_moved_m"] = idle_moved
    result["idle_messages"] = len(idle)
    if idle_moved > 1e-9:
        errors.append(f"the idle robot moved {idle_moved} m")
    result["errors"] = errors
    print(json.dumps(result))
    node.destroy_node()
    rclpy.shutdown()
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
