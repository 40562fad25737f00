"""Read an lscd MCAP recording in Python, also while it is still being written, and check every
message against the JSON schema embedded in the file.

Needs the Python packages `mcap` and `zstandard` (and `jsonschema` for `validate`). The stream
reader is used, not `mcap.reader.make_reader`: a recording being written has no summary and
its last chunk is still open, which only a streaming read gets past (it stops at the open end).

    import lsc_recording
    for m in lsc_recording.messages("run.mcap"):
        if m.topic == "/status":
            print(m.log_time_ns, m.json["state"], m.json["header"]["sim_time_s"])

    python3 lsc_recording.py validate run.mcap    # prints a JSON report, exit 1 on a failure
"""

import json
import sys
from dataclasses import dataclass


@dataclass
class Message:
    """One recorded message, decoded."""

    topic: str
    schema_name: str
    schema: dict
    log_time_ns: int
    publish_time_ns: int
    json: dict


def messages(path):
    """Every message of the recording at `path`, in file order; a recording cut short (still
    being written, or its writer killed) ends at its last complete chunk."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message as McapMessage, Schema
    from mcap.stream_reader import StreamReader

    schemas, channels = {}, {}
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = (record.name, json.loads(record.data))
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, record.schema_id)
                elif isinstance(record, McapMessage):
                    topic, schema_id = channels[record.channel_id]
                    name, schema = schemas[schema_id]
                    yield Message(topic, name, schema, record.log_time, record.publish_time,
                                  json.loads(record.data))
        except (McapError, EOFError):
            return  # the open end of a recording still being written


def validate(path):
    """Check every message against its embedded schema and the clock policy (log time =
    publish time = the Foxglove `timestamp`); a report with counts and the first failures."""
    import jsonschema

    report = {"counts": {}, "invalid": [], "clock": [], "levels": {}, "states": []}
    validators = {}
    for m in messages(path):
        report["counts"][m.topic] = report["counts"].get(m.topic, 0) + 1
        validator = validators.get(m.schema_name)
        if validator is None:
            cls = jsonschema.validators.validator_for(m.schema)
            cls.check_schema(m.schema)
            validator = validators[m.schema_name] = cls(m.schema)
        for error in validator.iter_errors(m.json):
            if len(report["invalid"]) < 20:
                path_text = "/".join(str(p) for p in error.absolute_path)
                report["invalid"].append(f"{m.topic} {path_text}: {error.message}")
        # A foxglove.SceneUpdate has no timestamp of its own: its deletions and entities do.
        stamps = [m.json.get("timestamp")]
        for part in ("deletions", "entities"):
            stamps += [item.get("timestamp") for item in m.json.get(part, [])]
        clocks = {m.log_time_ns, m.publish_time_ns}
        for stamp in stamps:
            if stamp is not None:
                clocks.add(stamp["sec"] * 1_000_000_000 + stamp["nsec"])
        if len(clocks) != 1 and len(report["clock"]) < 20:
            report["clock"].append(f"{m.topic}: log, publish, timestamp = {sorted(clocks)}")
        if m.topic == "/events":
            kind = m.json["lsc"]["kind"]
            report["levels"].setdefault(kind, set()).add(m.json["level"])
        if m.topic == "/status" and m.json["state"] not in report["states"]:
            report["states"].append(m.json["state"])
    report["levels"] = {k: sorted(v) for k, v in report["levels"].items()}
    return report


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "validate":
        result = validate(sys.argv[2])
        print(json.dumps(result))
        sys.exit(1 if result["invalid"] or result["clock"] else 0)
    print("usage: lsc_recording.py validate FILE.mcap", file=sys.stderr)
    sys.exit(2)
