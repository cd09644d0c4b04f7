"""Open a rosbag2 bag with two readers that know nothing of our code, and report as JSON.

    bag_check.py BAG_DIR [--dump-first]

- rosbags (pure Python, its own rosbag2 and MCAP readers): AnyReader with no default
  typestore, so every type, epuck_interfaces' included, is built from the message
  definitions stored in the bag (and, where the bag stores a RIHS01 type hash, checked
  against them); every message of every topic is deserialised.
- mcap (Foxglove's Python library): every file the metadata lists, read with CRC checks;
  header profile, schema and message encodings, and per-topic counts.

Prints {"rosbags": {...}, "mcap": {...}, "errors": [...]} on stdout; exit status 0 if
both readers read every message, 1 otherwise. `--dump-first` adds the first message of
every topic as plain values (lists for arrays) under "first".
"""

import json
import sys
from pathlib import Path


def plain(value):
    """A rosbags message (dataclass, numpy arrays) as JSON-able values."""
    if hasattr(value, "__dataclass_fields__"):
        return {
            k: plain(getattr(value, k))
            for k in value.__dataclass_fields__
            # Constants (upper case, as .msg requires) are class data, not fields.
            if k != "__msgtype__" and not k.isupper()
        }
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def with_rosbags(bag, dump_first, errors):
    from rosbags.highlevel import AnyReader

    out = {"topics": {}, "metadata_message_count": None}
    first = {}
    try:
        with AnyReader([bag]) as reader:
            out["metadata_message_count"] = reader.message_count
            for conn in reader.connections:
                out["topics"].setdefault(
                    conn.topic,
                    {
                        "type": conn.msgtype,
                        "count": 0,
                        "metadata_count": conn.msgcount,
                        "first_log_ns": None,
                        "last_log_ns": None,
                        "digest": conn.digest,
                    },
                )
            for conn, timestamp, raw in reader.messages():
                t = out["topics"][conn.topic]
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as e:  # noqa: BLE001 - reported, not hidden
                    errors.append(f"rosbags: {conn.topic}: {type(e).__name__}: {e}")
                    continue
                t["count"] += 1
                if t["first_log_ns"] is None:
                    t["first_log_ns"] = timestamp
                    if dump_first:
                        first[conn.topic] = plain(msg)
                t["last_log_ns"] = timestamp
    except Exception as e:  # noqa: BLE001
        errors.append(f"rosbags: {type(e).__name__}: {e}")
    if dump_first:
        out["first"] = first
    return out


def read_mcap(paths, errors):
    from mcap.reader import make_reader

    out = {"files": [], "topics": {}, "profile": set(), "schema_encodings": set(),
           "message_encodings": set(), "library": set()}
    for path in paths:
        entry = {"path": path.name, "messages": 0, "chunks": None}
        try:
            with open(path, "rb") as f:
                reader = make_reader(f, validate_crcs=True)
                header = reader.get_header()
                out["profile"].add(header.profile)
                out["library"].add(header.library)
                summary = reader.get_summary()
                if summary is None:
                    errors.append(f"mcap: {path.name}: no summary section")
                else:
                    entry["chunks"] = summary.statistics.chunk_count if summary.statistics else None
                    for s in summary.schemas.values():
                        out["schema_encodings"].add(s.encoding)
                    for c in summary.channels.values():
                        out["message_encodings"].add(c.message_encoding)
                for schema, channel, message in reader.iter_messages():
                    entry["messages"] += 1
                    out["topics"][channel.topic] = out["topics"].get(channel.topic, 0) + 1
        except Exception as e:  # noqa: BLE001
            errors.append(f"mcap: {path.name}: {type(e).__name__}: {e}")
        out["files"].append(entry)
    for k in ("profile", "schema_encodings", "message_encodings", "library"):
        out[k] = sorted(out[k])
    return out


def main():
    args = sys.argv[1:]
    dump_first = "--dump-first" in args
    args = [a for a in args if a != "--dump-first"]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    bag = Path(args[0])
    errors = []
    rosbags_out = with_rosbags(bag, dump_first, errors)
    # The files as metadata.yaml lists them (ruamel.yaml comes with rosbags).
    from ruamel.yaml import YAML

    try:
        meta = YAML(typ="safe").load((bag / "metadata.yaml").read_text())
        listed = meta["rosbag2_bagfile_information"]["relative_file_paths"]
    except Exception as e:  # noqa: BLE001
        errors.append(f"metadata.yaml: {type(e).__name__}: {e}")
        listed = []
    mcap_out = read_mcap([bag / Path(name).name for name in listed], errors)
    print(json.dumps({"rosbags": rosbags_out, "mcap": mcap_out, "errors": errors}))
    sys.exit(1 if errors else 0)


if __name__ == "__main__":
    main()
