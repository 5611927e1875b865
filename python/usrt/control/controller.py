"""The CAN master of the actuation module: CANopen CiA 402 drives in cyclic synchronous
position mode, one SYNC a cycle.

``bring_up()`` (blocking, once): NMT reset, boot-up of every drive, SDO configuration
(mode 8, rated and maximum torque, following-error window, quick-stop behaviour,
interpolation period, heartbeat, one RPDO and one TPDO mapped), NMT start.

``step()`` (non-blocking, once a cycle):

1. read every frame waiting: the TPDOs answering the last SYNC, heartbeats, EMCYs;
2. check EMCY, heartbeat age and NMT state, TPDO age and the following error -- a
   failure quick-stops every drive in this same cycle;
3. choose each drive's controlword, target and torque offset for the phase:
   ``enable`` (the CiA 402 sequence, targets held at the actual positions),
   ``approach`` (a cosine move to the first setpoint), ``stream`` (the setpoints, one
   a cycle), ``disable`` (shutdown at the end), or ``stopping`` (quick stop);
4. send the RPDOs, then the SYNC; log the cycle.

``request_stop()`` (from a signal handler, :class:`~usrt.control.interrupts.StopOnSignals`,
or a runner whose cycle raised) quick-stops every drive at the next cycle, as a fault
does; during ``bring_up()`` it ends the bring-up at the next SDO transfer, and every
drive is sent the quick stop by SDO and put back in NMT PRE-OPERATIONAL.

A drive applies the target of SYNC k over the cycle after it and reports its position at
SYNC k + 1, which the controller reads at step k + 2: the following error is the actual
position against the target sent two cycles before.
"""

import math
import time
from functools import partial

import can
import canopen
import numpy as np

from usrt.control import cia402
from usrt.control.bus_load import DEFAULT_BITRATE, bus_load, check_bus_load
from usrt.control.cycle_log import CycleLog
from usrt.control.pdo_layout import pdo_struct
from usrt.errors import BringUpError, DriveFault, InputError, Interrupted

RPDO_MAP = ((0x6040, 0), (0x607A, 0), (0x60B2, 0))  # controlword, target position, torque offset
TPDO_MAP = ((0x6041, 0), (0x6064, 0), (0x6077, 0))  # statusword, position actual, torque actual
CIA402_PROFILE = 0x0192
NMT_OPERATIONAL = 5
QUICK_STOP_HOLD = 6  # 0x605A: decelerate on the quick-stop ramp and stay in QUICK STOP ACTIVE
QUICK_STOP_CYCLES = 50  # the longest the quick stop is repeated for a drive that does not confirm it
SECURE_SDO_TIMEOUT = 0.1  # s per SDO attempt when quick-stopping an interrupted bring-up
INT32 = (-2 ** 31, 2 ** 31 - 1)
INT16 = (-2 ** 15, 2 ** 15 - 1)


def drive_eds():
    """The electronic data sheet of the project's drive (shipped with firmware_sim)."""
    import importlib.resources

    return str(importlib.resources.files("firmware_sim") / "usrt_drive.eds")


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
    (``log.cycles``) as well as streaming it to the log file.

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
        # the drives' 0x6072, per mille of the rated torque: the torque they saturate at
        self.max_torque_per_mille = [min(0xFFFF, round(1000 * m.torque_limit / m.rated_torque)) for m in self.motors]
        self.feed_forward_saturated = self._check_feed_forward(setpoints, per_mille)
        self.torque_saturated = [0] * len(self.motors)  # stream cycles with the reported torque at the limit
        self.max_following_error = [None] * len(self.motors)  # |counts| over the stream
        self.cycle = 0
        self.clock = clock or (lambda: self.cycle * self.period)
        self.network = canopen.Network(bus)
        eds = eds or drive_eds()
        self.nodes = [self.network.add_node(m.node_id, eds) for m in self.motors]
        n = len(self.motors)
        self.statusword = [None] * n
        self.state = [cia402.UNKNOWN] * n
        self.actual = [None] * n
        self.torque_actual = [None] * n     # per mille of the rated torque, as 0x6077
        self.tpdo_cycle = [-1] * n          # the SYNC the latest TPDO answered
        self.heartbeat_t = [0.0] * n
        self.nmt_state = [None] * n         # as the last heartbeat reported it
        self.nmt_operational = [False] * n  # a heartbeat has reported OPERATIONAL
        self.controlword = [0] * n
        self.sent = []                      # targets sent, by cycle
        self.torque_sent = (0,) * n
        self._emcy = []
        self.log = CycleLog(self.motors, keep=keep_log)
        self.fault = None
        self._stop_request = None            # (reason, signal number or None), from request_stop()
        self.phase = "enable"
        self.phase_start = 0
        self.stream_start_cycle = None
        self._sync = can.Message(arbitration_id=0x80, data=b"", is_extended_id=False)
        self.sync_time = None                # controller time the last SYNC went out
        self.stop_send_errors = 0            # sends that failed while quick-stopping
        self._sending = None
        self._tpdo_index = {}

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
        at_limit = np.abs(per_mille) >= np.array(self.max_torque_per_mille)
        if self.settings.refuse_torque_saturation and at_limit.any():
            s, i = np.argwhere(at_limit)[0]
            m = self.motors[i]
            raise InputError(f"sample {s}: motor {m.name} torque feed-forward {sp.torque[s, i]:.4g} N m is at its "
                             f"limit {m.torque_limit:g} N m ([can] refuse_torque_saturation); nothing was sent")
        return [int(n) for n in at_limit.sum(axis=0)]

    def request_stop(self, reason, signal=None):
        """Quick-stop every drive at the next cycle (or end the bring-up at its next SDO
        transfer). Safe from a signal handler: it only records the request; the first
        one counts."""
        if self._stop_request is None:
            self._stop_request = (reason, signal)

    # ----- bring-up (blocking) -----------------------------------------------------------

    def bring_up(self, timeout=1.0):
        """NMT reset, boot-up, SDO configuration and NMT start of every drive.

        :raises BringUpError: naming the node that did not boot, answer or match.
        :raises Interrupted: after :meth:`request_stop`: every drive was sent the quick stop
            by SDO and NMT PRE-OPERATIONAL.
        """
        self._interrupt_bring_up()  # before the first frame: nothing to undo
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
            try:
                deadline = time.monotonic() + timeout
                while booted != expected and time.monotonic() < deadline:
                    self._interrupt_bring_up()
                    time.sleep(0.001)
                missing = sorted(expected - booted)
                if missing:
                    raise BringUpError(f"no boot-up from node{'s' if len(missing) > 1 else ''} "
                                       f"{', '.join(map(str, missing))} within {timeout:g} s", missing[0])
                for i, (m, node) in enumerate(zip(self.motors, self.nodes)):
                    self._configure(i, m, node)
                self._interrupt_bring_up()
                self.network.nmt.send_command(0x01)  # start every node
            except Interrupted:
                self._secure_by_sdo()
                raise
        finally:
            for cob, hook in hooks:
                self.network.unsubscribe(cob, hook)
            notifier.stop()
        for i, (m, node) in enumerate(zip(self.motors, self.nodes)):
            self.network.subscribe(0x700 + m.node_id, partial(self._on_heartbeat, i))
            node.emcy.add_callback(partial(self._on_emcy, i))
        return self

    def _interrupt_bring_up(self):
        if self._stop_request is not None:
            reason, signal = self._stop_request
            raise Interrupted(reason, signal, phase="bring-up")

    def _secure_by_sdo(self):
        """An interrupted bring-up: the quick stop to every drive by SDO (a drive left enabled
        before this run stops too; one that is not enabled ignores it), then NMT
        PRE-OPERATIONAL for all. A drive that does not answer is passed over."""
        for node in self.nodes:
            timeout, node.sdo.RESPONSE_TIMEOUT = node.sdo.RESPONSE_TIMEOUT, SECURE_SDO_TIMEOUT
            try:
                node.sdo[0x6040].raw = cia402.CW_QUICK_STOP
            except (canopen.SdoCommunicationError, canopen.SdoAbortedError, can.CanError):
                pass
            finally:
                node.sdo.RESPONSE_TIMEOUT = timeout
        self.shutdown()

    def _configure(self, i, m, node):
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
        if device & 0xFFFF != CIA402_PROFILE:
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
        sdo("max torque", 0x6072, value=self.max_torque_per_mille[i])
        sdo("following error window", 0x6065, value=round(2 * m.following_error_limit))
        sdo("following error time out", 0x6066, value=max(1, round(2000 * self.period)))
        sdo("quick stop option code", 0x605A, value=QUICK_STOP_HOLD)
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
        rx, rx_keys = pdo_struct(node.rpdo[1])
        tx, tx_keys = pdo_struct(node.tpdo[1])
        if rx.size > 8 or tx.size > 8:
            raise BringUpError(f"node {m.node_id}: a PDO is longer than a CAN frame", m.node_id)
        node.rx_struct, node.rx_order = rx, [RPDO_MAP.index(k) for k in rx_keys]
        node.rx_in_order = node.rx_order == list(range(len(RPDO_MAP)))
        node.tx_struct, node.tx_at = tx, [tx_keys.index(k) for k in TPDO_MAP]
        node.rpdo_msg = can.Message(arbitration_id=node.rpdo[1].cob_id, data=bytes(rx.size), is_extended_id=False)
        self._tpdo_index[node.tpdo[1].cob_id] = i
        self.actual[i] = sdo("position actual", 0x6064)
        self.statusword[i] = sdo("statusword", 0x6041)
        self.state[i] = cia402.code_of(self.statusword[i])

    def _on_heartbeat(self, i, can_id, data, timestamp):
        self.heartbeat_t[i] = self.clock()
        self.nmt_state[i] = data[0] & 0x7F if len(data) else None
        # a heartbeat sent just before the drive took the NMT start may still say PRE-OPERATIONAL:
        # only leaving OPERATIONAL counts (one that never gets there sends no TPDO)
        self.nmt_operational[i] |= self.nmt_state[i] == NMT_OPERATIONAL

    def _on_emcy(self, i, entry):
        if entry.code & 0xFF00:
            self._emcy.append((i, entry))

    # ----- the cycle -----------------------------------------------------------------------

    def step(self):
        """One cycle; returns False once the run is over (finished or stopped)."""
        if self.phase in ("done", "stopped"):
            return False
        now = self.clock()
        self._receive()
        errors = [self._following_error(i) for i in range(len(self.motors))]
        if self.phase != "stopping":
            self._check(now, errors)
            if self.fault is None and self._stop_request is not None:
                reason, signal = self._stop_request
                self.fault = Interrupted(reason, signal, self.cycle, now, self.phase)
                self.phase, self.phase_start = "stopping", self.cycle
        controlword, target, torque = self._transmit(now, *self._command(now))
        if self.phase == "stream":
            self._stream_statistics(errors)
        self.log.record(self.cycle, now, self.phase, target, self.actual, errors, torque, self.torque_actual,
                        self.state, controlword)
        self.cycle += 1
        return self.phase not in ("done", "stopped")

    def _stream_statistics(self, errors):
        for i, limit in enumerate(self.max_torque_per_mille):
            e = errors[i]
            if e is not None and (self.max_following_error[i] is None or abs(e) > self.max_following_error[i]):
                self.max_following_error[i] = abs(e)
            tq = self.torque_actual[i]
            if tq is not None and abs(tq) >= limit:
                self.torque_saturated[i] += 1

    def _receive(self):
        recv, index = self.bus.recv, self._tpdo_index
        answered = self.cycle - 1
        while True:
            msg = recv(0.0)
            if msg is None:
                return
            i = index.get(msg.arbitration_id)
            if i is None:
                self.network.notify(msg.arbitration_id, msg.data, msg.timestamp)
                continue
            node = self.nodes[i]
            values = node.tx_struct.unpack(msg.data)
            sw, pos, tq = (values[k] for k in node.tx_at)
            if sw != self.statusword[i]:
                self.statusword[i] = sw
                self.state[i] = cia402.code_of(sw)
            self.actual[i] = pos
            self.torque_actual[i] = tq
            self.tpdo_cycle[i] = answered

    def _stop(self, now, reason, i=None):
        m = self.motors[i] if i is not None else None
        self.fault = DriveFault(reason, m.node_id if m else None, m.name if m else None, self.cycle, now)
        self.phase, self.phase_start = "stopping", self.cycle

    def _check(self, now, errors):
        if self._emcy:
            i, e = self._emcy[0]
            return self._stop(now, f"EMCY 0x{e.code:04X} ({e.get_desc() or 'no description'}), "
                                   f"error register 0x{e.register:02X}", i)
        s = self.settings
        lost = s.heartbeat_loss_periods * s.heartbeat_ms * 1e-3
        for i in range(len(self.motors)):
            age = now - self.heartbeat_t[i]
            if age > lost:
                return self._stop(now, f"heartbeat lost: none for {1e3 * age:.0f} ms "
                                       f"({s.heartbeat_loss_periods} periods of {s.heartbeat_ms} ms)", i)
            if self.nmt_operational[i] and self.nmt_state[i] != NMT_OPERATIONAL:
                name = canopen.nmt.NMT_STATES.get(self.nmt_state[i], self.nmt_state[i])
                return self._stop(now, f"left NMT OPERATIONAL (heartbeat reports {name})", i)
            stale = self.cycle - 1 - self.tpdo_cycle[i]
            if stale >= s.tpdo_timeout_cycles:
                return self._stop(now, f"stale TPDO: none for {stale} cycles", i)
            if self.phase != "enable":  # the enable sequence resets a FAULT, and waits out the rest
                if self.state[i] == cia402.STATE_CODE["FAULT"]:
                    return self._stop(now, "drive reports FAULT", i)
                if self.state[i] == cia402.UNKNOWN:
                    return self._stop(now, f"statusword 0x{self.statusword[i]:04X} matches no CiA 402 state", i)
            if self.phase in ("approach", "stream"):
                error = errors[i]
                if error is not None and abs(error) > self.motors[i].following_error_limit:
                    return self._stop(now, f"following error {error} counts, beyond the limit "
                                           f"{self.motors[i].following_error_limit:g}", i)
            if self.phase == "stream" and s.refuse_torque_saturation:
                tq = self.torque_actual[i]
                if tq is not None and abs(tq) >= self.max_torque_per_mille[i]:
                    m = self.motors[i]
                    return self._stop(now, f"torque actual {tq * m.rated_torque * 1e-3:.4g} N m at its limit "
                                           f"{m.torque_limit:g} N m ([can] refuse_torque_saturation)", i)

    def _following_error(self, i):
        """Actual position against the target the drive's reference had reached when it
        sampled (sent the cycle before the SYNC its TPDO answers)."""
        k = self.tpdo_cycle[i] - 1
        if k < 0 or self.actual[i] is None:
            return None
        return self.sent[k][i] - self.actual[i]

    def _command(self, now):
        n = len(self.motors)
        enabled = cia402.STATE_CODE["OPERATION ENABLED"]
        hold = tuple(a if a is not None else 0 for a in self.actual)
        if self.phase == "enable":
            if all(st == enabled for st in self.state):
                self._begin_approach(hold)
            else:
                if (self.cycle - self.phase_start) * self.period > self.settings.enable_timeout_s:
                    i = next(i for i, st in enumerate(self.state) if st != enabled)
                    state = cia402.STATES[self.state[i]] if self.state[i] >= 0 else "an unknown state"
                    self._stop(now, f"did not reach OPERATION ENABLED within {self.settings.enable_timeout_s:g} s: "
                                    f"stays in {state}", i)
                    return self._command(now)
                cw = tuple(cia402.controlword_towards_enabled(cia402.STATES[st], self.controlword[i])
                           if st >= 0 else cia402.CW_DISABLE_VOLTAGE for i, st in enumerate(self.state))
                return cw, hold, (0,) * n
        if self.phase == "approach":
            k = self.cycle - self.phase_start
            if k < self._approach_cycles:
                s = 0.5 * (1 - math.cos(math.pi * k / self._approach_cycles))
                target = tuple(round(a + (b - a) * s) for a, b in zip(self._approach_from, self.positions[0]))
                torque = tuple(round(s * t) for t in self.torque_per_mille[0])
                return (cia402.CW_ENABLE_OPERATION,) * n, target, torque
            self.phase, self.phase_start, self.stream_start_cycle = "stream", self.cycle, self.cycle
        if self.phase == "stream":
            k = self.cycle - self.phase_start
            if k < len(self.positions):
                return (cia402.CW_ENABLE_OPERATION,) * n, self.positions[k], self.torque_per_mille[k]
            self.phase, self.phase_start = "disable", self.cycle
        if self.phase == "disable":
            ready = cia402.STATE_CODE["READY TO SWITCH ON"]
            if all(st == ready for st in self.state) or self.cycle - self.phase_start > 10:
                self.phase = "done"
            return (cia402.CW_SHUTDOWN,) * n, self.sent[-1], (0,) * n
        # stopping: quick stop until every drive reports, in a fresh TPDO, that it has left
        # OPERATION ENABLED -- or, for one that cannot say so, for QUICK_STOP_CYCLES
        k = self.cycle - self.phase_start
        confirmed = all(st != enabled and self.tpdo_cycle[i] == self.cycle - 1 for i, st in enumerate(self.state))
        if k >= 2 and confirmed or k >= QUICK_STOP_CYCLES:
            self.phase = "stopped"
        return (cia402.CW_QUICK_STOP,) * n, self.sent[-1] if self.sent else hold, self.torque_sent

    def _begin_approach(self, hold):
        self._approach_from = hold
        speed = np.array([self.settings.approach_speed * m.velocity_limit for m in self.motors])  # rad/s
        acceleration = np.array([self.settings.approach_speed * m.acceleration_limit for m in self.motors])
        rad_per_count = np.array([2 * math.pi / m.counts_per_rev for m in self.motors])
        distance = np.abs(np.subtract(self.positions[0], hold)) * rad_per_count
        # a cosine move over d in T peaks at pi d / 2T in speed and pi^2 d / 2T^2 in acceleration
        duration = float(np.max(np.maximum(0.5 * math.pi * distance / speed,
                                           math.pi * np.sqrt(0.5 * distance / acceleration))))
        self._approach_cycles = max(2, math.ceil(duration / self.period))
        self.phase, self.phase_start = "approach", self.cycle

    def _transmit(self, now, controlword, target, torque):
        """Send the RPDOs and the SYNC. A send error stops the run and the quick stop is
        tried at once, in the same cycle; returns what was last tried."""
        try:
            self._send(controlword, target, torque)
        except can.CanError as e:
            if self.fault is None:
                self._stop(now, f"bus send error: {e}", self._sending)
                controlword, target, torque = self._command(now)
                return self._transmit(now, controlword, target, torque)
            self.stop_send_errors += 1  # the quick stop is repeated next cycle
        return controlword, target, torque

    def _send(self, controlword, target, torque):
        self.controlword = list(controlword)
        if len(self.sent) > self.cycle:  # a retry within the cycle replaces what it tried
            self.sent[self.cycle] = target
        else:
            self.sent.append(target)
        self.torque_sent = torque
        bus = self.bus
        for i, node in enumerate(self.nodes):
            self._sending = i
            values = (controlword[i], target[i], torque[i])
            # one Message a drive, refilled: the bus copies or transmits it within send()
            node.rpdo_msg.data = node.rx_struct.pack(*values) if node.rx_in_order else \
                node.rx_struct.pack(*[values[k] for k in node.rx_order])
            bus.send(node.rpdo_msg)
        self._sending = None
        bus.send(self._sync)
        self.sync_time = self.clock()

    def send_quick_stop(self):
        """The quick stop to every configured drive at once, outside the cycle (the last
        resort of a runner whose cycles keep failing); send errors are passed over."""
        for i, node in enumerate(self.nodes):
            msg = getattr(node, "rpdo_msg", None)
            if msg is None:
                continue
            values = (cia402.CW_QUICK_STOP, self.sent[-1][i] if self.sent else self.actual[i] or 0,
                      self.torque_sent[i])
            try:
                self.bus.send(can.Message(arbitration_id=msg.arbitration_id, is_extended_id=False,
                                          data=node.rx_struct.pack(*[values[k] for k in node.rx_order])))
            except can.CanError:
                pass
        try:
            self.bus.send(self._sync)
        except can.CanError:
            pass

    def state_name(self, i):
        """Drive i's CiA 402 state as it last reported it ("UNKNOWN" before any statusword)."""
        return cia402.STATES[self.state[i]] if self.state[i] >= 0 else "UNKNOWN"

    def saturation(self):
        """Per motor name: streamed samples whose feed-forward was at the torque limit, and
        stream cycles in which the drive reported its torque (0x6077) at the limit."""
        names = [m.name for m in self.motors]
        return {"feed_forward": dict(zip(names, self.feed_forward_saturated)),
                "torque_actual": dict(zip(names, self.torque_saturated))}

    def shutdown(self):
        """NMT pre-operational for every drive (after a run)."""
        try:
            self.network.nmt.send_command(0x80)
        except can.CanError:
            pass
