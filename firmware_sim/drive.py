"""One simulated CiA 402 cable drive: a canopen local node with the project's EDS
(:data:`usrt.control.cia402.EDS`), the 402 state machine, and a motor with its position
loop.

Cycle (SYNC-driven, cyclic synchronous position): on SYNC the drive transmits its TPDO
(statusword, position actual, torque actual, sampled at the SYNC), then applies the
RPDO it latched (controlword, target position, torque offset) and the velocity offset
0x60B1 from whichever other RPDO maps it; over the next interpolation period the position
reference moves linearly from the last target to the new one, so the drive is one cycle
behind its target, as a CSP drive is.

Motor (SI, at the motor shaft): J w' = tau + tau_cable(theta, w, t) - b w, with
tau = clamp(Kp (theta_ref - theta) + Kd (w_ref - w) + tau_offset, +-tau_max),
Kp = J (2 pi f)^2, Kd = 2 zeta J (2 pi f), integrated semi-implicitly at the loop rate:
the cascade of CiA 402's CSP (position loop Kp / Kd, its output plus the velocity offset
into the velocity loop Kd, its output plus the torque offset), w_ref = c r + w_offset with
r the interpolated reference's rate and c the drive's own velocity feed-forward 0x2101
(per mille; the master that streams 0x60B1 sets it to 0).
The encoder reports round(theta * counts_per_rev / 2 pi). With the power stage off
(every state but OPERATION ENABLED and QUICK STOP ACTIVE) the holding brake holds the
shaft and the motor makes no torque. QUICK STOP ACTIVE ramps the reference speed to zero
at 0x6085 and holds there, keeping the torque offset (quick stop option code 6), with
statusword bit 10 set once it is at rest; Disable Voltage then brakes it (transition 12).
The loop runs in the engine (:class:`usrt._core.MotorLoop`, one call a drive and advance;
cpp/src/motor_loop.cpp), which holds the motor's state; the SYNC's timing is judged by
:class:`usrt._core.SyncWindow`.
"""

import math
from operator import attrgetter

import can
import canopen

from firmware_sim.cia402_drive import Cia402StateMachine
from firmware_sim.faults import DriveFaults
from firmware_sim.loads import ConstantLoad
from usrt._core import MotorLoop, SyncWindow
from usrt.control.cia402 import (AXIS_OFFSET, CONTROLWORD, EDS, MODE_CSP, POSITION_ACTUAL, POWERED,
                                 STATUSWORD, SYNC_LOSS_TIMEOUT, TARGET_POSITION, TORQUE_ACTUAL,
                                 TORQUE_OFFSET, VELOCITY_FEED_FORWARD, VELOCITY_OFFSET, interpolation_period)
from usrt.control.heartbeat import ABORT_CONNECTION, HEARTBEAT_CONSUMER
from usrt.control.motor_model import MotorModel
from usrt.control.pdo_layout import pdo_struct

EMCY_FOLLOWING_ERROR = 0x8611
EMCY_PARAMETER = 0x6320   # the interpolation period is not the SYNC period: CSP refused
EMCY_SYNC_LOST = 0x8700   # CiA 402's "sync controller": no SYNC for longer than 0x2100
EMCY_HEARTBEAT = 0x8130   # CiA 301: the heartbeat its consumer 0x1016 watches has stopped
# generic + current / generic + manufacturer / generic / generic + communication (twice)
ERROR_REGISTER = {0x2310: 0x03, 0x8611: 0x21, 0x6320: 0x01, 0x8700: 0x11, 0x8130: 0x11}
FOLLOWING_ERROR, AT_REST = MotorLoop.FOLLOWING_ERROR, MotorLoop.AT_REST


def _loop_state(name, doc):
    """An attribute of the drive held by its MotorLoop (the C++ loop reads and writes it)."""
    def set_(self, value):
        setattr(self._loop, name, value)
    return property(attrgetter("_loop." + name), set_, doc=doc)


class SimulatedDrive:
    """One axis. ``node``: the canopen LocalNode it is an axis of (shared by the axes of a
    multi-axis drive, :func:`usrt.control.cia402.object_dictionary`); without it the drive
    is a node of its own, made from ``eds`` and added to ``network``. The axis's profile
    objects sit at +0x800 (axis - 1), its RPDO and TPDO are number ``axis``."""

    theta = _loop_state("theta", "rad, the shaft")
    omega = _loop_state("omega", "rad/s")
    tau = _loop_state("tau", "N m, the motor's torque")
    tau_offset = _loop_state("tau_offset", "N m, 0x60B2 as last applied")
    velocity_offset = _loop_state("velocity_offset", "rad/s, 0x60B1 as last applied")
    _ref_from = _loop_state("ref_from", "rad, where the CSP segment starts")
    _ref_to = _loop_state("ref_to", "rad, where it ends (in a quick stop: the ramp's reference)")
    _ref_rate = _loop_state("ref_rate", "rad/s, the reference's speed along it")
    _segment_t = _loop_state("segment_t", "s into it")
    _fe_time = _loop_state("fe_time", "s out of the following error window")

    def __init__(self, node_id, network, motor=None, load=None, faults=None, rng=None, eds=EDS, axis=1, node=None):
        self.motor = motor or MotorModel()
        self.load = load or ConstantLoad()
        self.faults = faults or DriveFaults()
        self.rng, self.drop_fraction, self.drop_from = rng, 0.0, 0.0
        if node is None:
            node = canopen.LocalNode(node_id, canopen.import_od(eds, node_id))
            network.add_node(node)
        self.node = node
        self.id, self.axis = node_id, axis
        self.base = AXIS_OFFSET * (axis - 1)
        self.sm = Cia402StateMachine(self.faults.refuse, gate=self._may_enter)
        self._last_sync = None    # module time of the last SYNC
        self._sync_window = SyncWindow()  # the last intervals, against 0x60C2
        self.refused_csp = False  # the EMCY for this refusal went out
        m = self.motor
        self._loop = loop = MotorLoop()
        self.rad_per_count = 2 * math.pi / m.counts_per_rev
        self.theta = m.initial_counts * self.rad_per_count
        w = 2 * math.pi * m.bandwidth_hz
        self.kp, self.kd = m.rotor_inertia * w * w, 2 * m.damping_ratio * m.rotor_inertia * w
        self.h = 1.0 / m.loop_rate_hz
        loop.kp, loop.kd, loop.h = self.kp, self.kd, self.h
        self._motor = None  # the inertia and friction the loop has
        loop.rad_per_count = self.rad_per_count
        self.velocity_latched = None
        self.velocity_cob = None    # the COB-ID of the RPDO mapping this axis's velocity offset, if any
        self.now = 0.0
        self._pending = 0.0
        self.error_code = 0
        self.emcy_sent = False
        self.latched = None
        self.syncs = 0            # SYNCs seen in NMT OPERATIONAL
        self.reused_at = []       # the SYNCs (by that count) with no new RPDO since the last: its target again
        self._applied_rpdo = None
        self._layout = None
        self._ref_from = self._ref_to = self.theta
        self._consumer = None     # (node id, s) the heartbeat consumer watches (0x1016 sub 1)
        self._host_heard = None   # module time of the last heartbeat it watches; None: not running
        self.host_losses = []     # (last heartbeat, reaction), module time, of each heartbeat event
        self.node.add_read_callback(self._on_read)
        self.node.add_write_callback(self._on_write)
        self._load_settings()
        self.node.sdo[self.base + 0x608F][1].raw = m.counts_per_rev

    # ----- object dictionary -------------------------------------------------------------

    def _own(self, index):
        """The axis-1 index of one of this axis's profile objects, None for any other."""
        local = index - self.base
        return local if 0x6000 <= local < 0x6000 + AXIS_OFFSET and index >= 0x6000 else None

    def _setting(self, index, sub=None):
        if index >= 0x6000:
            index += self.base
        return (self.node.sdo[index] if sub is None else self.node.sdo[index][sub]).raw

    def _load_settings(self):
        self.mode = self._setting(0x6060)
        self.sm.csp = self.mode == MODE_CSP
        self.rated_torque = self._loop.rated_torque = self._setting(0x6076) * 1e-3  # N m
        self.max_torque = self._setting(0x6072) * 1e-3 * self.rated_torque
        self.fe_window = self._setting(0x6065)                    # counts
        self.fe_timeout = self._setting(0x6066) * 1e-3            # s
        self.qs_decel = self._setting(0x6085) * self.rad_per_count  # rad/s^2
        fixed = self.faults.interpolation_s
        self.period = fixed if fixed is not None else self._setting(0x60C2, 1) * 10.0 ** self._setting(0x60C2, 2)
        self.sync_loss_timeout = self._setting(SYNC_LOSS_TIMEOUT) * 1e-3  # s, 0: off
        self.velocity_feed_forward = self._setting(VELOCITY_FEED_FORWARD) * 1e-3
        loop = self._loop
        loop.tau_max, loop.period = min(self.motor.peak_torque, self.max_torque), self.period
        loop.feed_forward = self.velocity_feed_forward
        loop.fe_window, loop.fe_timeout = self.fe_window * self.rad_per_count, self.fe_timeout
        loop.quick_stop_decel = self.qs_decel
        self._load_host_loss()

    def _on_write(self, index, subindex, od, data):
        local = self._own(index)
        if 0x1400 <= index <= 0x1BFF:
            self._layout = None
        elif (local, subindex) == CONTROLWORD:  # by SDO it acts at once, as one in an RPDO does at its SYNC
            before = self.sm.state
            self.sm.command(int.from_bytes(data, "little"))
            self._apply(before, self._ref_to)
        elif local is not None or index in (SYNC_LOSS_TIMEOUT, VELOCITY_FEED_FORWARD, HEARTBEAT_CONSUMER[0]):
            self.node.data_store.setdefault(index, {})[subindex] = bytes(data)
            self._load_settings()

    def _on_read(self, index, subindex, od):
        if index == 0x1001:
            return ERROR_REGISTER.get(self.error_code, 0) if self.error_code or self.axis == 1 else None
        index = self._own(index)
        if index is None:
            return None
        live = {0x6041: self.sm.statusword, 0x6064: self.position_counts, 0x6077: self.torque_per_mille,
                0x6061: lambda: self.mode, 0x603F: lambda: self.error_code,
                0x60F4: lambda: round((self._reference() - self.theta) / self.rad_per_count)}
        fixed = self.faults.interpolation_s
        if index == 0x60C2 and subindex in (1, 2) and fixed is not None:
            return interpolation_period(fixed)[subindex - 1]  # its own, whatever was written
        return live[index]() if index in live and subindex == 0 else None

    # ----- synchronisation ---------------------------------------------------------------

    def measured_sync_period(self):
        """The median of the last SYNC intervals, module time; None before any."""
        return self._sync_window.median()

    def _may_enter(self, state):
        """CSP enables only synchronised: until a window of SYNCs is in, the transition
        waits; with most of them off 0x60C2's period, it is refused and said once by EMCY
        0x6320, the measured period (us) in its data (the master may fix either and try
        again)."""
        if state != "OPERATION ENABLED" or self.mode != MODE_CSP or self.sm.synchronised:
            self.sm.warning = False
            return True
        if self._sync_window.full:  # judged over a whole window: not the period
            measured = self.measured_sync_period()
            self.sm.warning = True
            if not self.refused_csp:
                self.refused_csp = True
                self.node.emcy.send(EMCY_PARAMETER, ERROR_REGISTER[EMCY_PARAMETER],
                                    round(measured * 1e6).to_bytes(4, "little") + b"\0")
        return False

    def reset_communication(self):
        """NMT reset of the drive's node: communication objects back to the EDS, then
        boot-up and PRE-OPERATIONAL (the node's; its other axes reset with
        :meth:`reset_axis`)."""
        for index in [i for i in self.node.data_store if i < 0x2000]:
            del self.node.data_store[index]
        self.reset_axis()
        self.node.nmt.send_command(0x82)   # INITIALISING: the boot-up message
        self.node.nmt.send_command(0x80)   # PRE-OPERATIONAL: heartbeat from 0x1017

    def reset_axis(self):
        """The axis's side of its node's NMT reset: PDO layout and SYNC timing forgotten;
        the first boot ends NOT READY TO SWITCH ON."""
        self._layout = None
        self._last_sync = None
        self._sync_window.clear()
        self.sm.synchronised = False
        self._load_host_loss()  # 0x1016 back to the EDS's: no consumer
        if self.sm.state == "NOT READY TO SWITCH ON":
            self.sm.boot()

    def _compile_layout(self):
        self.node.rpdo.read()
        self.node.tpdo.read()
        rpdo, tpdo = self.node.rpdo[self.axis], self.node.tpdo[self.axis]
        self._rx, rx_keys = pdo_struct(rpdo)
        self._tx, tx_keys = pdo_struct(tpdo)
        rx_keys = [(self._own(i), sub) for i, sub in rx_keys]   # as axis 1's, for this axis's objects
        tx_keys = [(self._own(i), sub) for i, sub in tx_keys]
        self._rx_at = tuple(rx_keys.index(key) if key in rx_keys else None
                            for key in (CONTROLWORD, TARGET_POSITION, TORQUE_OFFSET))
        live = {STATUSWORD: self.sm.statusword, POSITION_ACTUAL: self._loop.position_counts,
                TORQUE_ACTUAL: self._loop.torque_per_mille}
        values = [live.get(key, lambda: 0) for key in tx_keys]
        pack = self._tx.pack
        if tx_keys == [STATUSWORD, POSITION_ACTUAL, TORQUE_ACTUAL]:  # the controller's mapping: no list a frame
            sw, pos, tq = values
            self._tx_frame = lambda: pack(sw(), pos(), tq())
        else:
            self._tx_frame = lambda: pack(*[get() for get in values])
        self._bus = self.node.network.bus
        self._tpdo_msg = can.Message(arbitration_id=tpdo.cob_id, data=bytes(self._tx.size), is_extended_id=False)
        self.rpdo_cob, self.tpdo_cob = rpdo.cob_id, tpdo.cob_id
        self.velocity_cob = self._vx = None
        for number, other in self.node.rpdo.map.items():
            if number == self.axis or not other.enabled or not other.map:
                continue
            vx, keys = pdo_struct(other)
            keys = [(self._own(i), sub) for i, sub in keys]
            if VELOCITY_OFFSET in keys:
                self._vx, self._vx_at, self.velocity_cob = vx, keys.index(VELOCITY_OFFSET), other.cob_id
        self.velocity_latched = None
        self._layout = (rpdo.enabled, tpdo.enabled)

    def layout(self):
        if self._layout is None:
            self._compile_layout()
        return self._layout

    # ----- live values -------------------------------------------------------------------

    @property
    def energised(self):
        """The power stage is on and the motor can make torque; otherwise the holding brake
        holds the shaft."""
        return self.sm.state in POWERED

    def position_counts(self):
        return self._loop.position_counts()

    def torque_per_mille(self):
        return self._loop.torque_per_mille()

    def _interpolated(self):
        """Where the CSP reference is along this cycle's segment."""
        s = min(self._segment_t / self.period, 1.0)
        return self._ref_from + (self._ref_to - self._ref_from) * s

    def _reference(self):
        return self._interpolated() if self.sm.state == "OPERATION ENABLED" else self._ref_to

    # ----- bus -----------------------------------------------------------------------------

    def dropped(self):
        return self.drop_fraction > 0 and self.now > self.drop_from and self.rng.random() < self.drop_fraction

    def may_send(self, can_id):
        f = self.faults
        if f.silent_at is not None and self.now >= f.silent_at and \
                (not f.heartbeat_only or can_id == 0x700 + self.id):
            return False
        return not self.dropped()

    @property
    def operational(self):
        """NMT OPERATIONAL: PDOs are processed (the NMT state may change by a command on
        the bus or by the drive itself)."""
        return self.node.nmt.state == "OPERATIONAL"

    def on_rpdo(self, data):
        if self.node.nmt.state == "OPERATIONAL" and not (self.drop_fraction > 0 and self.dropped()):
            self.latched = data

    def on_velocity_rpdo(self, data):
        if self.node.nmt.state == "OPERATIONAL" and not (self.drop_fraction > 0 and self.dropped()):
            self.velocity_latched = data

    def on_sync(self, at=None):
        """A SYNC, at module time ``at`` (default: now): timed in PRE-OPERATIONAL and
        OPERATIONAL (CiA 301: SYNC works in both), answered and applied (the PDOs) only in
        OPERATIONAL."""
        f, now = self.faults, self.now
        if f.sync_deaf_at is not None and now >= f.sync_deaf_at:
            return
        state = self.node.nmt.state
        drops = self.drop_fraction > 0
        if state != "OPERATIONAL" and state != "PRE-OPERATIONAL" or drops and self.dropped():
            return
        sm = self.sm
        # on time or not against 0x60C2 (usrt._core.SyncWindow)
        last = self._last_sync
        self._last_sync = at = now if at is None else at
        if last is not None:
            sm.synchronised = self._sync_window.take(at - last, self.period, sm.synchronised)
        if sm.synchronised:
            self.refused_csp = False
        if state != "OPERATIONAL":
            return
        k = self.syncs
        self.syncs = k + 1
        rx_on, tx_on = self._layout or self.layout()
        if tx_on and (f.silent_at is None and not drops or self.may_send(self.tpdo_cob)):
            msg = self._tpdo_msg
            msg.data = self._tx_frame()
            self._bus.send(msg)
        latched, loop = self.latched, self._loop
        if rx_on and latched is not None:
            if latched is self._applied_rpdo:  # no RPDO came in this window
                self.reused_at.append(k)
            self._applied_rpdo = latched
            values = self._rx.unpack(latched)
            cw_at, target_at, torque_at = self._rx_at
            before = sm.state
            # a controlword repeated on a settled state changes nothing (Cia402StateMachine.command's first test)
            if cw_at is not None and (values[cw_at] != sm._previous or before != sm._settled):
                sm.command(values[cw_at])
            target = values[target_at] * self.rad_per_count if target_at is not None else loop.ref_to
            tau_offset = values[torque_at] * 1e-3 * self.rated_torque if torque_at is not None else 0.0
            if before == "OPERATION ENABLED" == sm.state and self.mode == MODE_CSP:  # the cycle's case, in one call
                velocity = self.velocity_latched
                loop.segment(target, tau_offset, 0.0 if velocity is None else
                             self._vx.unpack(velocity)[self._vx_at] * self.rad_per_count)
                return
            loop.tau_offset = tau_offset
            self._apply(before, target)
        velocity = self.velocity_latched
        if velocity is not None and sm.state == "OPERATION ENABLED" and self.mode == MODE_CSP:
            loop.velocity_offset = self._vx.unpack(velocity)[self._vx_at] * self.rad_per_count
        else:
            loop.velocity_offset = 0.0

    def _apply(self, before, target):
        state = self.sm.state
        if state == "OPERATION ENABLED" and self.mode == MODE_CSP:
            loop = self._loop
            if before != "OPERATION ENABLED":
                loop.ref_to = loop.theta   # enabling takes over from where the shaft is
            loop.segment(target, loop.tau_offset, loop.velocity_offset)
        elif state == "QUICK STOP ACTIVE" and before != state:
            self._ref_to = self._reference_at_stop()
        elif state not in POWERED:  # the brake engages: the shaft stops where it is
            self._ref_to, self._ref_rate = self.theta, 0.0
            self.omega = self.tau = 0.0

    def _reference_at_stop(self):
        """The quick stop starts from the reference where it is, at its speed if the
        segment is not done."""
        if self._segment_t >= self.period:
            self._ref_rate = 0.0
        return self._interpolated()

    def fault(self, code):
        """Fault reaction: FAULT, brake on, EMCY with the code and the error register."""
        self.sm.fault()
        self.omega = self.tau = 0.0
        self.error_code = code
        self.node.emcy.send(code, ERROR_REGISTER.get(code, 0x01))
        self.emcy_sent = True

    # ----- time ------------------------------------------------------------------------------

    def advance(self, dt):
        """Run the motor and the position loop for dt seconds of module time."""
        f = self.faults
        self._pending += dt
        h = self.h
        steps = int((self._pending + 1e-12) / h)
        if steps <= 0:
            return
        self._pending -= steps * h
        if f.emcy_at is not None and not self.emcy_sent and self.now + steps * h >= f.emcy_at:
            steps_before = max(0, int(round((f.emcy_at - self.now) / h)))
            self._run(steps_before)
            self.fault(f.emcy_code)
            steps -= steps_before
        lost = self._host_lost_at()
        if lost is not None and self.now + steps * h >= lost:
            steps_before = max(0, int(round((lost - self.now) / h)))
            self._run(steps_before)
            self.heartbeat_lost()
            steps -= steps_before
        # the alarm's conditions looked at only once its time is reached
        last = self._last_sync
        lost = self._sync_lost_at() if self.sync_loss_timeout > 0 and last is not None and \
            self.now + steps * h >= last + self.sync_loss_timeout else None
        if lost is not None:
            steps_before = max(0, int(round((lost - self.now) / h)))
            self._run(steps_before)
            self.fault(EMCY_SYNC_LOST)
            self.sm.synchronised = False
            steps -= steps_before
        self._run(steps)
        if self.sm.state == "QUICK STOP ACTIVE" and self.sm.target_reached and 1 <= self.quick_stop_option <= 4:
            self.sm.state = "SWITCH ON DISABLED"  # transition 12 once the ramp is over (0x605A 1..4)
            self._apply("QUICK STOP ACTIVE", self._ref_to)

    # ----- the master's heartbeat ------------------------------------------------------------

    def _load_host_loss(self):
        """The heartbeat consumer 0x1016 sub 1 (CiA 301: producer node id, time in ms) and
        the reactions (0x6007, 0x605A); a new consumer entry waits for a first heartbeat."""
        od = self.node.object_dictionary  # a drive made without the objects has no consumer, no reaction
        entry = self._setting(*HEARTBEAT_CONSUMER) if HEARTBEAT_CONSUMER[0] in od else 0
        watched, timeout = (entry >> 16) & 0xFF, (entry & 0xFFFF) * 1e-3
        if (watched, timeout) != self._consumer:
            self._consumer = watched, timeout
            self._host_heard = None
        self.abort_connection = self._setting(ABORT_CONNECTION) if ABORT_CONNECTION + self.base in od else 0
        self.quick_stop_option = self._setting(0x605A)

    def on_heartbeat(self, node_id, at=None):
        """A heartbeat from ``node_id`` at module time ``at`` (default: now): the one the
        consumer watches starts it or feeds it, in every NMT state it has (CiA 301)."""
        watched, timeout = self._consumer
        if node_id == watched and timeout > 0 and self.node.nmt.state != "INITIALISING":
            self._host_heard = self.now if at is None else at

    def _host_lost_at(self):
        """Module time at which the consumer's time runs out, None while it is not running
        (not started, or the node resetting)."""
        heard = self._host_heard
        return None if heard is None or self.node.nmt.state == "INITIALISING" else heard + self._consumer[1]

    def heartbeat_lost(self):
        """CiA 301's heartbeat event: the node to PRE-OPERATIONAL from OPERATIONAL (0x1029's
        default: no PDO acts any more, the last RPDO's Enable Operation least of all) and
        EMCY 0x8130, from the node's first axis; a powered axis takes its abort connection
        option 0x6007 (CiA 402): 2 Disable Voltage, 3 Quick Stop (0x605A says where it
        ends), 0 nothing, 1 or a manufacturer's code (negative) a fault. The consumer waits
        for the next heartbeat."""
        self.host_losses.append((self._host_heard, self.now))
        self._host_heard = None
        if self.node.nmt.state == "OPERATIONAL":
            self.node.nmt.send_command(0x80)
        state, code = self.sm.state, self.abort_connection
        if state in POWERED and code not in (0, 2, 3):
            self.fault(EMCY_HEARTBEAT)
            return
        if state in POWERED and code:
            self.sm.state = "SWITCH ON DISABLED" if code == 2 else "QUICK STOP ACTIVE"
            self._apply(state, self._ref_to)
        if self.axis == 1:
            self.node.emcy.send(EMCY_HEARTBEAT, ERROR_REGISTER[EMCY_HEARTBEAT])

    def _sync_lost_at(self):
        """Module time of the SYNC loss alarm, if one is armed: powered, in NMT
        OPERATIONAL, a timeout set, a SYNC seen."""
        if self.sync_loss_timeout <= 0 or self._last_sync is None or self.sm.state not in POWERED or \
                not self.operational:
            return None
        return self._last_sync + self.sync_loss_timeout

    def _run(self, steps):
        h = self.h
        state = self.sm.state
        if state not in POWERED:  # the brake holds the shaft, the power stage makes no torque
            loop = self._loop
            loop.omega = loop.tau = 0.0
            self.sm.target_reached = False
            self.now += steps * h
            return
        # the loop in C++ (usrt._core.MotorLoop): a constant load read once, a TorqueProfile
        # evaluated there, anything else called each substep
        load, now, loop, m = self.load, self.now, self._loop, self.motor
        motor = m.rotor_inertia, m.viscous_friction
        if motor != self._motor:  # the motor as it is now (a MotorModel may be changed)
            self._motor = loop.inertia, loop.viscous_friction = motor
        flags = loop.run(steps, state == "QUICK STOP ACTIVE", now, load.torque if type(load) is ConstantLoad else load)
        self.now = now + steps * h
        sm = self.sm
        # bit 10 in QUICK STOP ACTIVE: the ramp is over and the shaft moves less than a count a cycle
        sm.target_reached = flags & AT_REST != 0
        # bit 13: out of the window for longer than 0x6066 (the fault reaction follows at once)
        lost = sm.following_error = flags & FOLLOWING_ERROR != 0
        if lost:
            self.fault(EMCY_FOLLOWING_ERROR)  # the rest of the period passes braked
