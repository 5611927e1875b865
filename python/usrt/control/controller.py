"""The CAN master of the actuation module: CANopen CiA 402 drives in cyclic synchronous
position mode, one SYNC a cycle.

``bring_up()`` (blocking, once): NMT reset, boot-up of every drive, SDO configuration
(mode 8, rated and maximum torque, following-error window, quick-stop behaviour,
interpolation period, heartbeat, one RPDO and one TPDO mapped), NMT start.

``step()`` (non-blocking, once a cycle):

1. read every frame waiting: the TPDOs answering the last SYNC, heartbeats, EMCYs;
2. check EMCY, heartbeat age and NMT state, TPDO age and the following error -- a
   failure quick-stops every drive in this same cycle;
3. move to the phase due (:class:`Phase`) and choose each drive's controlword, target
   and torque offset for it: ``enable`` (the CiA 402 sequence, targets held at the
   actual positions), ``approach`` (a cosine move to the first setpoint), ``stream``
   (the setpoints, one a cycle), ``disable`` (shutdown at the end), or ``stopping``
   (quick stop);
4. send the RPDOs, then the SYNC; conclude ``disable`` or ``stopping`` once every drive
   has answered; log the cycle.

``request_stop()`` (from a signal handler, :class:`~usrt.control.interrupts.StopOnSignals`,
or a runner whose cycle raised) quick-stops every drive at the next cycle, as a fault
does; during ``bring_up()`` it ends the bring-up at the next SDO transfer, and every
drive is sent the quick stop by SDO and put back in NMT PRE-OPERATIONAL.

A drive applies the target of SYNC k over the cycle after it and reports its position at
SYNC k + 1, which the controller reads at step k + 2: the following error is the actual
position against the target sent two cycles before.
"""

import enum
import math
import time
from collections import deque
from functools import partial

import can
import canopen
import numpy as np

from usrt.control import cia402
from usrt.control.bus_load import DEFAULT_BITRATE, bus_load, check_bus_load
from usrt.control.cycle_log import CycleLog
from usrt.control.drive import RPDO_MAP, TPDO_MAP, Drive
from usrt.errors import BringUpError, DriveFault, InputError, Interrupted

QUICK_STOP_CYCLES = 50  # the longest the quick stop is repeated for a drive that does not confirm it
DISABLE_CYCLES = 10     # the longest the shutdown at the end waits for every drive to confirm it
SECURE_SDO_TIMEOUT = 0.1  # s per SDO attempt when quick-stopping an interrupted bring-up
INT32 = (-2 ** 31, 2 ** 31 - 1)
INT16 = (-2 ** 15, 2 ** 15 - 1)

ENABLED = cia402.STATE_CODE["OPERATION ENABLED"]
READY = cia402.STATE_CODE["READY TO SWITCH ON"]
FAULT = cia402.STATE_CODE["FAULT"]


class Phase(enum.Enum):
    """Where a run is; the value is the name the cycle log writes."""

    ENABLE = "enable"
    APPROACH = "approach"
    STREAM = "stream"
    DISABLE = "disable"
    STOPPING = "stopping"
    DONE = "done"        # streamed and disabled
    STOPPED = "stopped"  # quick-stopped


OVER = (Phase.DONE, Phase.STOPPED)


def interpolation_period(period):
    """0x60C2 (value, index): period = value * 10^index s, value <= 255, exact if possible."""
    for index in (-3, -4, -5, -6):
        value = period * 10.0 ** -index
        if value <= 255 and abs(value - round(value)) < 1e-6:
            return round(value), index
    for index in (-3, -4, -5, -6)[::-1]:
        value = period * 10.0 ** -index
        if value <= 255:
            return round(value), index
    return 255, -3


class Controller:
    """Streams ``setpoints`` (at ``module.can.rate_hz``, from
    :meth:`ActuationModule.setpoints` of a resampled trajectory) to the module's drives.

    ``clock`` gives controller time in s; by default the cycle count times the period
    (lockstep). ``bitrate``: the bus's, bit/s, for the bus-load check (default: the
    module's ``[can] bitrate``, else 1 Mbit/s). ``keep_log``: keep every cycle in memory
    (``log.cycles``) as well as streaming it to the log file. ``drives``: one
    :class:`~usrt.control.drive.Drive` a motor.

    :raises InputError: for a configuration above the bus-load limit, setpoints that do
        not fit the PDOs, or (``[can] refuse_torque_saturation``) a torque feed-forward
        at the drive's torque limit -- before any frame is sent.
    """

    def __init__(self, module, bus, setpoints, eds=None, clock=None, bitrate=None, keep_log=False):
        self.module, self.bus, self.settings = module, bus, module.can
        self.motors = module.motors
        self.period = 1.0 / self.settings.rate_hz
        self.load = check_bus_load(bus_load(len(self.motors), self.settings.rate_hz,
                                            bitrate or self.settings.bitrate or DEFAULT_BITRATE,
                                            self.settings.heartbeat_ms), self.settings.bus_load_limit)
        self._check_setpoints(setpoints)
        self.setpoints = setpoints
        self.positions = [tuple(int(v) for v in row) for row in setpoints.position]
        rated = np.array([m.rated_torque for m in self.motors])
        per_mille = np.rint(1000.0 * setpoints.torque / rated)
        self.torque_per_mille = [tuple(int(v) for v in row) for row in per_mille]
        self.cycle = 0
        self.clock = clock or (lambda: self.cycle * self.period)
        self.network = canopen.Network(bus)
        eds = eds or cia402.EDS
        # the drives' 0x6072, per mille of the rated torque: the torque they saturate at
        self.drives = [Drive(m, self.network.add_node(m.node_id, eds),
                             min(0xFFFF, round(1000 * m.torque_limit / m.rated_torque))) for m in self.motors]
        self._check_feed_forward(setpoints, per_mille)
        self._sent = deque(maxlen=2)         # (cycle, targets) of the last two cycles
        self.torque_sent = (0,) * len(self.drives)
        self._emcy = []
        self.log = CycleLog(self.motors, keep=keep_log)
        self.fault = None
        self._stop_request = None            # (reason, signal number or None), from request_stop()
        self.phase = Phase.ENABLE
        self.phase_start = 0
        self.stream_start_cycle = None
        self._sync = can.Message(arbitration_id=0x80, data=b"", is_extended_id=False)
        self.sync_time = None                # controller time the last SYNC went out
        self.stop_send_errors = 0            # sends that failed while quick-stopping
        self._sending = None
        self._by_tpdo = {}                   # TPDO COB-ID -> (index, Drive)

    def _check_setpoints(self, sp):
        """NaN, inf and out-of-range values never reach the bus."""
        if len(sp.t) < 1:
            raise InputError("no setpoints to stream")
        if [m.name for m in sp.motors] != [m.name for m in self.motors]:
            raise InputError("the setpoints were made for another motor list")
        if not (np.isfinite(sp.torque).all() and np.isfinite(sp.velocity).all()):
            raise InputError("setpoints hold NaN or inf; nothing was sent")
        if sp.position.min() < INT32[0] or sp.position.max() > INT32[1]:
            raise InputError("a target position does not fit 0x607A (32-bit counts); nothing was sent")
        rated = np.array([m.rated_torque for m in self.motors])
        per_mille = np.abs(1000.0 * sp.torque / rated)
        if per_mille.max() > INT16[1]:
            s, i = np.unravel_index(np.argmax(per_mille), per_mille.shape)
            raise InputError(f"sample {s}: motor {self.motors[i].name} torque offset {sp.torque[s, i]:.4g} N m does not "
                             f"fit 0x60B2 (per mille of the rated {rated[i]:g} N m); nothing was sent")

    def _check_feed_forward(self, sp, per_mille):
        """Samples per motor whose feed-forward is at the drive's torque limit (no headroom
        left for the position loop); refused with ``refuse_torque_saturation``."""
        at_limit = np.abs(per_mille) >= np.array([d.max_torque_per_mille for d in self.drives])
        if self.settings.refuse_torque_saturation and at_limit.any():
            s, i = np.argwhere(at_limit)[0]
            m = self.motors[i]
            raise InputError(f"sample {s}: motor {m.name} torque feed-forward {sp.torque[s, i]:.4g} N m is at its "
                             f"limit {m.torque_limit:g} N m ([can] refuse_torque_saturation); nothing was sent")
        for d, count in zip(self.drives, at_limit.sum(axis=0)):
            d.feed_forward_saturated = int(count)

    def request_stop(self, reason, signal=None):
        """Quick-stop every drive at the next cycle (or end the bring-up at its next SDO
        transfer). Safe from a signal handler: it only records the request; the first
        one counts."""
        if self._stop_request is None:
            self._stop_request = (reason, signal)

    # ----- bring-up (blocking) -----------------------------------------------------------

    def bring_up(self, timeout=1.0):
        """NMT reset, boot-up, SDO configuration and NMT start of every drive.

        A bring-up that does not finish -- interrupted by :meth:`request_stop`, a drive
        that fails, an exception -- sends every CiA 402 drive the quick stop by SDO and
        NMT PRE-OPERATIONAL before it raises.

        :raises BringUpError: naming the node that did not boot, answer or match.
        :raises Interrupted: after :meth:`request_stop` (also when it came during an SDO
            transfer that then failed).
        """
        self._interrupt_bring_up(sent=False)  # before the first frame: nothing to undo
        notifier = can.Notifier(self.bus, self.network.listeners, 0.01)
        booted = set()
        expected = {m.node_id for m in self.motors}

        def on_bootup(node, can_id, data, timestamp):
            if len(data) and data[0] == 0:
                booted.add(node)

        hooks = [(0x700 + n, partial(on_bootup, n)) for n in expected]
        try:
            for cob, hook in hooks:
                self.network.subscribe(cob, hook)
            self.network.nmt.send_command(0x82)  # reset communication, every node
            silent = ()  # nodes that did not boot in the time allowed: none will answer an SDO
            try:
                deadline = time.monotonic() + timeout
                while booted != expected and time.monotonic() < deadline:
                    self._interrupt_bring_up()
                    time.sleep(0.001)
                missing = sorted(expected - booted)
                silent = set(missing)
                if missing:
                    raise BringUpError(f"no boot-up from node{'s' if len(missing) > 1 else ''} "
                                       f"{', '.join(map(str, missing))} within {timeout:g} s", missing[0])
                for i, d in enumerate(self.drives):
                    self._configure(i, d)
                self._interrupt_bring_up()
                self.network.nmt.send_command(0x01)  # start every node
            except BaseException as e:
                self._secure_by_sdo([d for d in self.drives if d.motor.node_id not in silent])
                if self._stop_request is not None and not isinstance(e, Interrupted):
                    reason, signal = self._stop_request
                    raise Interrupted(reason, signal, phase="bring-up") from e
                raise
        finally:
            for cob, hook in hooks:
                self.network.unsubscribe(cob, hook)
            notifier.stop()
        for d in self.drives:
            self.network.subscribe(0x700 + d.motor.node_id, partial(self._on_heartbeat, d))
            d.node.emcy.add_callback(partial(self._on_emcy, d))
        return self

    def _interrupt_bring_up(self, sent=True):
        if self._stop_request is not None:
            reason, signal = self._stop_request
            raise Interrupted(reason, signal, phase="bring-up", sent=sent)

    def _secure_by_sdo(self, drives):
        """A bring-up that did not finish: the quick stop by SDO to each of ``drives`` that
        says it is a CiA 402 drive (one left enabled before this run stops too; one that
        is not enabled ignores it), then NMT PRE-OPERATIONAL for all. A node that does
        not answer is passed over."""
        for d in drives:
            sdo = d.node.sdo
            timeout, sdo.RESPONSE_TIMEOUT = sdo.RESPONSE_TIMEOUT, SECURE_SDO_TIMEOUT
            try:
                if sdo[0x1000].raw & 0xFFFF == cia402.DEVICE_PROFILE:
                    sdo[0x6040].raw = cia402.CW_QUICK_STOP
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError, can.CanError):
                pass
            finally:
                sdo.RESPONSE_TIMEOUT = timeout
        self.shutdown()

    def _configure(self, i, d):
        m, node = d.motor, d.node

        def sdo(what, index, sub=None, value=None):
            self._interrupt_bring_up()
            var = node.sdo[index] if sub is None else node.sdo[index][sub]
            try:
                if value is None:
                    return var.raw
                var.raw = value
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError) as e:
                verb = "read" if value is None else f"write of {value}"
                raise BringUpError(f"node {m.node_id} ({m.name}): SDO {verb} to 0x{index:04X} {what} failed: {e}",
                                   m.node_id) from None

        device = sdo("device type", 0x1000)
        if device & 0xFFFF != cia402.DEVICE_PROFILE:
            raise BringUpError(f"node {m.node_id} ({m.name}) is not a CiA 402 drive (device type 0x{device:08X})",
                               m.node_id)
        increments, revolutions = sdo("encoder increments", 0x608F, 1), sdo("motor revolutions", 0x608F, 2)
        if increments != m.counts_per_rev * revolutions:
            raise BringUpError(f"node {m.node_id} ({m.name}): its encoder has {increments}/{revolutions} counts per "
                               f"revolution, the module file says {m.counts_per_rev}", m.node_id)
        s = self.settings
        counts_per_rad = m.counts_per_rev / (2 * math.pi)
        value, index = interpolation_period(self.period)
        sdo("modes of operation", 0x6060, value=cia402.MODE_CSP)
        sdo("motor rated torque", 0x6076, value=round(1000 * m.rated_torque))
        sdo("max torque", 0x6072, value=d.max_torque_per_mille)
        sdo("following error window", 0x6065, value=round(2 * m.following_error_limit))
        sdo("following error time out", 0x6066, value=max(1, round(2000 * self.period)))
        sdo("quick stop option code", 0x605A, value=cia402.QUICK_STOP_HOLD)
        sdo("quick stop deceleration", 0x6085, value=round(s.quick_stop_deceleration * counts_per_rad))
        sdo("interpolation time period", 0x60C2, 1, value)
        sdo("interpolation time index", 0x60C2, 2, index)
        sdo("communication cycle period", 0x1006, value=round(self.period * 1e6))
        sdo("producer heartbeat time", 0x1017, value=s.heartbeat_ms)
        try:
            for pdos, variables in ((node.rpdo, RPDO_MAP), (node.tpdo, TPDO_MAP)):
                pdos.read(from_od=True)
                pdo = pdos[1]
                pdo.clear()
                for index, sub in variables:
                    pdo.add_variable(index, sub)
                pdo.trans_type = 1   # synchronous, every SYNC
                pdo.enabled = True
                pdos.save()
        except (canopen.SdoCommunicationError, canopen.SdoAbortedError) as e:
            raise BringUpError(f"node {m.node_id} ({m.name}): PDO mapping failed: {e}", m.node_id) from None
        try:
            d.compile_pdos()
        except ValueError as e:
            raise BringUpError(f"node {m.node_id}: {e}", m.node_id) from None
        self._by_tpdo[d.tpdo_cob] = (i, d)
        d.actual = sdo("position actual", 0x6064)
        d.statusword = sdo("statusword", 0x6041)
        d.state = cia402.code_of(d.statusword)

    def _on_heartbeat(self, d, can_id, data, timestamp):
        d.take_heartbeat(self.clock(), data)

    def _on_emcy(self, d, entry):
        if entry.code & 0xFF00:
            self._emcy.append((d, entry))

    # ----- the cycle -----------------------------------------------------------------------

    def step(self):
        """One cycle; returns False once the run is over (finished or stopped)."""
        if self.phase in OVER:
            return False
        now = self.clock()
        self._receive()
        if self.phase is not Phase.STOPPING:
            self._check(now)
            if self.fault is None and self._stop_request is not None:
                reason, signal = self._stop_request
                self.fault = Interrupted(reason, signal, self.cycle, now, self.phase.value)
                self._enter(Phase.STOPPING)
        self._begin_phase(now)
        controlword, target, torque = self._transmit(now)
        self._conclude_phase()
        drives = self.drives
        if self.phase is Phase.STREAM:
            for d in drives:
                d.count_stream_cycle()
        self.log.record(self.cycle, now, self.phase.value, target, [d.actual for d in drives],
                        [d.following_error for d in drives], torque, [d.torque_actual for d in drives],
                        [d.state for d in drives], controlword)
        self.cycle += 1
        return self.phase not in OVER

    def _receive(self):
        recv, by_tpdo = self.bus.recv, self._by_tpdo
        answered = self.cycle - 1
        # the target each drive's reference had reached when it sampled: sent the cycle before that SYNC
        before = self._sent[0][1] if len(self._sent) == 2 and self._sent[0][0] == answered - 1 else None
        while True:
            msg = recv(0.0)
            if msg is None:
                return
            at = by_tpdo.get(msg.arbitration_id)
            if at is None:
                self.network.notify(msg.arbitration_id, msg.data, msg.timestamp)
                continue
            i, d = at
            d.take_tpdo(msg.data, answered, None if before is None else before[i])

    def _enter(self, phase):
        self.phase, self.phase_start = phase, self.cycle

    def _stop(self, now, reason, d=None):
        m = d.motor if d is not None else None
        self.fault = DriveFault(reason, m.node_id if m else None, m.name if m else None, self.cycle, now)
        self._enter(Phase.STOPPING)

    def _check(self, now):
        if self._emcy:
            d, e = self._emcy[0]
            return self._stop(now, f"EMCY 0x{e.code:04X} ({e.get_desc() or 'no description'}), "
                                   f"error register 0x{e.register:02X}", d)
        s = self.settings
        lost = s.heartbeat_loss_periods * s.heartbeat_ms * 1e-3
        phase = self.phase
        for d in self.drives:
            age = now - d.heartbeat_t
            if age > lost:
                return self._stop(now, f"heartbeat lost: none for {1e3 * age:.0f} ms "
                                       f"({s.heartbeat_loss_periods} periods of {s.heartbeat_ms} ms)", d)
            if d.left_operational():
                name = canopen.nmt.NMT_STATES.get(d.nmt_state, d.nmt_state)
                return self._stop(now, f"left NMT OPERATIONAL (heartbeat reports {name})", d)
            stale = self.cycle - 1 - d.tpdo_cycle
            if stale >= s.tpdo_timeout_cycles:
                return self._stop(now, f"stale TPDO: none for {stale} cycles", d)
            if phase is not Phase.ENABLE:  # the enable sequence resets a FAULT, and waits out the rest
                if d.state == FAULT:
                    return self._stop(now, "drive reports FAULT", d)
                if d.state == cia402.UNKNOWN:
                    return self._stop(now, f"statusword 0x{d.statusword:04X} matches no CiA 402 state", d)
            if phase in (Phase.APPROACH, Phase.STREAM):
                error, limit = d.following_error, d.motor.following_error_limit
                if error is not None and abs(error) > limit:
                    return self._stop(now, f"following error {error} counts, beyond the limit {limit:g}", d)
            if phase is Phase.STREAM and s.refuse_torque_saturation and d.torque_at_limit():
                m = d.motor
                return self._stop(now, f"torque actual {d.torque_actual * m.rated_torque * 1e-3:.4g} N m at its "
                                       f"limit {m.torque_limit:g} N m ([can] refuse_torque_saturation)", d)

    def _begin_phase(self, now):
        """The phase changes due before this cycle's command; one can follow another."""
        while True:
            k = self.cycle - self.phase_start
            if self.phase is Phase.ENABLE:
                if all(d.state == ENABLED for d in self.drives):
                    self._begin_approach()
                    continue
                if k * self.period > self.settings.enable_timeout_s:
                    d = next(d for d in self.drives if d.state != ENABLED)
                    state = d.state_name if d.state >= 0 else "an unknown state"
                    self._stop(now, f"did not reach OPERATION ENABLED within {self.settings.enable_timeout_s:g} s: "
                                    f"stays in {state}", d)
                return
            if self.phase is Phase.APPROACH and k >= self._approach_cycles:
                self._enter(Phase.STREAM)
                self.stream_start_cycle = self.cycle
                continue
            if self.phase is Phase.STREAM and k >= len(self.positions):
                self._enter(Phase.DISABLE)
            return

    def _conclude_phase(self):
        """Disable and quick stop end once every drive has confirmed them (or after their
        longest wait); the cycle that ends them is logged as done / stopped."""
        k = self.cycle - self.phase_start
        if self.phase is Phase.DISABLE:
            if all(d.state == READY for d in self.drives) or k > DISABLE_CYCLES:
                self.phase = Phase.DONE
        elif self.phase is Phase.STOPPING:
            # every drive reports, in a fresh TPDO, that it has left OPERATION ENABLED -- or,
            # for one that cannot say so, the quick stop has gone out QUICK_STOP_CYCLES times
            fresh = self.cycle - 1
            confirmed = all(d.state != ENABLED and d.tpdo_cycle == fresh for d in self.drives)
            if k >= 2 and confirmed or k >= QUICK_STOP_CYCLES:
                self.phase = Phase.STOPPED

    def _command(self):
        """This cycle's (controlwords, targets, torque offsets) for the phase."""
        n = len(self.drives)
        k = self.cycle - self.phase_start
        phase = self.phase
        if phase is Phase.ENABLE:
            cw = tuple(cia402.controlword_towards_enabled(cia402.STATES[d.state], d.controlword)
                       if d.state >= 0 else cia402.CW_DISABLE_VOLTAGE for d in self.drives)
            return cw, self._hold(), (0,) * n
        if phase is Phase.APPROACH:
            s = 0.5 * (1 - math.cos(math.pi * k / self._approach_cycles))
            target = tuple(round(a + (b - a) * s) for a, b in zip(self._approach_from, self.positions[0]))
            torque = tuple(round(s * t) for t in self.torque_per_mille[0])
            return (cia402.CW_ENABLE_OPERATION,) * n, target, torque
        if phase is Phase.STREAM:
            return (cia402.CW_ENABLE_OPERATION,) * n, self.positions[k], self.torque_per_mille[k]
        if phase is Phase.DISABLE:
            return (cia402.CW_SHUTDOWN,) * n, self.last_sent, (0,) * n
        return (cia402.CW_QUICK_STOP,) * n, self.last_sent or self._hold(), self.torque_sent

    def _hold(self):
        return tuple(d.actual if d.actual is not None else 0 for d in self.drives)

    def _begin_approach(self):
        hold = self._hold()
        self._approach_from = hold
        speed = np.array([self.settings.approach_speed * m.velocity_limit for m in self.motors])  # rad/s
        acceleration = np.array([self.settings.approach_speed * m.acceleration_limit for m in self.motors])
        rad_per_count = np.array([2 * math.pi / m.counts_per_rev for m in self.motors])
        distance = np.abs(np.subtract(self.positions[0], hold)) * rad_per_count
        # a cosine move over d in T peaks at pi d / 2T in speed and pi^2 d / 2T^2 in acceleration
        duration = float(np.max(np.maximum(0.5 * math.pi * distance / speed,
                                           math.pi * np.sqrt(0.5 * distance / acceleration))))
        self._approach_cycles = max(2, math.ceil(duration / self.period))
        self._enter(Phase.APPROACH)

    def _transmit(self, now):
        """Send the phase's command: RPDOs and SYNC. A send error stops the run and the
        quick stop is tried at once, in the same cycle; returns what was last tried."""
        command = self._command()
        try:
            self._send(*command)
        except can.CanError as e:
            if self.fault is not None:
                self.stop_send_errors += 1  # the quick stop is repeated next cycle
                return command
            self._stop(now, f"bus send error: {e}", self._sending)
            command = self._command()
            try:
                self._send(*command)
            except can.CanError:
                self.stop_send_errors += 1
        return command

    def _send(self, controlword, target, torque):
        for d, cw in zip(self.drives, controlword):
            d.controlword = cw
        if self._sent and self._sent[-1][0] == self.cycle:  # a retry within the cycle replaces what it tried
            self._sent.pop()
        self._sent.append((self.cycle, target))
        self.torque_sent = torque
        bus = self.bus
        for d, cw, position, tq in zip(self.drives, controlword, target, torque):
            self._sending = d
            # one Message a drive, refilled: the bus copies or transmits it within send()
            d.rpdo_msg.data = d.rpdo_data(cw, position, tq)
            bus.send(d.rpdo_msg)
        self._sending = None
        bus.send(self._sync)
        self.sync_time = self.clock()

    @property
    def last_sent(self):
        """The targets (counts) last sent, None before the first cycle."""
        return self._sent[-1][1] if self._sent else None

    def stream_reached(self):
        """Controller (lockstep: module) time at which the first streamed sample was
        reached, one period after it was sent; None before the stream."""
        return None if self.stream_start_cycle is None else (self.stream_start_cycle + 1) * self.period

    def send_quick_stop(self):
        """The quick stop to every configured drive at once, outside the cycle (the last
        resort of a runner whose cycles keep failing); send errors are passed over."""
        hold = self.last_sent or self._hold()
        for d, position, tq in zip(self.drives, hold, self.torque_sent):
            if d.rpdo_msg is None:
                continue
            try:
                self.bus.send(can.Message(arbitration_id=d.rpdo_msg.arbitration_id, is_extended_id=False,
                                          data=d.rpdo_data(cia402.CW_QUICK_STOP, position, tq)))
            except can.CanError:
                pass
        try:
            self.bus.send(self._sync)
        except can.CanError:
            pass

    def saturation(self):
        """Per motor name: streamed samples whose feed-forward was at the torque limit, and
        stream cycles in which the drive reported its torque (0x6077) at the limit."""
        return {"feed_forward": {d.motor.name: d.feed_forward_saturated for d in self.drives},
                "torque_actual": {d.motor.name: d.torque_saturated for d in self.drives}}

    def shutdown(self):
        """NMT pre-operational for every drive (after a run)."""
        try:
            self.network.nmt.send_command(0x80)
        except can.CanError:
            pass
