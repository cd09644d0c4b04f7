"""Reference CDR bytes from rclpy for tests/tests/ros_serialisation.rs.

Reads a JSON request on stdin:

    {"messages": [{"package": "geometry_msgs", "name": "Twist",
                   "value": {...field values...}, "constants": ["NAME", ...]}, ...]}

and writes a JSON answer on stdout, one entry per message in the same order:

    {"results": [{"package": ..., "name": ...,
                  "fields": [[field name, type in .msg syntax], ...],
                  "default_cdr": hex of serialize_message(Type()),
                  "sample_cdr": hex of serialize_message(Type filled from value),
                  "constants": {"NAME": value, ...}}, ...]}

Only rclpy.serialization is used: no node, no DDS participant. Run it with the environment
made by tools/ros-venv (`$ROS_VENV/bin/ros-env python serialisation.py`) so that the
colcon-built epuck_interfaces imports too.
"""

import importlib
import json
import re
import sys

from rclpy.serialization import serialize_message
from rosidl_parser.definition import AbstractNestedType, NamespacedType

IDL_TO_MSG = {
    "double": "float64",
    "float": "float32",
    "boolean": "bool",
    "octet": "byte",
    "long double": "float128",
}


def msg_type(idl: str) -> str:
    """rclpy's field type string (IDL-ish) in .msg syntax."""
    m = re.fullmatch(r"sequence<(.+?)(?:, (\d+))?>", idl)
    if m:
        inner = msg_type(m.group(1))
        return f"{inner}[<={m.group(2)}]" if m.group(2) else f"{inner}[]"
    m = re.fullmatch(r"(.+)\[(\d+)\]", idl)
    if m:
        return f"{msg_type(m.group(1))}[{m.group(2)}]"
    m = re.fullmatch(r"string<(\d+)>", idl)
    if m:
        return f"string<={m.group(1)}"
    return IDL_TO_MSG.get(idl, idl)


def message_class(package: str, name: str):
    return getattr(importlib.import_module(f"{package}.msg"), name)


def namespaced_class(t: NamespacedType):
    return getattr(importlib.import_module(".".join(t.namespaces)), t.name)


def fill(msg, value: dict):
    """Set msg's fields from a JSON object with exactly the message's field names."""
    cls = type(msg)
    fields = list(cls.get_fields_and_field_types().keys())
    if set(value) != set(fields):
        raise SystemExit(
            f"{cls.__module__}.{cls.__name__}: JSON has fields {sorted(value)}, "
            f"rclpy has {sorted(fields)}"
        )
    for name, slot_type in zip(fields, cls.SLOT_TYPES):
        v = value[name]
        if isinstance(slot_type, NamespacedType):
            fill(getattr(msg, name), v)
        elif isinstance(slot_type, AbstractNestedType) and isinstance(
            slot_type.value_type, NamespacedType
        ):
            element_cls = namespaced_class(slot_type.value_type)
            elements = []
            for item in v:
                element = element_cls()
                fill(element, item)
                elements.append(element)
            setattr(msg, name, elements)
        else:
            setattr(msg, name, v)
    return msg


def main():
    request = json.load(sys.stdin)
    results = []
    for entry in request["messages"]:
        cls = message_class(entry["package"], entry["name"])
        fields = [[n, msg_type(t)] for n, t in cls.get_fields_and_field_types().items()]
        sample = fill(cls(), entry["value"])
        constants = {}
        for c in entry.get("constants", []):
            if hasattr(cls, c):
                constants[c] = getattr(cls, c)
        results.append(
            {
                "package": entry["package"],
                "name": entry["name"],
                "fields": fields,
                "default_cdr": serialize_message(cls()).hex(),
                "sample_cdr": serialize_message(sample).hex(),
                "constants": constants,
            }
        )
    json.dump({"results": results}, sys.stdout)


if __name__ == "__main__":
    main()
