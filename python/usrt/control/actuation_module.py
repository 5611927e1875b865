"""The six-motor actuation module: which motor drives which cable, through what spool
and gearbox, with what encoder and limits -- and the setpoints it needs to play a solved
trajectory.

Conventions (SI; angles of the motor shaft):

* positive motor rotation pays cable out (the cable displacement delta grows); a motor
  mounted the other way has ``direction = -1``;
* position = direction * gear_ratio * delta_cmd / spool_radius (rad), in encoder counts
  counts_per_rev / (2 pi) per rad, plus ``zero_counts``;
* the commanded displacement is the solved (geometric) displacement of each cable, plus
  ``slack_margin`` for a slack cable (the follower), so that it never pulls; the margin
  eases in over ``slack_ramp`` seconds after the cable goes slack and out over as many
  before it is taut again (the whole trajectory is known) along a quintic smoothstep, so
  that neither the position nor the speed nor the acceleration setpoint jumps;
* torque feed-forward = -direction * T * spool_radius / gear_ratio: a tension unwinds the
  spool, so the motor holds against it. T is the tension at the motor: with friction in the
  routing holes (``mu_cable``, docs/model.md section 10) that is the tie-off tension through the
  capstan gain (``Solution.motor_tensions``).

On the bus (:mod:`usrt.control.controller`) each motor is a CiA 402 drive with a CANopen
node id; the ``[can]`` table of a module file holds the bus and cycle settings.
"""

import difflib
import math
from dataclasses import dataclass, field, fields
from typing import List, Optional

import numpy as np

from usrt.control.control_settings import CONTROL_FIELDS, ControlSettings
from usrt.errors import InputError
from usrt.toml_file import load_toml

#: axes a drive may have: one RPDO and one TPDO each, with their predefined COB-IDs (CiA 301)
MAX_AXES = 4


def smoothstep(x):
    """The quintic 6x^5 - 15x^4 + 10x^3 from 0 to 1 on [0, 1]: zero slope and curvature at
    both ends; its slope peaks at 15/8, its curvature at 10/sqrt(3)."""
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _real(v):
    """A number, and not a boolean (True is an int to Python, not to a module file)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _integer(v):
    return isinstance(v, int) and not isinstance(v, bool)


class SetpointLimitError(InputError):
    """A setpoint exceeds a motor limit; the message names the sample and the motor."""

    def __init__(self, message, sample=None, motor=None):
        super().__init__(message)
        self.sample = sample
        self.motor = motor


@dataclass
class Motor:
    name: str
    segment: int                         # 1-based
    cable: int                           # 1-based, within the segment
    direction: int = 1                   # +1: positive rotation pays out
    spool_radius: float = 0.010          # m
    gear_ratio: float = 10.0             # motor turns per spool turn
    counts_per_rev: int = 4096           # encoder counts per motor revolution
    zero_counts: int = 0                 # encoder reading at delta = 0
    torque_constant: float = 0.06        # N m / A (for current readings and limits)
    position_limit: float = 1.5e6        # counts, |position - zero_counts|
    velocity_limit: float = 600.0        # rad/s at the motor shaft
    # rad/s^2 at the motor shaft: below the 25 000 rad/s^2 the default torque limit gives firmware_sim's
    # default rotor (2e-5 kg m^2), the rest left to the position loop and the cable loads
    acceleration_limit: float = 20_000.0
    torque_limit: float = 0.5            # N m at the motor shaft
    node_id: int = 0                     # CANopen node id 1..127 (0: its place in the list, from 1)
    axis: int = 1                        # its axis on a multi-axis drive (CiA 301 logical device), 1..4
    rated_torque: float = 0.5            # N m, the drive's 0x6076: torque offset and actual are per mille of it
    following_error_limit: float = 1000  # counts: the controller quick-stops beyond it

    def validate(self, n_segments):
        where = f"motor {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"{where}: name must be a non-empty string")
        if not _integer(self.segment) or not 1 <= self.segment <= n_segments:
            raise InputError(f"{where}: segment {self.segment} is not in 1..{n_segments}")
        if not _integer(self.cable) or self.cable not in (1, 2, 3):
            raise InputError(f"{where}: cable {self.cable} is not 1, 2 or 3")
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise InputError(f"{where}: direction must be 1 or -1, got {self.direction}")
        for name in ("spool_radius", "gear_ratio", "torque_constant", "position_limit", "velocity_limit",
                     "acceleration_limit", "torque_limit", "rated_torque", "following_error_limit"):
            v = getattr(self, name)
            if not (_real(v) and math.isfinite(v) and v > 0):
                raise InputError(f"{where}: {name} must be a finite number > 0, got {v!r}")
        if not (_integer(self.counts_per_rev) and self.counts_per_rev > 0):
            raise InputError(f"{where}: counts_per_rev must be a positive integer, got {self.counts_per_rev!r}")
        if not (_integer(self.node_id) and 1 <= self.node_id <= 127):
            raise InputError(f"{where}: node_id must be a CANopen node id 1..127, got {self.node_id!r}")
        if not (_integer(self.axis) and 1 <= self.axis <= MAX_AXES):
            raise InputError(f"{where}: axis must be 1..{MAX_AXES} (a logical device of its drive), got {self.axis!r}")

    def counts_per_metre(self):
        return self.direction * self.gear_ratio / self.spool_radius * self.counts_per_rev / (2 * math.pi)


@dataclass
class Setpoints:
    """Per sample and motor: position (counts), velocity (rad/s) and torque feed-forward (N m)."""

    t: np.ndarray
    position: np.ndarray   # (samples, motors) int64 counts
    velocity: np.ndarray   # (samples, motors) rad/s
    torque: np.ndarray     # (samples, motors) N m
    motors: List[Motor]

    def header(self):
        cols = ["t"]
        for m in self.motors:
            cols += [f"{m.name}_counts", f"{m.name}_velocity", f"{m.name}_torque"]
        return cols


MOTOR_FIELDS = [f.name for f in fields(Motor)]


#: ``[can] host_loss_reaction``: what a drive does when the master's heartbeat stops, as its
#: abort connection option code 0x6007 (CiA 402) says it
HOST_LOSS_REACTIONS = {"disable-voltage": 2, "quick-stop": 3}


@dataclass
class CanSettings:
    """The bus and the cycle. ``interface`` and ``channel`` left unset fall back to
    python-can's configuration (environment, ``~/.canrc``), then to the ``virtual`` bus."""

    interface: Optional[str] = None
    channel: Optional[str] = None
    bitrate: Optional[int] = None         # bit/s; unset: python-can's configuration, else 1 Mbit/s
    rate_hz: float = 250.0                # SYNC (cycle) rate
    bus_load_limit: float = 0.70          # refuse configurations above this fraction
    heartbeat_ms: int = 100               # producer heartbeat time set on every drive
    heartbeat_loss_periods: int = 3       # heartbeat older than this many periods: drive lost
    tpdo_timeout_cycles: int = 3          # TPDO older than this many cycles: stale
    sync_loss_ms: int = 100               # no SYNC for this long: the master stops, the drives alarm (0x8700)
    host_node_id: int = 127               # the master's own node id: its heartbeat, 0x700 + it, once a cycle
    host_heartbeat_timeout_cycles: int = 10  # the drives' heartbeat consumer (0x1016): no master heartbeat for so long
    host_loss_reaction: str = "disable-voltage"  # ... and the drive does this (0x6007): or "quick-stop"
    enable_timeout_s: float = 0.5         # time allowed to reach OPERATION ENABLED
    boot_timeout_s: float = 1.0           # time allowed from the NMT reset to every boot-up
    sdo_timeout_s: float = 0.5            # a bring-up SDO's wait for its answer (canopen's own is 0.3 s)
    sdo_retries: int = 2                  # a bring-up SDO that gets no answer is sent again this many times
    approach_speed: float = 0.05          # move to the first setpoint at this fraction of the speed limit
    quick_stop_deceleration: float = 2000.0  # rad/s^2 at the motor, the drives' 0x6085
    refuse_torque_saturation: bool = False  # refuse a feed-forward at the torque limit, stop on a drive at it

    def validate(self):
        for name in ("rate_hz", "enable_timeout_s", "boot_timeout_s", "sdo_timeout_s", "quick_stop_deceleration"):
            v = getattr(self, name)
            if not (_real(v) and math.isfinite(v) and v > 0):
                raise InputError(f"[can] {name} must be a finite number > 0, got {v!r}")
        if not (_real(self.bus_load_limit) and 0 < self.bus_load_limit <= 1):
            raise InputError(f"[can] bus_load_limit must be a fraction in (0, 1], got {self.bus_load_limit!r}")
        if not (_real(self.approach_speed) and 0 < self.approach_speed <= 1):
            raise InputError(f"[can] approach_speed must be a fraction in (0, 1], got {self.approach_speed!r}")
        if not (_integer(self.sdo_retries) and 0 <= self.sdo_retries <= 10):
            raise InputError(f"[can] sdo_retries must be an integer in 0..10, got {self.sdo_retries!r}")
        for name in ("bitrate", "heartbeat_ms", "heartbeat_loss_periods", "tpdo_timeout_cycles", "sync_loss_ms"):
            v = getattr(self, name)
            if not (_integer(v) and v > 0) and not (name == "bitrate" and v is None):
                raise InputError(f"[can] {name} must be a positive integer, got {v!r}")
        if not isinstance(self.refuse_torque_saturation, bool):
            raise InputError(f"[can] refuse_torque_saturation must be true or false, got "
                             f"{self.refuse_torque_saturation!r}")
        if self.heartbeat_ms > 0xFFFF:
            raise InputError(f"[can] heartbeat_ms must fit the drive's 16-bit 0x1017, got {self.heartbeat_ms}")
        if not (_integer(self.host_node_id) and 1 <= self.host_node_id <= 127):
            raise InputError(f"[can] host_node_id must be a CANopen node id 1..127, got {self.host_node_id!r}")
        cycles = self.host_heartbeat_timeout_cycles
        if not (_integer(cycles) and cycles >= 2) or self.host_heartbeat_timeout_ms() > 0xFFFF:
            raise InputError(f"[can] host_heartbeat_timeout_cycles must be an integer >= 2 (the master's heartbeat "
                             f"goes out once a cycle) that fits the drives' 16-bit consumer time in ms, got {cycles!r}")
        if self.host_loss_reaction not in HOST_LOSS_REACTIONS:
            raise InputError(f"[can] host_loss_reaction must be one of {', '.join(HOST_LOSS_REACTIONS)}, got "
                             f"{self.host_loss_reaction!r}")
        if self.sync_loss_ms > 0xFFFF or self.sync_loss_ms * 1e-3 <= 2.0 / self.rate_hz:
            raise InputError(f"[can] sync_loss_ms must be more than two SYNC periods ({2e3 / self.rate_hz:g} ms) and "
                             f"fit the drive's 16-bit object, got {self.sync_loss_ms}")
        return self

    def host_heartbeat_timeout_ms(self):
        """The drives' heartbeat consumer time (0x1016, whole ms): the timeout's cycles, rounded up."""
        return math.ceil(self.host_heartbeat_timeout_cycles * 1e3 / self.rate_hz - 1e-9)


CAN_FIELDS = [f.name for f in fields(CanSettings)]


def _checked_trajectory(t, delta, T, taut, n_segments):
    """The arrays of a solved trajectory as :meth:`ActuationModule.resample` takes them.

    :raises ValueError: naming the argument whose shape does not fit ``t``."""
    t = np.asarray(t, float)
    if t.ndim != 1 or len(t) < 1 or not np.isfinite(t).all() or (np.diff(t) <= 0).any():
        raise ValueError(f"t: expected increasing finite times (samples,), got shape {t.shape}")
    delta, T = np.asarray(delta, float), np.asarray(T, float)
    for name, a, shape in (("delta", delta, (len(t), 3, n_segments)), ("T", T, (len(t), 3, n_segments))):
        if a.shape != shape:
            raise ValueError(f"{name}: expected shape {shape} for {len(t)} samples, got {a.shape}")
    taut = list(taut)
    if len(taut) != len(t):
        raise ValueError(f"taut: expected one entry per sample ({len(t)}), got {len(taut)}")
    for s, sets in enumerate(taut):
        if sets is not None and (len(sets) != n_segments or
                                 any(not set(c) <= {1, 2, 3} for c in sets)):
            raise ValueError(f"taut[{s}]: expected None or {n_segments} tuples of cable numbers 1..3, got {sets!r}")
    return t, delta, T, taut


@dataclass
class ActuationModule:
    motors: List[Motor] = field(default_factory=lambda: [
        Motor(name=f"m{3 * (k - 1) + j}", segment=k, cable=j) for k in (1, 2) for j in (1, 2, 3)])
    slack_margin: float = 0.002  # m paid out beyond a slack cable's geometric displacement
    slack_ramp: float = 0.05     # s over which that margin is paid out or taken back
    can: CanSettings = field(default_factory=CanSettings)
    control: ControlSettings = field(default_factory=ControlSettings)

    def validate(self, n_segments=2):
        if not (_real(self.slack_margin) and math.isfinite(self.slack_margin) and self.slack_margin >= 0):
            raise InputError(f"slack_margin must be a finite length >= 0 (m), got {self.slack_margin!r}")
        if not (_real(self.slack_ramp) and math.isfinite(self.slack_ramp) and self.slack_ramp > 0):
            raise InputError(f"slack_ramp must be a finite time > 0 (s), got {self.slack_ramp!r}")
        self.can.validate()
        self.control.validate()
        seen, nodes, names = {}, {}, set()
        for place, m in enumerate(self.motors, 1):
            if m.node_id == 0:
                m.node_id = place
            m.validate(n_segments)
            if m.name in names:
                raise InputError(f"two motors are named {m.name!r}: each names its columns in setpoints.csv")
            names.add(m.name)
            if (m.node_id, m.axis) in nodes:
                raise InputError(f"motors {nodes[m.node_id, m.axis]!r} and {m.name!r} are both axis {m.axis} of node "
                                 f"{m.node_id}")
            nodes[m.node_id, m.axis] = m.name
            key = (m.segment, m.cable)
            if key in seen:
                raise InputError(f"motors {seen[key]!r} and {m.name!r} both drive cable {m.cable} of segment {m.segment}")
            seen[key] = m.name
        host = self.can.host_node_id
        for m in self.motors:
            if m.node_id == host:
                raise InputError(f"[can] host_node_id {host} is the node id of the drive of motor {m.name!r}: the "
                                 f"master's heartbeat would be taken for that drive's")
        missing = [(k, j) for k in range(1, n_segments + 1) for j in (1, 2, 3) if (k, j) not in seen]
        if missing:
            raise InputError("no motor drives " + ", ".join(f"cable {j} of segment {k}" for k, j in missing))
        return self

    @classmethod
    def from_toml(cls, path, n_segments=2):
        """``slack_margin`` at the top, a ``[defaults]`` table of Motor fields, and one
        ``[[motor]]`` table per motor (name, segment, cable, and any Motor field), a
        ``[can]`` table of CanSettings fields and a ``[control]`` table of ControlSettings
        fields.

        :raises InputError: naming the file and the bad key or value.
        """
        data = load_toml(path, "module file")

        def check_keys(table, allowed, where):
            for key in table:
                if key not in allowed:
                    close = difflib.get_close_matches(key, allowed, n=1)
                    hint = f"; did you mean '{close[0]}'?" if close else ""
                    if not close and difflib.get_close_matches(key, MOTOR_FIELDS, n=1):
                        hint = "; motor fields go under [defaults] or [[motor]]"
                    raise InputError(f"{path}: unknown key '{key}' in {where}{hint}")

        check_keys(data, ["slack_margin", "slack_ramp", "defaults", "motor", "can", "control"], "the module")
        defaults = data.get("defaults", {})
        check_keys(defaults, [f for f in MOTOR_FIELDS if f not in ("name", "segment", "cable", "node_id", "axis")],
                   "[defaults]")
        check_keys(data.get("can", {}), CAN_FIELDS, "[can]")
        check_keys(data.get("control", {}), CONTROL_FIELDS, "[control]")
        module = cls() if "motor" not in data else cls(motors=[])
        module.can = CanSettings(**data.get("can", {}))
        module.control = ControlSettings(**data.get("control", {}))
        if "motor" in data:
            for i, table in enumerate(data["motor"]):
                check_keys(table, MOTOR_FIELDS, f"[[motor]] #{i + 1}")
                for need in ("segment", "cable"):
                    if need not in table:
                        raise InputError(f"{path}: [[motor]] #{i + 1} has no '{need}'")
                spec = dict(defaults, **table)
                spec.setdefault("name", f"m{i + 1}")
                module.motors.append(Motor(**spec))
        else:
            module.motors = [Motor(**dict(vars(m), **defaults)) for m in module.motors]
        for key in ("slack_margin", "slack_ramp"):
            if key in data:
                setattr(module, key, data[key])
        try:
            return module.validate(n_segments)
        except InputError as e:
            raise InputError(f"{path}: {e}") from None

    def slack_margins(self, t, taut):
        """(steps,) m: one cable's slack margin at the times t (s) given whether it is taut
        there (bool per sample): full while slack, eased to zero towards the taut samples
        on either side over ``slack_ramp`` (a smoothstep each way, their product where a
        short slack run has them overlap: C2, the margin's speed and acceleration start
        and end at zero). What :meth:`setpoints` pays out beyond a slack cable's displacement."""
        ease = lambda dt: smoothstep(np.clip(dt / self.slack_ramp, 0.0, 1.0))
        margin = np.zeros(len(t))
        s = 0
        while s < len(t):
            if taut[s]:
                s += 1
                continue
            e = s
            while e < len(t) and not taut[e]:
                e += 1
            start = t[s - 1] if s > 0 else -np.inf   # last taut sample before the slack run
            end = t[e] if e < len(t) else np.inf      # first taut sample after it
            run = t[s:e]
            margin[s:e] = self.slack_margin * ease(run - start) * ease(end - run)
            s = e
        return margin

    def resample(self, t, delta, T, taut, rate_hz=None):
        """The solved trajectory at the cycle rate (default ``can.rate_hz``), from t[0] to
        t[-1]: displacements and tensions linearly interpolated, taut sets held from the
        last sample at or before each cycle. Returns (t, delta, T, taut) for
        :meth:`setpoints`."""
        t, delta, T, taut = _checked_trajectory(t, delta, T, taut, len(self.motors) and
                                                 max(m.segment for m in self.motors))
        rate_hz = self.can.rate_hz if rate_hz is None else rate_hz
        if not (_real(rate_hz) and math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz: expected a finite rate > 0 Hz, got {rate_hz!r}")
        period = 1.0 / rate_hz
        cycles = np.arange(int(np.floor((t[-1] - t[0]) / period + 1e-9)) + 1) * period + t[0]
        flat = lambda a: np.asarray(a, float).reshape(len(t), -1)
        at = lambda a: np.stack([np.interp(cycles, t, col) for col in flat(a).T], axis=1).reshape(
            (len(cycles),) + np.shape(a)[1:])
        last = np.clip(np.searchsorted(t, cycles + 1e-12, side="right") - 1, 0, len(t) - 1)
        return cycles, at(delta), at(T), [taut[s] for s in last]

    def setpoints(self, t, delta, T, taut, lines=None):
        """Setpoints for a solved trajectory.

        t (samples,), delta and T (samples, 3, n_segments) -- the solved geometric cable
        displacements (m) and the tensions at the motors (N) -- and taut, per sample the taut cables of each
        segment (e.g. ((2, 3), (1, 2)), as ``StaticResult.taut``; None: none known, all slack).
        Velocities are central differences of the commanded displacement, accelerations
        central differences of the velocities.

        :raises SetpointLimitError: at the first sample and motor beyond a limit, or a
            sample that is not finite (it would never reach the bus); ``lines`` maps
            samples to file lines for the message.
        """
        t = np.asarray(t, float)
        n = len(t)
        label = (lambda s: f"line {lines[s]}") if lines is not None else (lambda s: f"sample {s}")
        # one motor (column) at a time where it can be, in place where it can be: a long
        # trajectory's setpoints are the largest arrays of a run, and their intermediates more
        cmd = np.empty((n, len(self.motors)))
        tension, easing = np.empty_like(cmd), np.empty(cmd.shape, dtype=bool)
        for i, m in enumerate(self.motors):
            k, j = m.segment - 1, m.cable - 1
            pulled = np.array([sets is not None and m.cable in sets[k] for sets in taut], dtype=bool)
            margin = self.slack_margins(t, pulled)
            easing[:, i] = (0 < margin) & (margin < self.slack_margin)
            cmd[:, i] = delta[:, j, k] + margin
            tension[:, i] = np.where(pulled, T[:, j, k], 0.0)
        bad = ~np.isfinite(cmd) | ~np.isfinite(tension)
        if bad.any():
            s, i = np.argwhere(bad)[0]
            raise SetpointLimitError(f"{label(s)}: motor {self.motors[i].name} has no finite setpoint "
                                     f"(the solution failed there)", s, self.motors[i].name)
        scale = np.array([m.counts_per_metre() for m in self.motors])
        zero = np.array([m.zero_counts for m in self.motors])
        counts = cmd * scale
        counts += zero
        position = np.rint(counts, out=counts).astype(np.int64)
        del counts
        velocity = cmd  # (the commanded displacements, turned into the motors' speeds in place)
        if n > 1:
            for i in range(len(self.motors)):
                velocity[:, i] = np.gradient(cmd[:, i], t)
        else:
            velocity[:] = 0.0
        velocity *= scale
        velocity *= 2 * math.pi
        velocity /= np.array([m.counts_per_rev for m in self.motors])
        torque = np.multiply(tension, [-m.direction * m.spool_radius / m.gear_ratio for m in self.motors], out=tension)
        acceleration = (lambda i: np.gradient(velocity[:, i], t)) if n > 1 else (lambda i: np.zeros(n))
        for what, magnitude, limit, unit in (
            ("position", lambda i: np.abs(position[:, i] - zero[i]), [m.position_limit for m in self.motors], "counts"),
            ("speed", lambda i: np.abs(velocity[:, i]), [m.velocity_limit for m in self.motors], "rad/s"),
            ("acceleration", lambda i: np.abs(acceleration(i)), [m.acceleration_limit for m in self.motors], "rad/s^2"),
            ("torque", lambda i: np.abs(torque[:, i]), [m.torque_limit for m in self.motors], "N m"),
        ):
            over = np.empty(cmd.shape, dtype=bool)
            for i in range(len(self.motors)):
                over[:, i] = magnitude(i) > limit[i]
            if over.any():
                s, i = np.argwhere(over)[0]
                m = self.motors[i]
                hint = (f" (its slack margin eases in or out there over slack_ramp = {self.slack_ramp:g} s: a longer "
                        f"ramp or a smaller slack_margin lowers it)") if easing[s, i] and what in ("speed", "acceleration") else ""
                raise SetpointLimitError(
                    f"{label(s)}: motor {m.name} (cable {m.cable} of segment {m.segment}) {what} "
                    f"{magnitude(i)[s]:.4g} {unit} exceeds its limit {limit[i]:.4g} {unit}{hint}", s, m.name)
        return Setpoints(t=t, position=position, velocity=velocity, torque=torque, motors=self.motors)
