"""A stranger on the swarm's topics during a `swarm launch` (issue #10's forged messages).

With rclpy and the colcon-built epuck_interfaces, for --seconds wall seconds at 20 Hz:
- /swarm/particle_states (epuck_interfaces/ParticleState): states that claim robot 1 with
  personal_best_fitness NaN, and with 1e30, for iterations 0..3, and a state of a robot
  that does not exist (--robots + 5);
- <ns>/search_parameters of every robot (transient local, as the adapters publish it):
  a step size of NaN.
Every one must be rejected by the launcher's monitor, the adapters and the search nodes.
Prints one JSON line with how many of each it sent and the most subscribers its state
publisher ever matched (`max_matched`), at the end or on SIGTERM.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/ros-env python ...
"""

import argparse
import json
import math
import signal
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from epuck_interfaces.msg import ParticleState, SearchParameters


def state(robot, iteration, fitness):
    m = ParticleState()
    m.robot_id = robot
    m.iteration = iteration
    m.personal_best = [0.5, 0.5, 0.5, 0.5]
    m.personal_best_fitness = fitness
    m.personal_best_evaluations = 1
    m.personal_best_evaluation_fitness = 0.5
    m.position_fitness = 0.5
    m.evaluated_position = [0.5, 0.5, 0.5, 0.5]
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--seconds", type=float, default=30.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("forger")
    states = node.create_publisher(ParticleState, "/swarm/particle_states", 10)
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    params = [
        node.create_publisher(SearchParameters, f"/epuck_{i}/search_parameters", latched)
        for i in range(args.robots)
    ]
    sent = {"nan_fitness": 0, "huge_fitness": 0, "unknown_robot": 0, "nan_step_size": 0}
    max_matched = 0
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    end = time.monotonic() + args.seconds
    while time.monotonic() < end and not stop:
        max_matched = max(max_matched, states.get_subscription_count())
        for it in range(4):
            states.publish(state(1, it, math.nan))
            sent["nan_fitness"] += 1
            states.publish(state(1, it, 1e30))
            sent["huge_fitness"] += 1
        states.publish(state(args.robots + 5, 0, 0.5))
        sent["unknown_robot"] += 1
        for p in params:
            m = SearchParameters()
            m.step_size_m = math.nan
            m.rl_range_m = 1.0
            m.cw_limit_rad = 1.0
            m.ccw_limit_rad = 1.0
            m.duration_s = 8.0
            p.publish(m)
            sent["nan_step_size"] += 1
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({**sent, "max_matched": max_matched}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
