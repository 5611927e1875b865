"""The master's record of one drive: its motor and CANopen node, the PDO layouts compiled
at bring-up, what the drive last reported, and its figures over the stream. The
controller keeps one a drive, in the order of the module's motors."""

from dataclasses import dataclass, field
from typing import Any, Optional

import can

from usrt.control import cia402
from usrt.control.pdo_layout import pdo_struct

RPDO_MAP = (cia402.CONTROLWORD, cia402.TARGET_POSITION, cia402.TORQUE_OFFSET)
TPDO_MAP = (cia402.STATUSWORD, cia402.POSITION_ACTUAL, cia402.TORQUE_ACTUAL)
NMT_OPERATIONAL = 5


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
    heartbeat_t: float = 0.0                # controller time of the latest heartbeat, s
    nmt_state: Optional[int] = None         # as the latest heartbeat reported it
    nmt_operational: bool = False           # a heartbeat has reported OPERATIONAL
    # as the controller last sent it
    controlword: int = 0
    # over the stream
    max_following_error: Optional[int] = None  # |counts|
    torque_saturated: int = 0               # cycles in which the reported torque was at the limit
    # the PDO layouts, from bring-up (compile_pdos)
    rpdo_msg: Optional[can.Message] = field(default=None, repr=False)
    tpdo_cob: Optional[int] = None
    _rx: Any = field(default=None, repr=False)
    _rx_order: Any = field(default=None, repr=False)
    _tx: Any = field(default=None, repr=False)
    _tx_at: Any = field(default=None, repr=False)

    @property
    def state_name(self):
        return cia402.name_of(self.state)

    def compile_pdos(self):
        """The frame layouts of the mapped RPDO and TPDO, as the cycle packs them.

        :raises ValueError: for a PDO longer than a frame or not byte-aligned."""
        rx, rx_keys = pdo_struct(self.node.rpdo[1])
        tx, tx_keys = pdo_struct(self.node.tpdo[1])
        if rx.size > 8 or tx.size > 8:
            raise ValueError("a PDO is longer than a CAN frame")
        order = [RPDO_MAP.index(k) for k in rx_keys]
        self._rx, self._rx_order = rx, None if order == list(range(len(RPDO_MAP))) else order
        self._tx, self._tx_at = tx, [tx_keys.index(k) for k in TPDO_MAP]
        self.rpdo_msg = can.Message(arbitration_id=self.node.rpdo[1].cob_id, data=bytes(rx.size),
                                    is_extended_id=False)
        self.tpdo_cob = self.node.tpdo[1].cob_id

    def rpdo_data(self, controlword, target, torque):
        """The RPDO's bytes for a controlword, target position (counts) and torque offset."""
        if self._rx_order is None:
            return self._rx.pack(controlword, target, torque)
        values = (controlword, target, torque)
        return self._rx.pack(*[values[k] for k in self._rx_order])

    def take_tpdo(self, data, answered, target_before):
        """A TPDO answering SYNC ``answered``; ``target_before``: the target sent the cycle
        before that SYNC (where the drive's reference was when it sampled), or None."""
        values = self._tx.unpack(data)
        sw, pos, tq = (values[k] for k in self._tx_at)
        if sw != self.statusword:
            self.statusword = sw
            self.state = cia402.code_of(sw)
        self.actual = pos
        self.torque_actual = tq
        self.tpdo_cycle = answered
        self.following_error = None if target_before is None else target_before - pos

    def take_heartbeat(self, t, data):
        self.heartbeat_t = t
        self.nmt_state = data[0] & 0x7F if len(data) else None
        # a heartbeat sent just before the drive took the NMT start may still say PRE-OPERATIONAL:
        # only leaving OPERATIONAL counts (one that never gets there sends no TPDO)
        self.nmt_operational |= self.nmt_state == NMT_OPERATIONAL

    def left_operational(self):
        return self.nmt_operational and self.nmt_state != NMT_OPERATIONAL

    def count_stream_cycle(self):
        """This cycle's figures into the stream's: following error and torque saturation."""
        e = self.following_error
        if e is not None and (self.max_following_error is None or abs(e) > self.max_following_error):
            self.max_following_error = abs(e)
        if self.torque_at_limit():
            self.torque_saturated += 1

    def torque_at_limit(self):
        """The reported torque is at 0x6072 (within the per-mille resolution of 0x6077)."""
        return self.torque_actual is not None and abs(self.torque_actual) >= self.max_torque_per_mille
