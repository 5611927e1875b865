"""Fault injection for the simulated module, and its text form for the command lines.

One fault a spec, ``KIND=VALUE``::

    drop=0.05                 every drive drops 5 % of the frames it sends and receives once
                              the cycles run (seeded; drop=0.05@1.0 from 1.0 s)
    silent=3@0.2              drive 3 stops transmitting at 0.2 s of module time
    silent-heartbeat=3@0.2    drive 3 stops only its heartbeat at 0.2 s
    emcy=2@0.3:overcurrent    drive 2 faults at 0.3 s with EMCY 0x2310 (or following-error: 0x8611)
    refuse=4:OPERATION ENABLED  drive 4 never enters that CiA 402 state
    sync-deaf=5@0.3           drive 5 hears no SYNC from 0.3 s (no TPDO, then its SYNC loss alarm)
    interpolation=2:0.002     drive 2 keeps its 0x60C2 interpolation period at 2 ms, whatever is written
    boot=3:0.4                drive 3 sends its boot-up 0.4 s (wall clock) after each NMT reset
    send-errors=0.2:3         the master's bus fails 3 sends from 0.2 s (usrt-run --sim only)
"""

import random
from dataclasses import dataclass, field
from typing import Dict, Optional

import can

from usrt.control.cia402 import STATES
from usrt.errors import InputError

EMCY_CODES = {"overcurrent": 0x2310, "following-error": 0x8611}


@dataclass
class DriveFaults:
    silent_at: Optional[float] = None      # s: stops transmitting
    heartbeat_only: bool = False           # ... only its heartbeat
    emcy_at: Optional[float] = None        # s: faults and sends an EMCY
    emcy_code: int = 0x2310
    refuse: tuple = ()                     # CiA 402 states it will not enter
    sync_deaf_at: Optional[float] = None   # s: hears no SYNC from then on
    interpolation_s: Optional[float] = None  # its 0x60C2 stays this, whatever is written
    boot_delay_s: float = 0.0              # s of wall clock from an NMT reset to the boot-up


@dataclass
class FaultPlan:
    drop_fraction: float = 0.0
    drop_from: float = 0.0                  # s of module time (drops start after it)
    seed: int = 0
    drives: Dict[int, DriveFaults] = field(default_factory=dict)
    master_send_errors_at: Optional[float] = None  # s of controller time
    master_send_errors: int = 0

    def drive(self, node_id):
        return self.drives.setdefault(node_id, DriveFaults())

    def rng(self, node_id, axis=1):
        """The drop decisions of one drive (axis), the same on every run with the same seed."""
        return random.Random(self.seed * 1000 + node_id + 200 * (axis - 1))

    def add(self, spec):
        """Add one fault in its text form; :raises InputError: naming the spec."""
        kind, sep, value = spec.partition("=")
        try:
            if not sep:
                raise ValueError("expected KIND=VALUE")
            if kind == "drop":
                fraction, _, start = value.partition("@")
                self.drop_fraction, self.drop_from = float(fraction), _time(start or "0")
                if not 0 <= self.drop_fraction < 1:
                    raise ValueError("the fraction must be in [0, 1)")
            elif kind in ("silent", "silent-heartbeat"):
                node, at = _node_at(value)
                d = self.drive(node)
                d.silent_at, d.heartbeat_only = at, kind == "silent-heartbeat"
            elif kind == "emcy":
                where, _, name = value.partition(":")
                node, at = _node_at(where)
                name = name or "overcurrent"
                if name not in EMCY_CODES:
                    raise ValueError(f"EMCY {name!r} is not one of {', '.join(EMCY_CODES)}")
                d = self.drive(node)
                d.emcy_at, d.emcy_code = at, EMCY_CODES[name]
            elif kind == "refuse":
                node, _, state = value.partition(":")
                if state not in STATES:
                    raise ValueError(f"{state!r} is not a CiA 402 state ({', '.join(STATES)})")
                d = self.drive(_node(node))
                d.refuse = d.refuse + (state,)
            elif kind == "sync-deaf":
                node, at = _node_at(value)
                self.drive(node).sync_deaf_at = at
            elif kind in ("interpolation", "boot"):
                node, _, seconds = value.partition(":")
                d = self.drive(_node(node))
                if kind == "interpolation":
                    d.interpolation_s = _time(seconds)
                    if not 1e-6 <= d.interpolation_s <= 0.255:
                        raise ValueError("the interpolation period must be in 1 us .. 255 ms")
                else:
                    d.boot_delay_s = _time(seconds)
            elif kind == "send-errors":
                at, _, count = value.partition(":")
                self.master_send_errors_at, self.master_send_errors = _time(at), int(count or 1)
            else:
                raise ValueError("unknown fault kind")
        except ValueError as e:
            raise InputError(f"fault {spec!r}: {e}; see the fault kinds in the help") from None
        return self


def _node(text):
    node = int(text, 0)
    if not 1 <= node <= 127:
        raise ValueError(f"node id {node} is not in 1..127")
    return node


def _time(text):
    at = float(text)
    if not at >= 0:
        raise ValueError(f"time {text!r} must be >= 0 s")
    return at


def _node_at(text):
    node, sep, at = text.partition("@")
    if not sep:
        raise ValueError("expected NODE@TIME")
    return _node(node), _time(at)


class FaultyBus:
    """A python-can bus whose ``send`` raises ``can.CanOperationError`` ``count`` times
    from ``clock() >= at`` on, as a bus-off or a full transmit queue would; everything
    else is the wrapped bus's."""

    def __init__(self, bus, clock, at, count=1):
        self._bus, self._clock, self._at, self._left = bus, clock, at, count

    def send(self, msg, timeout=None):
        if self._left > 0 and self._clock() >= self._at:
            self._left -= 1
            raise can.CanOperationError("injected send error: transmit buffer full")
        self._bus.send(msg, timeout)

    def __getattr__(self, name):
        return getattr(self._bus, name)
