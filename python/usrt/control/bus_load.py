"""CAN bus load of the cyclic traffic, with worst-case bit stuffing.

A classical CAN data frame with an 11-bit identifier and n data bytes has 44 + 8n bits
from start-of-frame to end-of-frame, plus 3 bits of interframe space. Stuffing can add
one bit per four after the first of the 34 + 8n bits from start-of-frame to the end of
the CRC, so the worst case is 47 + 8n + floor((34 + 8n - 1) / 4) bits: 135 for 8 bytes,
55 for an empty SYNC.

Per cycle: one RPDO and one TPDO per axis (8 bytes each), the RPDO of each streamed
velocity offset (0x60B1, 4 bytes: 95 bits), one SYNC and the master's own heartbeat (1
byte, :mod:`usrt.control.heartbeat`); the drives' heartbeats (1 byte per node per
heartbeat period: a multi-axis drive is one node) are added as their average share.
"""

import math
from dataclasses import dataclass

from usrt.errors import InputError

DEFAULT_BITRATE = 1_000_000  # bit/s, when neither the command line, the module file nor python-can's config sets one
PDO_BYTES = 8
VELOCITY_PDO_BYTES = 4
SYNC_BYTES = 0
HEARTBEAT_BYTES = 1


def frame_bits(data_bytes):
    """Worst-case bits on the wire of a classical CAN frame, 11-bit identifier."""
    if not 0 <= data_bytes <= 8:
        raise ValueError(f"a classical CAN frame carries 0..8 data bytes, not {data_bytes}")
    return 47 + 8 * data_bytes + (34 + 8 * data_bytes - 1) // 4


@dataclass
class BusLoad:
    drives: int             # axes: one RPDO and one TPDO each
    rate_hz: float
    bitrate: int
    heartbeat_ms: int
    bits_per_cycle: float   # PDOs and SYNC, plus the heartbeats' share of a cycle
    bits_per_second: float
    nodes: int = 0          # heartbeats: one a node
    velocity_pdos: int = 0  # axes whose velocity offset has an RPDO of its own
    host_heartbeat: bool = False  # the master's heartbeat, once a cycle

    @property
    def fraction(self):
        return self.bits_per_second / self.bitrate

    def max_rate_hz(self, limit):
        """The highest cycle rate under ``limit`` at this bitrate."""
        per_cycle = _cyclic_bits(self.drives, self.velocity_pdos, self.host_heartbeat)
        heartbeat = self.nodes * frame_bits(HEARTBEAT_BYTES) * 1000.0 / self.heartbeat_ms if self.heartbeat_ms else 0
        return max(0.0, (limit * self.bitrate - heartbeat) / per_cycle)

    def __str__(self):
        drives = f"{self.drives} drives" if self.nodes == self.drives else f"{self.drives} axes on {self.nodes} drives"
        return (f"{drives} at {self.rate_hz:g} Hz on {self.bitrate / 1e3:g} kbit/s: "
                f"{self.bits_per_cycle:.0f} bits a cycle, {100 * self.fraction:.1f} % bus load (worst-case stuffing)")


def _cyclic_bits(drives, velocity_pdos, host_heartbeat=False):
    return drives * 2 * frame_bits(PDO_BYTES) + velocity_pdos * frame_bits(VELOCITY_PDO_BYTES) + \
        frame_bits(SYNC_BYTES) + host_heartbeat * frame_bits(HEARTBEAT_BYTES)


def bus_load(drives, rate_hz, bitrate, heartbeat_ms=100, nodes=None, velocity_pdos=0, host_heartbeat=False):
    """``drives``: axes (a PDO pair each); ``nodes``: CANopen nodes (a heartbeat each;
    default one an axis); ``velocity_pdos``: axes with a velocity-offset RPDO as well;
    ``host_heartbeat``: the master's heartbeat goes out every cycle."""
    nodes = drives if nodes is None else nodes
    if not 0 <= velocity_pdos <= drives:
        raise ValueError(f"velocity_pdos: {velocity_pdos} for {drives} axes")
    per_cycle = _cyclic_bits(drives, velocity_pdos, host_heartbeat)
    if heartbeat_ms:
        per_cycle += nodes * frame_bits(HEARTBEAT_BYTES) * (1000.0 / heartbeat_ms) / rate_hz
    return BusLoad(drives, rate_hz, bitrate, heartbeat_ms, per_cycle, per_cycle * rate_hz, nodes, velocity_pdos,
                   host_heartbeat)


def check_bus_load(load, limit):
    """:raises InputError: if the load is above ``limit`` (a fraction), naming the ways out."""
    if load.fraction > limit:
        raise InputError(
            f"bus load too high: {load}, above the {100 * limit:.0f} % limit. Lower the rate "
            f"(at most {math.floor(load.max_rate_hz(limit))} Hz on this bus), move to CAN FD, or split the "
            f"drives over a second bus")
    return load
