"""Echo the PSO adapters' neighbourhood topic with rclpy during a `swarm launch`.

Subscribes (rclpy default QoS: reliable, keep last 10) to /swarm/particle_states
(epuck_interfaces/ParticleState), <ns>/search_parameters (epuck_interfaces/SearchParameters,
transient local as the adapters publish it) and <ns>/observation
(epuck_interfaces/Observation) with the colcon-built epuck_interfaces, until --states
particle states have arrived (or --timeout wall seconds). Prints one JSON line with what it
saw: every particle state's robot id, iteration and fitness fields, the assignments seen
on <ns>/search_parameters, and the number of observations. Exits 0 when --states states
arrived, 2 on a timeout.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/ros-env python ...
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from epuck_interfaces.msg import Observation, ParticleState, SearchParameters


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ns", default="/epuck_0")
    ap.add_argument("--states", type=int, required=True)
    ap.add_argument("--timeout", type=float, default=120.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("particle_echo")
    states, assignments = [], []
    observations = [0]

    def on_state(m):
        states.append({
            "robot_id": m.robot_id,
            "iteration": m.iteration,
            "personal_best": list(m.personal_best),
            "personal_best_fitness": m.personal_best_fitness,
            "personal_best_evaluations": m.personal_best_evaluations,
            "personal_best_evaluation_fitness": m.personal_best_evaluation_fitness,
            "position_fitness": m.position_fitness,
            "evaluated_position": list(m.evaluated_position),
        })

    def on_assignment(m):
        assignments.append({
            "valid_from_s": m.valid_from.sec + m.valid_from.nanosec * 1e-9,
            "duration_s": m.duration_s,
            "iteration": m.iteration,
            "evaluation": m.evaluation,
            "step_size_m": m.step_size_m,
        })

    def on_observation(m):
        observations[0] += 1

    node.create_subscription(ParticleState, "/swarm/particle_states", on_state, 10)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(SearchParameters, args.ns + "/search_parameters", on_assignment, latched)
    node.create_subscription(Observation, args.ns + "/observation", on_observation, 10)
    # Ready: the launcher's test starts `swarm launch` when this line appears.
    print("ready", flush=True)
    deadline = time.monotonic() + args.timeout
    while len(states) < args.states and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    # A little longer for the last assignments.
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"states": states, "assignments": assignments,
                      "observations": observations[0]}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if len(states) >= args.states else 2


if __name__ == "__main__":
    sys.exit(main())
