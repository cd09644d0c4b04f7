"""Inspect our nodes as `ros2 param` and `ros2 topic echo /rosout` would (issue 17).

For every --node (e.g. /epuck_sim, /epuck_1/epuck_search), with rclpy's own parameter
client (rclpy.parameter_client.AsyncParameterClient, what `ros2 param` uses): list every
parameter (list_parameters, recursive), get them all (get_parameters), their types
(get_parameter_types) and descriptors (describe_parameters). Then --set NODE:NAME=VALUE
(a writable parameter: the answer and the value read back) and --refuse NODE:NAME=VALUE
(a read-only one: the answer and the value read back, which must not change). VALUE is a
YAML scalar, as `ros2 param set` reads it.

Meanwhile /rosout is read with Jazzy's rosout profile (reliable, transient local, keep
last 1000, lifespan 10 s: rcl's rmw_qos_profile_rosout_default). After the parameters,
--bad-assignment NS publishes a search_parameters message with a NaN step size to
NS/search_parameters (transient local, as the adapters publish it; needs the colcon-built
epuck_interfaces), --bad-odom NS an odometry with a NaN pose to NS/odom (every 0.5 s: the readers are best
effort). Then /rosout is read until every --until LOGGER~TEXT has been seen (a record of logger LOGGER whose msg
contains TEXT) or --timeout.

Prints "ready" once its node exists, then one JSON line: {"nodes": {node: {"names",
"values", "types", "descriptors", "set", "refused"}}, "rosout": [{"name", "level",
"msg"}], "complete": bool}. Exits 0 when every node answered and every --until was seen,
2 otherwise.

Run inside the private network namespace: tools/netns-run .venv-ros/bin/ros-env python ...
"""

import argparse
import json
import math
import time

import rclpy
from rcl_interfaces.msg import Log
from rclpy.duration import Duration
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

ROSOUT_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    lifespan=Duration(seconds=10),
)


def yaml_scalar(text):
    """A `ros2 param set` value: bool, int, float or string."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def split_target(spec):
    node, rest = spec.split(":", 1)
    name, value = rest.split("=", 1)
    return node, name, yaml_scalar(value)


def json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if hasattr(v, "tolist"):
        return json_safe(v.tolist())
    return v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--node", action="append", default=[])
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--refuse", action="append", default=[])
    ap.add_argument("--bad-assignment", action="append", default=[])
    ap.add_argument("--bad-odom", action="append", default=[])
    ap.add_argument("--until", action="append", default=[])
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("node_introspect")
    records = []
    node.create_subscription(
        Log, "/rosout",
        lambda m: records.append({"name": m.name, "level": int(m.level), "msg": m.msg}),
        ROSOUT_QOS)
    print("ready", flush=True)
    deadline = time.monotonic() + args.timeout

    def call(future):
        rclpy.spin_until_future_complete(
            node, future, timeout_sec=max(0.1, deadline - time.monotonic()))
        if not future.done():
            raise TimeoutError("no answer")
        return future.result()

    out = {"nodes": {}, "rosout": records, "complete": False}
    clients = {}
    answered = True
    for name in args.node:
        client = AsyncParameterClient(node, name)
        clients[name] = client
        entry = out["nodes"].setdefault(name, {})
        if not client.wait_for_services(timeout_sec=max(0.1, deadline - time.monotonic())):
            entry["error"] = "parameter services not found"
            answered = False
            continue
        names = list(call(client.list_parameters([], 0)).result.names)
        values = call(client.get_parameters(names)).values
        types = call(client.get_parameter_types(names)).types
        descriptors = call(client.describe_parameters(names)).descriptors
        entry["names"] = names
        entry["values"] = {n: json_safe(parameter_value_to_python(v))
                           for n, v in zip(names, values)}
        entry["types"] = dict(zip(names, [int(t) for t in types]))
        entry["descriptors"] = {
            d.name: {
                "type": int(d.type),
                "description": d.description,
                "additional_constraints": d.additional_constraints,
                "read_only": bool(d.read_only),
                "floating_point_range": [[json_safe(r.from_value), json_safe(r.to_value),
                                          json_safe(r.step)] for r in d.floating_point_range],
                "integer_range": [[r.from_value, r.to_value, r.step]
                                  for r in d.integer_range],
            } for d in descriptors}
        entry["set"], entry["refused"] = {}, {}

    for key, specs in (("set", args.set), ("refused", args.refuse)):
        for spec in specs:
            target, pname, value = split_target(spec)
            client = clients[target]
            result = call(client.set_parameters([Parameter(pname, value=value)])).results[0]
            after = call(client.get_parameters([pname])).values[0]
            out["nodes"][target][key][pname] = {
                "ok": bool(result.successful), "reason": result.reason,
                "after": json_safe(parameter_value_to_python(after))}

    publishers = []
    if args.bad_assignment:
        from epuck_interfaces.msg import SearchParameters
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for ns in args.bad_assignment:
            p = node.create_publisher(SearchParameters, f"{ns}/search_parameters", latched)
            m = SearchParameters()
            m.step_size_m = math.nan
            m.rl_range_m = 1.0
            m.cw_limit_rad = 1.0
            m.ccw_limit_rad = 1.0
            p.publish(m)
            publishers.append(p)
    odom_publishers = []
    if args.bad_odom:
        from nav_msgs.msg import Odometry
        bad_odom = Odometry()
        bad_odom.header.frame_id = "odom"
        bad_odom.header.stamp.sec = 1
        bad_odom.pose.pose.position.x = math.nan
        bad_odom.pose.pose.orientation.w = 1.0
        odom_publishers = [node.create_publisher(Odometry, f"{ns}/odom", 10)
                           for ns in args.bad_odom]
    next_odom = time.monotonic()

    def seen(spec):
        logger, text = spec.split("~", 1)
        return any(r["name"] == logger and text in r["msg"] for r in records)

    while time.monotonic() < deadline and not all(seen(u) for u in args.until):
        rclpy.spin_once(node, timeout_sec=0.1)
        # The odometry readers are best effort: a sample sent before they matched is lost,
        # so the bad odometry is sent again every half second until it is heard of.
        if odom_publishers and time.monotonic() >= next_odom:
            next_odom = time.monotonic() + 0.5
            for p in odom_publishers:
                if p.get_subscription_count() > 0:
                    p.publish(bad_odom)
    # A moment more for records logged together with the last one awaited.
    settle = time.monotonic() + 0.5
    while time.monotonic() < settle:
        rclpy.spin_once(node, timeout_sec=0.1)
    out["complete"] = answered and all(seen(u) for u in args.until)
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0 if out["complete"] else 2


if __name__ == "__main__":
    raise SystemExit(main())
