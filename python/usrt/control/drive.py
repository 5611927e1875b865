"""The master's record of one drive -- one axis: its motor, CANopen node and axis, the PDO
layouts compiled at bring-up, what the drive last reported, and its figures over the
stream. The controller keeps one a motor, in the order of the module's motors; the two
axes of a dual-axis drive share its node (their objects 0x800 apart, their PDOs numbered
by axis)."""

from dataclasses import dataclass, field
from typing import Any, List, Optional

import can

from usrt.control import cia402
from usrt.control.pdo_layout import pdo_struct

RPDO_MAP = (cia402.CONTROLWORD, cia402.TARGET_POSITION, cia402.TORQUE_OFFSET)  # axis 1's
VELOCITY_RPDO_MAP = (cia402.VELOCITY_OFFSET,)  # the axis's second RPDO (cia402.velocity_rpdo)
TPDO_MAP = (cia402.STATUSWORD, cia402.POSITION_ACTUAL, cia402.TORQUE_ACTUAL)
NMT_OPERATIONAL = 5
STANDSTILL_COUNTS = 2  # the most a drive at rest moves between two TPDOs (encoder and loop jitter)
STANDSTILL_TPDOS = 3   # TPDOs in a row within it: at rest
_POWERED = frozenset(cia402.STATE_CODE[s] for s in cia402.POWERED)
_QUICK_STOP_ACTIVE = cia402.STATE_CODE["QUICK STOP ACTIVE"]


@dataclass(eq=False)
class Drive:
    motor: Any                              # usrt.control.Motor
    node: Any                               # canopen.RemoteNode
    max_torque_per_mille: int               # 0x6072, per mille of the rated torque: where it saturates
    feed_forward_saturated: int = 0         # streamed samples whose feed-forward is at that limit
    # as the drive last reported it
    statusword: Optional[int] = None
    state: int = cia402.UNKNOWN             # an index of cia402.STATES
    actual: Optional[int] = None            # position actual, counts
    torque_actual: Optional[int] = None     # per mille of the rated torque, as 0x6077
    following_error: Optional[int] = None   # counts: the target the reported position answers, less it
    tpdo_cycle: int = -1                    # the SYNC the latest TPDO answered
    still: int = 0                          # TPDOs in a row that moved at most STANDSTILL_COUNTS
    heartbeat_t: float = 0.0                # controller time of the latest heartbeat, s
    nmt_state: Optional[int] = None         # as the latest heartbeat reported it
    nmt_operational: bool = False           # a heartbeat has reported OPERATIONAL
    project_drive: bool = False             # has the project's manufacturer-specific objects (0x2100, bit 8)
    # as the controller last sent it
    controlword: int = 0
    # with a periodic SYNC: when (time.time()) the last two RPDOs were sent, their targets, and
    # the SYNCs at which the drive had no new RPDO (it reused its last target)
    sent_t: Optional[float] = None
    sent_target: Optional[int] = None
    earlier_sent_t: Optional[float] = None
    earlier_sent_target: Optional[int] = None
    missed_at: List[int] = field(default_factory=list)  # the SYNCs (by index) whose window it missed
    # over the stream
    max_following_error: Optional[int] = None  # |counts|
    torque_saturated: int = 0               # cycles in which the reported torque was at the limit
    # the PDO layouts, from bring-up (compile_pdos)
    rpdo_msg: Optional[can.Message] = field(default=None, repr=False)
    velocity_msg: Optional[can.Message] = field(default=None, repr=False)  # None: no velocity offset streamed
    velocity_pdo: Optional[int] = None      # the number of the RPDO carrying the velocity offset, if any
    tpdo_cob: Optional[int] = None
    _rx: Any = field(default=None, repr=False)
    _rx_order: Any = field(default=None, repr=False)
    _tx: Any = field(default=None, repr=False)
    _tx_at: Any = field(default=None, repr=False)

    @property
    def missed_windows(self):
        return len(self.missed_at)

    @property
    def state_name(self):
        return cia402.name_of(self.state)

    def described_state(self):
        """The state as last reported, with its statusword and what it says beside the
        state: a warning; for the project's drive, not synchronised to the SYNC (bit 8)."""
        if self.statusword is None:
            return "an unknown state (no statusword yet)"
        sw = self.statusword
        notes = [note for bit, note in ((cia402.SW_WARNING, "warning"),) if sw & bit]
        if self.project_drive and not sw & cia402.SW_SYNCHRONISED:
            notes.append("not synchronised to the SYNC")
        return f"{self.state_name} (statusword 0x{sw:04X}{': ' + ', '.join(notes) if notes else ''})"

    @property
    def axis(self):
        return self.motor.axis

    def index(self, index):
        """A profile object's index for this drive's axis (0x6041 -> 0x6841 on axis 2)."""
        return cia402.axis_index(index, self.motor.axis) if 0x6000 <= index < 0x6800 else index

    def rpdo_map(self):
        return tuple((self.index(i), s) for i, s in RPDO_MAP)

    def velocity_rpdo_map(self):
        return tuple((self.index(i), s) for i, s in VELOCITY_RPDO_MAP)

    def tpdo_map(self):
        return tuple((self.index(i), s) for i, s in TPDO_MAP)

    def compile_pdos(self):
        """The frame layouts of the axis's RPDO and TPDO (number = axis), and of the RPDO of
        its velocity offset (number ``velocity_pdo``, if any), as the cycle packs them.

        :raises ValueError: for a PDO longer than a frame or not byte-aligned."""
        rpdo, tpdo = self.node.rpdo[self.axis], self.node.tpdo[self.axis]
        rx, rx_keys = pdo_struct(rpdo)
        tx, tx_keys = pdo_struct(tpdo)
        if rx.size > 8 or tx.size > 8:
            raise ValueError("a PDO is longer than a CAN frame")
        rx_map, tx_map = self.rpdo_map(), self.tpdo_map()
        order = [rx_map.index(k) for k in rx_keys]
        self._rx, self._rx_order = rx, None if order == list(range(len(rx_map))) else order
        if self._rx_order is None:  # the controller's order: the struct packs the values as they come
            self.rpdo_data = rx.pack
        at = [tx_keys.index(k) for k in tx_map]
        self._tx, self._tx_at = tx, None if at == list(range(len(tx_map))) else at
        self.rpdo_msg = can.Message(arbitration_id=rpdo.cob_id, data=bytes(rx.size), is_extended_id=False)
        self.tpdo_cob = tpdo.cob_id
        if self.velocity_pdo is not None:
            velocity = self.node.rpdo[self.velocity_pdo]
            vx, vx_keys = pdo_struct(velocity)
            if vx_keys != list(self.velocity_rpdo_map()):
                raise ValueError(f"{velocity.name} maps {vx_keys}, not the velocity offset alone")
            self.velocity_data = vx.pack
            self.velocity_msg = can.Message(arbitration_id=velocity.cob_id, data=bytes(vx.size), is_extended_id=False)

    def rpdo_data(self, controlword, target, torque):
        """The RPDO's bytes for a controlword, target position (counts) and torque offset."""
        if self._rx_order is None:
            return self._rx.pack(controlword, target, torque)
        values = (controlword, target, torque)
        return self._rx.pack(*[values[k] for k in self._rx_order])

    def take_tpdo(self, data, answered, target_before):
        """A TPDO answering SYNC ``answered``; ``target_before``: the target sent the cycle
        before that SYNC (where the drive's reference was when it sampled), or None."""
        if self._tx_at is None:  # the mapping in the controller's order
            sw, pos, tq = self._tx.unpack(data)
        else:
            values = self._tx.unpack(data)
            sw, pos, tq = (values[k] for k in self._tx_at)
        if sw != self.statusword:
            self.statusword = sw
            self.state = cia402.code_of(sw)
        last = self.actual
        self.still = self.still + 1 if last is not None and -STANDSTILL_COUNTS <= pos - last <= STANDSTILL_COUNTS \
            else 0
        self.actual = pos
        self.torque_actual = tq
        self.tpdo_cycle = answered
        self.following_error = None if target_before is None else target_before - pos

    def at_rest(self):
        """As last reported: power stage off, or the quick stop ended (statusword bit 10 in
        QUICK STOP ACTIVE), or still over STANDSTILL_TPDOS TPDOs."""
        state = self.state
        return state not in _POWERED or self.still >= STANDSTILL_TPDOS or \
            (state == _QUICK_STOP_ACTIVE and bool(self.statusword & cia402.SW_TARGET_REACHED))

    def take_heartbeat(self, t, data):
        self.heartbeat_t = t
        self.nmt_state = data[0] & 0x7F if len(data) else None
        # a heartbeat sent just before the drive took the NMT start may still say PRE-OPERATIONAL:
        # only leaving OPERATIONAL counts (one that never gets there sends no TPDO)
        self.nmt_operational |= self.nmt_state == NMT_OPERATIONAL

    def count_stream_cycle(self):
        """This cycle's figures into the stream's: following error and torque saturation."""
        e = self.following_error
        if e is not None:
            e = -e if e < 0 else e
            if self.max_following_error is None or e > self.max_following_error:
                self.max_following_error = e
        tq = self.torque_actual
        if tq is not None and (tq if tq >= 0 else -tq) >= self.max_torque_per_mille:
            self.torque_saturated += 1

    def torque_at_limit(self):
        """The reported torque is at 0x6072 (within the per-mille resolution of 0x6077)."""
        return self.torque_actual is not None and abs(self.torque_actual) >= self.max_torque_per_mille
