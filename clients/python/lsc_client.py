"""A small Python client of a running `lscd`: its status, events and control over iceoryx2.

The wire contract is written down in docs/protocol.md; the ctypes classes here follow it field
for field, and each carries the exact iceoryx2 type name of its Rust twin (`type_name()`), since
iceoryx2 refuses a service whose type name, size or alignment differ. Needs the Python package
`iceoryx2` of the same minor version as the daemon's crate (0.10.x).

    import lsc_client
    with lsc_client.Daemon("demo") as d:
        print(d.status().state_name(), d.status().header.sim_time_s)
        print(d.control("pause").message_text())
        print(d.control("resume").message_text())

The fields slice is cut by the fields catalogue of docs/protocol.md, read from the document at
run time (`fields_catalogue()`; the document's table is checked against the daemon's catalogue by
`cargo test -p lsc-shared --test protocol_doc`), so entries are found by name:

        f = d.fields()
        f["fields"]["packing_fraction"]["value"]   # ny * nz floats, cell (iy, iz) at iz * ny + iy

Run as a script it prints the layout of every type as JSON (`--layout`), which the end-to-end
test compares with the Rust types.
"""

import ctypes
import json
import math
import os
import sys
import time

PROTOCOL_VERSION = 2
"""Version of the payload types and service settings (service attribute `lsc.protocol`)."""
PROTOCOL_ATTRIBUTE = "lsc.protocol"
MAGIC = int.from_bytes(b"LSC\0", "little")
"""First word of every frame header and control request."""
TEXT_BYTES = 240
MAX_ERROR_TARGETS = 4
FLOATS_PER_PARTICLE = 7
"""x, y, z (m), then the orientation quaternion w, x, y, z, per particle."""
FLOATS_PER_GRAIN = 4
"""The long axis x, y, z and theta_x (rad), per grain of a grains frame (NaN for a sphere)."""
FLOATS_PER_SPHERE = 7
"""x, y, z (m), radius (m), vx, vy, vz (m/s), per subsphere of a grains frame."""

RUN_STATES = ["filling", "running", "paused", "halted", "finished", "stopping"]
"""Names of the RunState codes 0, 1, 2, ..."""
EVENT_KINDS = [
    "started", "walls_started", "paused", "resumed", "stepped", "wall_velocity",
    "averaging_window", "rate", "end_time", "checkpoint", "warning", "guard_tripped",
    "finished", "stopping", "time_step",
]
"""Names of the EventKind codes 0, 1, 2, ..."""
COMMANDS = [
    "pause", "resume", "step", "set wall-velocity", "set averaging-from", "set publish-rate",
    "set record-particles-rate", "set end-time", "set checkpoint-every", "checkpoint", "stop",
    "set record-fields-rate", "rewind",
]
"""Names of the Command codes 0, 1, 2, ... (as `lsc ctl` spells them)."""
REPLY_CODES = [
    "ok", "invalid value", "not allowed", "unknown command", "version mismatch", "failed",
    "bad magic",
]
"""Names of the ReplyCode codes 0, 1, 2, ... (a code not listed reads as "failed")."""
STEADY_STATES = ["unknown", "steady", "drifting"]
"""Names of the SteadyState codes 0, 1, 2 of StatusFrame.steady_state."""
SHAPES = {"cells", "y", "z", "scalar"}
"""Shapes of a fields catalogue entry: one value per y-z cell, per y column, per z row, or one."""
PROTOCOL_DOC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs",
                            "protocol.md")
"""Where the wire contract is (override with `LSC_PROTOCOL_DOC` or the `doc` argument)."""
STREAMS = {"status": 1, "fields": 2, "particles": 3, "events": 4, "grains": 5}
"""Event ids on `lsc/N/notify`: which stream has a new sample."""

# Service settings (docs/protocol.md, "Services"): a client opens with the daemon's own.
MAX_STATUS_READERS = 64
MAX_VIEWS = 16
MAX_CONTROLLERS = 16
MAX_NODES = MAX_STATUS_READERS + MAX_CONTROLLERS + 2
EVENT_HISTORY = 64


def fields_catalogue(doc=None):
    """The fields catalogue of the wire contract (docs/protocol.md, section "Fields catalogue"),
    in slice order: a list of dicts with `index`, `name`, `symbol`, `unit`, `shape` (one of
    SHAPES) and `meaning`. Raises ValueError when the document has no such table."""
    path = doc or os.environ.get("LSC_PROTOCOL_DOC") or PROTOCOL_DOC
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    heading = "### Fields catalogue"
    if heading not in lines:
        raise ValueError(f"{path}: no section {heading!r}")
    table = []
    for line in lines[lines.index(heading) + 1 :]:
        if line.startswith("#"):
            break
        if line.startswith("|"):
            table.append([c.strip().replace("`", "") for c in line.strip().strip("|").split("|")])
    if len(table) < 3:
        raise ValueError(f"{path}: the fields catalogue has no rows")
    columns, entries = table[0], []
    for i, row in enumerate(table[2:]):
        entry = dict(zip(columns, row))
        if entry.get("index") != str(i) or entry.get("shape") not in SHAPES:
            raise ValueError(f"{path}: fields catalogue row {i} is {row}")
        entry["index"] = i
        entries.append(entry)
    return entries


def _values_of(shape, ny, nz):
    """Values of an entry of `shape` on a grid of ny x nz cells."""
    return {"cells": ny * nz, "y": ny, "z": nz, "scalar": 1}[shape]


def decode_fields(header, data, catalogue):
    """A fields slice `data` (floats) with its FieldsHeader, cut by `catalogue`: a dict with
    `header`, `y_edges`, `z_edges` (m) and `fields`, by name: {"value", "error" (lists of
    floats, NaN where undefined), "unit", "shape", "symbol"}."""
    ny, nz = header.ny, header.nz
    at = ny + nz + 2
    fields = {}
    for e in catalogue:
        n = _values_of(e["shape"], ny, nz)
        fields[e["name"]] = {
            "value": data[at : at + n],
            "error": data[at + n : at + 2 * n],
            "unit": e["unit"],
            "shape": e["shape"],
            "symbol": e["symbol"],
        }
        at += 2 * n
    if len(data) < at:
        raise ValueError(f"fields slice of {len(data)} floats for {ny} x {nz} cells: needs {at}")
    return {
        "header": header,
        "y_edges": data[: ny + 1],
        "z_edges": data[ny + 1 : ny + nz + 2],
        "fields": fields,
    }


def process_alive(pid):
    """True when process `pid` exists and is not a zombie (Linux /proc): how a client tells
    that a daemon died, since a killed daemon announces nothing."""
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8", errors="replace") as f:
            stat = f.read()
    except OSError:
        return False
    state = stat.rsplit(")", 1)[-1].split()
    return bool(state) and state[0] not in ("Z", "X")


def _floats(sample, expected, what):
    """The first `expected` floats of a slice sample (raises ValueError when it has fewer)."""
    payload = sample.payload()
    # Python iceoryx2 0.10 gives a slice's length in bytes, not in elements.
    present = payload.number_of_elements
    if present not in (expected, expected * ctypes.sizeof(ctypes.c_float)):
        raise ValueError(
            f"{what} frame of {present} (bytes or floats): allowed {expected} floats"
        )
    return (ctypes.c_float * expected).from_address(payload.data_ptr)[:]


def _named(rust_name):
    """Class decorator: the iceoryx2 type name of the Rust type."""

    def decorate(cls):
        cls.type_name = classmethod(lambda _cls: rust_name)
        return cls

    return decorate


@_named("lsc::FrameHeader")
class FrameHeader(ctypes.Structure):
    """Header of every frame: magic, version, sequence number, step, simulated time (s)."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("sim_time_s", ctypes.c_double),
    ]

    def check(self):
        """Raise ValueError unless the frame is of this protocol version."""
        if self.magic != MAGIC:
            raise ValueError(f"not an lsc frame (magic {self.magic:#010x})")
        if self.version != PROTOCOL_VERSION:
            raise ValueError(
                f"the daemon speaks protocol version {self.version}, this client "
                f"{PROTOCOL_VERSION}"
            )


@_named("lsc::Text")
class Text(ctypes.Structure):
    """UTF-8 text of at most TEXT_BYTES bytes: its length, then the bytes."""

    _fields_ = [("len", ctypes.c_uint32), ("bytes", ctypes.c_ubyte * TEXT_BYTES)]

    def __str__(self):
        n = min(self.len, TEXT_BYTES)
        return bytes(self.bytes[:n]).decode("utf-8", errors="replace")


@_named("lsc::ErrorTarget")
class ErrorTarget(ctypes.Structure):
    """One target of `lscd run --until-error`."""

    _fields_ = [
        ("catalogue_index", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("target", ctypes.c_double),
        ("current", ctypes.c_double),
        ("projected_wall_s", ctypes.c_double),
    ]


@_named("lsc::StatusFrame")
class StatusFrame(ctypes.Structure):
    """The daemon's status, published a few times a second (SI units; NaN where undefined)."""

    _fields_ = [
        ("header", FrameHeader),
        ("state", ctypes.c_uint32),
        ("pid", ctypes.c_uint32),
        ("threads", ctypes.c_uint32),
        ("recording", ctypes.c_uint32),
        ("dt_s", ctypes.c_double),
        ("end_time_s", ctypes.c_double),
        ("steps_per_second", ctypes.c_double),
        ("eta_s", ctypes.c_double),
        ("kinetic_energy_j", ctypes.c_double),
        ("max_overlap_fraction", ctypes.c_double),
        ("contacts", ctypes.c_uint64),
        ("spheres", ctypes.c_uint64),
        ("grains", ctypes.c_uint64),
        ("wall_velocity_m_s", ctypes.c_double),
        ("target_wall_velocity_m_s", ctypes.c_double),
        ("averaging_from_s", ctypes.c_double),
        ("averaged_time_s", ctypes.c_double),
        ("averaging_samples", ctypes.c_uint64),
        ("theta_x_band_rad", ctypes.c_double),
        ("theta_x_band_error_rad", ctypes.c_double),
        ("packing_fraction_band", ctypes.c_double),
        ("packing_fraction_band_error", ctypes.c_double),
        ("friction_coefficient_band", ctypes.c_double),
        ("friction_coefficient_band_error", ctypes.c_double),
        ("status_rate_hz", ctypes.c_double),
        ("fields_rate_hz", ctypes.c_double),
        ("particles_rate_hz", ctypes.c_double),
        ("record_particles_rate_hz", ctypes.c_double),
        ("record_fields_rate_hz", ctypes.c_double),
        ("checkpoint_every_s", ctypes.c_double),
        ("last_checkpoint_step", ctypes.c_uint64),
        ("events", ctypes.c_uint64),
        ("scene", Text),
        ("error_targets", ErrorTarget * MAX_ERROR_TARGETS),
        ("error_target_count", ctypes.c_uint32),
        ("steady_state", ctypes.c_uint32),
        ("steady_state_drift", ctypes.c_double),
        ("started_unix_s", ctypes.c_double),
        ("rate_window_s", ctypes.c_double),
        ("cpu_cores", ctypes.c_double),
        ("memory_bytes", ctypes.c_uint64),
        ("process_threads", ctypes.c_uint32),
        ("reserved_process", ctypes.c_uint32),
        ("recording_bytes", ctypes.c_uint64),
        ("free_disk_bytes", ctypes.c_uint64),
        ("last_checkpoint_unix_s", ctypes.c_double),
        ("recording_path", Text),
        ("checkpoint_path", Text),
        ("log_path", Text),
    ]

    def state_name(self):
        """The run state by name."""
        return RUN_STATES[self.state] if self.state < len(RUN_STATES) else "unknown"


@_named("lsc::EventFrame")
class EventFrame(ctypes.Structure):
    """One event of the run: what happened, in words and as numbers."""

    _fields_ = [
        ("header", FrameHeader),
        ("kind", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("value", ctypes.c_double),
        ("previous", ctypes.c_double),
        ("text", Text),
    ]

    def kind_name(self):
        """The event kind by name."""
        return EVENT_KINDS[self.kind] if self.kind < len(EVENT_KINDS) else "warning"


@_named("lsc::FieldsHeader")
class FieldsHeader(ctypes.Structure):
    """User header of `lsc/N/fields` (the payload is a slice of f32)."""

    _fields_ = [
        ("header", FrameHeader),
        ("ny", ctypes.c_uint32),
        ("nz", ctypes.c_uint32),
        ("samples", ctypes.c_uint64),
        ("complete_batches", ctypes.c_uint64),
        ("window_from_s", ctypes.c_double),
        ("averaged_time_s", ctypes.c_double),
        ("x_length_m", ctypes.c_double),
    ]


@_named("lsc::ParticlesHeader")
class ParticlesHeader(ctypes.Structure):
    """User header of `lsc/N/particles` (the payload is `count` x 7 f32)."""

    _fields_ = [
        ("header", FrameHeader),
        ("total", ctypes.c_uint64),
        ("count", ctypes.c_uint64),
        ("stride", ctypes.c_uint32),
        ("floats_per_particle", ctypes.c_uint32),
    ]


@_named("lsc::GrainsHeader")
class GrainsHeader(ctypes.Structure):
    """User header of `lsc/N/grains`: the payload is `grain_count` x 4 f32 (axis, theta_x),
    `grain_count` sphere counts (f32) and `sphere_count` x 7 f32 (x, y, z, r, vx, vy, vz)."""

    _fields_ = [
        ("header", FrameHeader),
        ("total", ctypes.c_uint64),
        ("grain_count", ctypes.c_uint32),
        ("sphere_count", ctypes.c_uint32),
        ("stride", ctypes.c_uint32),
        ("floats_per_grain", ctypes.c_uint32),
        ("floats_per_sphere", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
    ]


@_named("lsc::ControlRequest")
class ControlRequest(ctypes.Structure):
    """A control request: command code, value (SI) and count, with magic and version."""

    _fields_ = [
        ("magic", ctypes.c_uint32),
        ("version", ctypes.c_uint32),
        ("id", ctypes.c_uint64),
        ("command", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("value", ctypes.c_double),
        ("count", ctypes.c_uint64),
    ]


@_named("lsc::ControlReply")
class ControlReply(ctypes.Structure):
    """The reply: outcome, state afterwards, value in effect and a message."""

    _fields_ = [
        ("header", FrameHeader),
        ("code", ctypes.c_uint32),
        ("state", ctypes.c_uint32),
        ("value", ctypes.c_double),
        ("message", Text),
    ]

    def code_name(self):
        """The reply code by name."""
        return REPLY_CODES[self.code] if self.code < len(REPLY_CODES) else "failed"

    def message_text(self):
        """The message as a str."""
        return str(self.message)


TYPES = [
    FrameHeader, Text, ErrorTarget, StatusFrame, EventFrame, FieldsHeader, ParticlesHeader,
    GrainsHeader, ControlRequest, ControlReply,
]


def layout():
    """Every type's name, size, alignment and fields (name, offset, size), bytes."""
    out = {}
    for t in TYPES:
        fields = [[name, getattr(t, name).offset, getattr(t, name).size] for name, _ in t._fields_]
        out[t.__name__] = {
            "type_name": t.type_name(),
            "size": ctypes.sizeof(t),
            "alignment": ctypes.alignment(t),
            "fields": fields,
        }
    return out


def bus_config(iox2, domain=None):
    """The iceoryx2 config of the user's bus: root `/tmp/lsc-<uid>/` and file prefix
    `lsc-<uid>_`, or `/tmp/lsc-<uid>/TAG/` and `lsc-<uid>-TAG_` for `LSC_BUS_DOMAIN=TAG`."""
    uid = os.geteuid()
    domain = os.environ.get("LSC_BUS_DOMAIN") if domain is None else domain
    root, prefix = f"/tmp/lsc-{uid}/", f"lsc-{uid}_"
    if domain:
        root, prefix = f"{root}{domain}/", f"lsc-{uid}-{domain}_"
    if not os.path.isdir(root):
        raise ConnectionError(f"no lsc bus at {root} (no daemon of this user has run)")
    config = iox2.config.default()
    config.global_cfg.root_path = iox2.Path.new(root)
    config.global_cfg.prefix = iox2.FileName.new(prefix)
    return config


class Daemon:
    """The services of daemon `name`: its status and events subscribed, its control port."""

    def __init__(self, name, domain=None):
        import iceoryx2 as iox2

        self._iox2 = iox2
        self.name = name
        self.node = (
            iox2.NodeBuilder.new()
            .config(bus_config(iox2, domain))
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        required = iox2.AttributeVerifier.new().require(
            iox2.AttributeKey.new(PROTOCOL_ATTRIBUTE), iox2.AttributeValue.new(str(PROTOCOL_VERSION))
        )
        service = lambda stream: self.node.service_builder(  # noqa: E731
            iox2.ServiceName.new(f"lsc/{name}/{stream}")
        )
        status = (
            service("status")
            .publish_subscribe(StatusFrame)
            .max_publishers(1)
            .max_subscribers(MAX_STATUS_READERS)
            .max_nodes(MAX_NODES)
            .history_size(1)
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(True)
            .open_with_attributes(required)
        )
        events = (
            service("events")
            .publish_subscribe(EventFrame)
            .max_publishers(1)
            .max_subscribers(MAX_STATUS_READERS)
            .max_nodes(MAX_NODES)
            .history_size(EVENT_HISTORY)
            .subscriber_max_buffer_size(EVENT_HISTORY)
            .enable_safe_overflow(True)
            .open_with_attributes(required)
        )
        control = (
            service("control")
            .request_response(ControlRequest, ControlReply)
            .max_servers(1)
            .max_clients(MAX_CONTROLLERS)
            .max_nodes(MAX_NODES)
            .max_active_requests_per_client(4)
            .max_response_buffer_size(4)
            .enable_safe_overflow_for_requests(True)
            .enable_safe_overflow_for_responses(True)
            .open_with_attributes(required)
        )
        self._status = status.subscriber_builder().create()
        self._events = events.subscriber_builder().create()
        self._control = control.client_builder().create()
        self._service = service
        self._required = required
        self._grains = None
        self._fields = None
        self._particles = None
        self._notify = None
        self._catalogue = None
        self._latest = None
        self._next_id = 1

    def __enter__(self):
        return self

    def __exit__(self, *_):
        self.close()

    def close(self):
        """Release the ports (the node goes with the last reference to it)."""
        ports = (self._control, self._events, self._status, self._grains, self._fields,
                 self._particles, self._notify)
        for port in ports:
            if port is not None:
                port.delete()
        self.node = None

    def status(self, timeout_s=5.0):
        """The newest status frame (waits up to `timeout_s` for the first)."""
        deadline = time.monotonic() + timeout_s
        while True:
            while True:
                sample = self._status.receive()
                if sample is None:
                    break
                frame = StatusFrame.from_buffer_copy(sample.payload().contents)
                frame.header.check()
                self._latest = frame
                sample.delete()
            if self._latest is not None or time.monotonic() > deadline:
                break
            time.sleep(0.02)
        if self._latest is None:
            raise TimeoutError(f"no status from daemon {self.name} within {timeout_s} s")
        return self._latest

    def grains(self, timeout_s=5.0):
        """The next grains frame, as a dict: `header` (the GrainsHeader) and `grains`, a list of
        {"id", "axis", "theta_x_rad", "spheres": [(x, y, z, r, vx, vy, vz), ...]}; grain k is
        grain k * stride of the run. The daemon builds grains only while someone subscribes, so
        the first call subscribes and waits (up to `timeout_s`) for the next particles period
        (the service keeps no history: the frame is never older than the subscription)."""
        iox2 = self._iox2
        if self._grains is None:
            self._grains = (
                self._service("grains")
                .publish_subscribe(iox2.Slice[ctypes.c_float])
                .user_header(GrainsHeader)
                .max_publishers(1)
                .max_subscribers(MAX_VIEWS)
                .max_nodes(MAX_NODES)
                .history_size(0)
                .subscriber_max_buffer_size(2)
                .enable_safe_overflow(True)
                .open_with_attributes(self._required)
                .subscriber_builder()
                .create()
            )
        deadline = time.monotonic() + timeout_s
        while True:
            sample = self._grains.receive()
            if sample is not None:
                break
            if time.monotonic() > deadline:
                raise TimeoutError(f"no grains from daemon {self.name} within {timeout_s} s")
            time.sleep(0.02)
        header = GrainsHeader.from_buffer_copy(sample.user_header().contents)
        header.header.check()
        n, m = header.grain_count, header.sphere_count
        expected = n * (FLOATS_PER_GRAIN + 1) + m * FLOATS_PER_SPHERE
        try:
            data = _floats(sample, expected, f"grains ({n} grains, {m} spheres)")
        finally:
            sample.delete()
        counts = [int(c) for c in data[n * FLOATS_PER_GRAIN : n * (FLOATS_PER_GRAIN + 1)]]
        spheres = data[n * (FLOATS_PER_GRAIN + 1) :]
        grains, first = [], 0
        for k in range(n):
            g = data[k * FLOATS_PER_GRAIN : (k + 1) * FLOATS_PER_GRAIN]
            own = [
                tuple(spheres[j * FLOATS_PER_SPHERE : (j + 1) * FLOATS_PER_SPHERE])
                for j in range(first, first + counts[k])
            ]
            first += counts[k]
            grains.append(
                {"id": k * header.stride, "axis": g[:3], "theta_x_rad": g[3], "spheres": own}
            )
        return {"header": header, "grains": grains}

    def _slice_subscriber(self, stream, header_type):
        """A subscriber of slice service `stream` (fields or particles: history 1)."""
        iox2 = self._iox2
        return (
            self._service(stream)
            .publish_subscribe(iox2.Slice[ctypes.c_float])
            .user_header(header_type)
            .max_publishers(1)
            .max_subscribers(MAX_VIEWS)
            .max_nodes(MAX_NODES)
            .history_size(1)
            .subscriber_max_buffer_size(2)
            .enable_safe_overflow(True)
            .open_with_attributes(self._required)
            .subscriber_builder()
            .create()
        )

    def _newest(self, subscriber, what, timeout_s):
        """The newest sample of `subscriber`, waiting up to `timeout_s` for one."""
        deadline = time.monotonic() + timeout_s
        newest = None
        while True:
            while True:
                sample = subscriber.receive()
                if sample is None:
                    break
                if newest is not None:
                    newest.delete()
                newest = sample
            if newest is not None:
                return newest
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {what} from daemon {self.name} within {timeout_s} s")
            time.sleep(0.02)

    def fields(self, timeout_s=5.0, doc=None):
        """The newest fields frame, cut by the fields catalogue of the document (see
        `decode_fields`): entries by name, e.g. `["fields"]["theta_x"]["value"]`."""
        if self._catalogue is None:
            self._catalogue = fields_catalogue(doc)
        if self._fields is None:
            self._fields = self._slice_subscriber("fields", FieldsHeader)
        sample = self._newest(self._fields, "fields", timeout_s)
        try:
            header = FieldsHeader.from_buffer_copy(sample.user_header().contents)
            header.header.check()
            ny, nz = header.ny, header.nz
            length = ny + nz + 2 + sum(
                2 * _values_of(e["shape"], ny, nz) for e in self._catalogue
            )
            data = _floats(sample, length, f"fields ({ny} x {nz} cells)")
        finally:
            sample.delete()
        return decode_fields(header, data, self._catalogue)

    def particles(self, timeout_s=5.0):
        """The newest particles frame: `header` (the ParticlesHeader) and `particles`, a list of
        (x, y, z, qw, qx, qy, qz) per grain sent (every stride-th)."""
        if self._particles is None:
            self._particles = self._slice_subscriber("particles", ParticlesHeader)
        sample = self._newest(self._particles, "particles", timeout_s)
        try:
            header = ParticlesHeader.from_buffer_copy(sample.user_header().contents)
            header.header.check()
            n = FLOATS_PER_PARTICLE
            data = _floats(sample, header.count * n, f"particles ({header.count} grains)")
        finally:
            sample.delete()
        rows = [tuple(data[k * n : (k + 1) * n]) for k in range(header.count)]
        return {"header": header, "particles": rows}

    def notifications(self, wait_s=1.0):
        """The stream names notified on `lsc/N/notify` within `wait_s` (the listener is created
        by the first call; ids before it are not seen)."""
        iox2 = self._iox2
        if self._notify is None:
            self._notify = (
                self._service("notify")
                .event()
                .max_notifiers(1)
                .max_listeners(MAX_STATUS_READERS)
                .max_nodes(MAX_NODES)
                .event_id_max_value(8)
                .open_with_attributes(self._required)
                .listener_builder()
                .create()
            )
        names = {v: k for k, v in STREAMS.items()}
        seen = []
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            for activation in self._notify.try_wait():
                value = activation.id.as_value
                seen.append(names.get(value, f"id {value}"))
            time.sleep(0.02)
        return seen

    def alive(self):
        """Whether the daemon's process (the `pid` of its last status) still exists: a daemon
        killed with SIGKILL announces nothing, its status just stops."""
        return process_alive(self.status().pid)

    def events(self):
        """The events received since the last call (the service keeps the last 64)."""
        out = []
        while True:
            sample = self._events.receive()
            if sample is None:
                return out
            out.append(EventFrame.from_buffer_copy(sample.payload().contents))
            sample.delete()

    def control(self, command, value=math.nan, count=0, timeout_s=5.0, magic=MAGIC):
        """Send `command` (a name of COMMANDS) and return the ControlReply (`magic` other than
        MAGIC only to see how the daemon answers a request that is not LSC's)."""
        if command not in COMMANDS:
            raise ValueError(f"command = {command!r}: allowed {', '.join(COMMANDS)}")
        request = ControlRequest(
            magic=magic,
            version=PROTOCOL_VERSION,
            id=self._next_id,
            command=COMMANDS.index(command),
            reserved=0,
            value=value,
            count=count,
        )
        self._next_id += 1
        pending = self._control.send_copy(request)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            response = pending.receive()
            if response is not None:
                reply = ControlReply.from_buffer_copy(response.payload().contents)
                response.delete()
                pending.delete()
                return reply
            time.sleep(0.01)
        pending.delete()
        raise TimeoutError(f"no reply from daemon {self.name} to {command} within {timeout_s} s")


if __name__ == "__main__":
    if sys.argv[1:] == ["--layout"]:
        print(json.dumps(layout()))
    else:
        print("usage: lsc_client.py --layout", file=sys.stderr)
        sys.exit(2)
