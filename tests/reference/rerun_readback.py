"""Reads an .rrd back with rerun's own decoder and prints its content as one JSON document.

Usage: rerun_readback.py FILE.rrd

The decoder is the pinned rerun-sdk wheel (scripts/requirements.txt, the version of the Rust
SDK in crates/rerun): `rerun.experimental.RrdReader` streams the file's chunks, each chunk a
pyarrow record batch with one column per timeline and component. The output is

    {"version": "0.36.3",
     "recordings": [{"application_id": ..., "recording_id": ...}],
     "timelines": [names of every timeline column],
     "entities": {"/room_00/world/camera": {"static": {component: value},
                                            "frames": {"0": {"time": s, component: value}}}}}

where the rows of one entity at one frame are merged (a `Transform3D` and a `Pinhole` logged
to the same entity at the same frame are two rows), image bytes (`Image:buffer`,
`EncodedImage:blob`) are replaced by their length, and durations become seconds. crates/cli/tests/rerun_log.rs compares it with the
session's own JSON outputs.
"""

import datetime
import json
import sys

import rerun
from rerun.experimental import RrdReader

ROW_ID = "rerun.controls.RowId"
FRAME = "frame"


def plain(name, value):
    if isinstance(value, datetime.timedelta):
        return value.total_seconds()
    if isinstance(value, (bytes, bytearray)):
        return len(value)
    if name.endswith((":buffer", ":blob")) and isinstance(value, list):
        return sum(len(v) if isinstance(v, (list, bytes, bytearray)) else 1 for v in value)
    if isinstance(value, list):
        return [plain(name, v) for v in value]
    return value


def main():
    (path,) = sys.argv[1:]
    reader = RrdReader(path)
    recordings = [
        {"application_id": r.application_id, "recording_id": r.recording_id}
        for r in reader.recordings()
    ]
    timelines = set()
    entities = {}
    for chunk in reader.stream().to_chunks():
        batch = chunk.to_record_batch()
        entity = entities.setdefault(chunk.entity_path, {"static": {}, "frames": {}})
        timelines.update(chunk.timeline_names)
        for row in batch.to_pylist():
            row.pop(ROW_ID, None)
            if chunk.is_static:
                target = entity["static"]
            else:
                if FRAME not in row or row[FRAME] is None:
                    raise SystemExit(f"{chunk.entity_path}: a row without a frame: {row}")
                target = entity["frames"].setdefault(str(row.pop(FRAME)), {})
            for name, value in row.items():
                if value is None:
                    continue
                target[name] = plain(name, value)
    json.dump(
        {
            "version": rerun.__version__,
            "recordings": recordings,
            "timelines": sorted(timelines),
            "entities": entities,
        },
        sys.stdout,
        allow_nan=False,
    )
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
