"""Change a search node's parameters with rclpy's parameter client.

Against <node> (e.g. /epuck_0/epuck_search): lists its parameters, reads the four search
parameters, sets step_size_m to --step and rl_range_m to --range, reads them back, then
tries two invalid values (step_size_m = NaN, rl_range_m = -1) which the node must refuse.
Prints one JSON line with everything it saw; exits 0 if the calls were answered (the Rust
test checks the values), 2 if the node's services never appeared.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/python ...
"""

import argparse
import json
import math
import sys

import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

NAMES = ["step_size_m", "rl_range_m", "cw_limit_rad", "ccw_limit_rad"]


def run(node, future, timeout=10.0):
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done():
        raise TimeoutError("no answer")
    return future.result()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", default="/epuck_0/epuck_search")
    ap.add_argument("--step", type=float, default=0.3)
    ap.add_argument("--range", type=float, default=1.25)
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("param_client")
    client = AsyncParameterClient(node, args.node)
    if not client.wait_for_services(timeout_sec=args.timeout):
        print(json.dumps({"error": "parameter services of %s not found" % args.node}))
        return 2

    listed = run(node, client.list_parameters([], 10)).result.names
    before = [p.double_value for p in run(node, client.get_parameters(NAMES)).values]
    set_ok = [r.successful for r in run(node, client.set_parameters([
        Parameter("step_size_m", Parameter.Type.DOUBLE, args.step),
        Parameter("rl_range_m", Parameter.Type.DOUBLE, args.range),
    ])).results]
    after = [p.double_value for p in run(node, client.get_parameters(NAMES)).values]
    bad = run(node, client.set_parameters([
        Parameter("step_size_m", Parameter.Type.DOUBLE, math.nan),
        Parameter("rl_range_m", Parameter.Type.DOUBLE, -1.0),
    ])).results
    bad_ok = [r.successful for r in bad]
    bad_reasons = [r.reason for r in bad]
    final = [p.double_value for p in run(node, client.get_parameters(NAMES)).values]
    print(json.dumps({"listed": list(listed), "before": before, "set_ok": set_ok,
                      "after": after, "bad_ok": bad_ok, "bad_reasons": bad_reasons,
                      "final": final}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
