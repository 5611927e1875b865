"""The CAN master of the actuation module: CANopen CiA 402 drives in cyclic synchronous
position mode, one SYNC a cycle.

``bring_up()`` (blocking, once): NMT reset, boot-up of every drive, SDO configuration
(a drive found powered first stopped and disabled; mode 8, rated and maximum torque,
following-error window, quick-stop behaviour, interpolation period, heartbeat, the
reaction to a lost master -- heartbeat consumer 0x1016, abort connection option 0x6007,
:mod:`usrt.control.heartbeat` --, the RPDOs -- controlword, target and torque offset;
velocity offset -- and the TPDO mapped), NMT start.

``step()`` (non-blocking, once a cycle):

1. read every frame waiting: the TPDOs answering the last SYNC, heartbeats, EMCYs (an
   error frame, a remote request or an extended identifier is none of them);
2. check EMCY, bus-off, heartbeat age and NMT state, TPDO age and the following error --
   a failure quick-stops every drive in this same cycle;
3. move to the phase due (:class:`Phase`) and choose each drive's controlword, target,
   torque offset and velocity offset for it: ``enable`` (the CiA 402 sequence, targets held at the
   actual positions), ``approach`` (a cosine move to the first setpoint), ``stream``
   (the setpoints, one a cycle), ``settle`` (the last setpoint held until every drive
   is at rest), or ``stopping`` (quick stop, until every drive has confirmed it and
   come to rest); then ``disable`` (Disable Voltage, until every drive reports SWITCH
   ON DISABLED);
4. send the RPDOs, then the SYNC, then the master's own heartbeat (the drives' consumers
   react to a loop that stops sending it); conclude ``disable`` once every drive has
   confirmed it (or after its longest wait); log the cycle.

Every run ends with every drive de-energised (:data:`~usrt.control.cia402.DE_ENERGISED`:
SWITCH ON DISABLED, or FAULT for a drive that faulted), the normal end as well as the
quick stop: a quick-stopped drive (option code 6) would otherwise hold in QUICK STOP
ACTIVE with its power stage on. :meth:`finish` then puts every node in NMT
PRE-OPERATIONAL, sends Disable Voltage by SDO to any drive that did not confirm it in a
TPDO and reads its state back -- the master's heartbeat still going out before each
transfer, so that the drives' reaction to its loss stays armed -- and turns off the
heartbeat consumer of every drive confirmed de-energised.

``request_stop()`` (from a signal handler, :class:`~usrt.control.interrupts.StopOnSignals`,
or a runner whose cycle raised) quick-stops every drive at the next cycle, as a fault
does; during ``bring_up()`` it ends the bring-up at the next SDO transfer, and every
drive is stopped and disabled by SDO and put back in NMT PRE-OPERATIONAL.

A drive applies the target of SYNC k over the cycle after it and reports its position at
SYNC k + 1, which the controller reads at step k + 2: the following error is the actual
position against the target sent two cycles before.
"""

import enum
import math
import time
from array import array
from collections import deque
from functools import partial

import can
import canopen
import numpy as np

from usrt.control import cia402
from usrt.control.bus_load import DEFAULT_BITRATE, bus_load, check_bus_load
from usrt.control.cycle_log import CycleLog
from usrt.control.drive import NMT_OPERATIONAL, STANDSTILL_COUNTS, Drive
from usrt.control.heartbeat import (ABORT_CONNECTION, HEARTBEAT_CONSUMER, HostHeartbeat, abort_connection_code,
                                    consumer_entry)
from usrt.control.sync import SYNC_COB
from usrt.errors import BringUpError, DriveFault, InputError, Interrupted

QUICK_STOP_CYCLES = 50  # the longest the quick stop is repeated for a drive that does not confirm it
DISABLE_CYCLES = 10     # the longest Disable Voltage is repeated for a drive that does not confirm it
REST_MARGIN_S = 0.1     # beyond the quick stop's own time from the speed limit: the longest wait for rest
SECURE_SDO_TIMEOUT = 0.1  # s per SDO attempt when securing drives outside the cycle
SDO_POLL_S = 0.01       # between SDO reads while waiting for a drive to come to rest
INT32 = (-2 ** 31, 2 ** 31 - 1)
INT16 = (-2 ** 15, 2 ** 15 - 1)
# SDO aborts of a drive that has not the object, the sub-index, or the mapping asked for
NO_SUCH_OBJECT = frozenset((0x06020000, 0x06090011, 0x06040041, 0x06040042))
# the error class of a SocketCAN error frame (its identifier, linux/can/error.h): bus-off
CAN_ERR_BUSOFF = 0x040

ENABLED = cia402.STATE_CODE["OPERATION ENABLED"]
QUICK_STOP_ACTIVE = cia402.STATE_CODE["QUICK STOP ACTIVE"]
FAULT = cia402.STATE_CODE["FAULT"]
POWERED = frozenset(cia402.STATE_CODE[s] for s in cia402.POWERED)
SW_FOLLOWING_ERROR, SW_FOLLOWS_TARGET = cia402.SW_FOLLOWING_ERROR, cia402.SW_FOLLOWS_TARGET
DE_ENERGISED = frozenset(cia402.STATE_CODE[s] for s in cia402.DE_ENERGISED)


class Phase(enum.Enum):
    """Where a run is; the value is the name the cycle log writes."""

    ENABLE = "enable"
    APPROACH = "approach"
    STREAM = "stream"
    SETTLE = "settle"      # the last setpoint held until every drive is at rest
    STOPPING = "stopping"  # quick stop until every drive has confirmed it and is at rest
    DISABLE = "disable"    # Disable Voltage until every drive reports SWITCH ON DISABLED
    DONE = "done"          # streamed and disabled
    STOPPED = "stopped"    # quick-stopped and disabled


OVER = (Phase.DONE, Phase.STOPPED)


def emcy_description(code, known=None):
    """What an EMCY code means: the profile's name for it (:data:`cia402.EMCY_CODES`),
    else canopen's, else its class."""
    return cia402.EMCY_CODES.get(code) or known or "no description"


class Controller:
    """Streams ``setpoints`` (at ``module.can.rate_hz``, from
    :meth:`ActuationModule.setpoints` of a resampled trajectory) to the module's drives.

    ``clock`` gives controller time in s; by default the cycle count times the period
    (lockstep). ``bitrate``: the bus's, bit/s, for the bus-load check (default: the
    module's ``[can] bitrate``, else 1 Mbit/s). ``keep_log``: keep every cycle in memory
    (``log.cycles``) as well as streaming it to the log file. ``feedback``: a
    :class:`~usrt.control.shape_feedback.ShapeFeedback` that corrects the streamed
    targets from the drives' reports (None: open loop). ``drives``: one
    :class:`~usrt.control.drive.Drive` a motor.

    :raises InputError: for a configuration above the bus-load limit, setpoints that do
        not fit the PDOs, or (``[can] refuse_torque_saturation``) a torque feed-forward
        at the drive's torque limit -- before any frame is sent.
    """

    def __init__(self, module, bus, setpoints, eds=None, clock=None, bitrate=None, keep_log=False, feedback=None):
        self.module, self.bus, self.settings = module, bus, module.can
        self.feedback = feedback  # a ShapeFeedback: its offsets (counts) added to the streamed targets
        self.motors = module.motors
        self.period = 1.0 / self.settings.rate_hz
        nodes = sorted({m.node_id for m in self.motors})
        # one node a drive; its axes (CiA 301 logical devices) share it
        axes = {n: max(m.axis for m in self.motors if m.node_id == n) for n in nodes}
        velocity_pdos = [cia402.velocity_rpdo(axes[m.node_id], m.axis) for m in self.motors]
        self.load = check_bus_load(bus_load(len(self.motors), self.settings.rate_hz,
                                            bitrate or self.settings.bitrate or DEFAULT_BITRATE,
                                            self.settings.heartbeat_ms, len(nodes),
                                            velocity_pdos=sum(p is not None for p in velocity_pdos),
                                            host_heartbeat=True),
                                   self.settings.bus_load_limit)
        self._check_setpoints(setpoints)
        self.setpoints = setpoints
        self.positions = [tuple(int(v) for v in row) for row in setpoints.position]
        rated = np.array([m.rated_torque for m in self.motors])
        per_mille = np.rint(1000.0 * setpoints.torque / rated)
        self.torque_per_mille = [tuple(int(v) for v in row) for row in per_mille]
        counts_per_rad = np.array([m.counts_per_rev / (2 * math.pi) for m in self.motors])
        self.velocity_counts = [tuple(int(v) for v in row) for row in np.rint(setpoints.velocity * counts_per_rad)]
        self.cycle = 0
        self.clock = clock or (lambda: self.cycle * self.period)
        self.wall = time.time  # the clock of the frames' timestamps (a replay's is the trace's)
        self.network = canopen.Network(bus)
        remote = {n: self.network.add_node(n, eds or cia402.object_dictionary(n, axes[n])) for n in nodes}
        for node in remote.values():
            node.sdo.RESPONSE_TIMEOUT = self.settings.sdo_timeout_s
        # the drives' 0x6072, per mille of the rated torque: the torque they saturate at
        self.drives = [Drive(m, remote[m.node_id], min(0xFFFF, round(1000 * m.torque_limit / m.rated_torque)),
                             velocity_pdo=p) for m, p in zip(self.motors, velocity_pdos)]
        self._axes = axes
        self._check_feed_forward(setpoints, per_mille)
        self._sent = deque(maxlen=2)         # (cycle, targets) of the last two cycles
        self.torque_sent = (0,) * len(self.drives)
        self.velocity_sent = (0,) * len(self.drives)  # counts/s, 0x60B1
        self._emcy = []
        self.emcy_log = []                   # every EMCY: (cycle, Drive, code, register, data)
        self.boot_s = {}                     # node id -> s from the NMT reset to its boot-up
        self.sync_loss_monitored = {}        # node id -> whether it has the SYNC loss timeout (0x2100)
        self.host_loss_monitored = {}        # node id -> whether it took the heartbeat consumer and 0x6007
        self.heartbeat = HostHeartbeat(bus, self.settings.host_node_id)
        self.log = CycleLog(self.motors, keep=keep_log)
        self.fault = None
        self._stop_request = None            # (reason, signal number or None), from request_stop()
        self.phase = Phase.ENABLE
        self.phase_start = 0
        self.stream_start_cycle = None
        self._sync = can.Message(arbitration_id=SYNC_COB, data=b"", is_extended_id=False)
        self._sync.data = b""  # immutable, as the RPDOs' data: Message made a bytearray, slow for the virtual bus to copy
        self.sync = None                     # None: the controller sends the SYNC (lockstep); else a PeriodicSync
        self.syncs = 0                       # SYNCs gone out
        self.sync_times = array("d")         # when each went out: controller time (lockstep), else time.time()
        self.window_misses = array("B")      # per SYNC: drives whose RPDO missed its window (periodic SYNC)
        self._applied = [None] * 4           # ring by SYNC index: (index, the target each drive had at it)
        self._sync_watch = None              # time.time() of the last SYNC seen, or of the producer's start
        self.tpdo_latency = 0.0              # s a drive may take to answer a periodic SYNC (the runner's offset)
        self.stop_send_errors = 0            # sends that failed while quick-stopping
        self.error_frames = 0                # error frames read (SocketCAN's): never taken for a PDO or a SYNC
        self._bus_off = False                # an error frame said the master's CAN controller went bus-off
        # the longest wait for rest, settling or quick-stopped: the quick stop's time from the speed limit
        stop_s = max(m.velocity_limit for m in self.motors) / self.settings.quick_stop_deceleration
        self._rest_cycles = math.ceil((stop_s + REST_MARGIN_S) / self.period)
        self._disable_from = None            # the cycle Disable Voltage first went out
        self.not_disabled = {}               # motor name -> last state, of drives that never confirmed it
        self.found_powered = {}              # motor name -> state, of drives found powered at the bring-up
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
        counts_per_rad = np.array([m.counts_per_rev / (2 * math.pi) for m in self.motors])
        if np.abs(sp.velocity * counts_per_rad).max() > INT32[1]:
            raise InputError("a velocity offset does not fit 0x60B1 (32-bit counts/s); nothing was sent")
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

    def bring_up(self, timeout=None):
        """NMT reset, boot-up (within ``timeout`` s, default ``[can] boot_timeout_s``; how
        long each node took is in ``boot_s``), SDO configuration and NMT start of every
        drive.

        A bring-up that does not finish -- interrupted by :meth:`request_stop`, a drive
        that fails, an exception -- stops and disables every CiA 402 drive by SDO and puts
        every node in NMT PRE-OPERATIONAL before it raises.

        :raises BringUpError: naming the node that did not boot, answer or match.
        :raises Interrupted: after :meth:`request_stop` (also when it came during an SDO
            transfer that then failed).
        """
        self._interrupt_bring_up(sent=False)  # before the first frame: nothing to undo
        timeout = self.settings.boot_timeout_s if timeout is None else timeout
        notifier = can.Notifier(self.bus, self.network.listeners, 0.01)
        booted = set()
        expected = {m.node_id for m in self.motors}
        reset_at = None

        def on_bootup(node, can_id, data, timestamp):
            if len(data) and data[0] == 0 and node not in booted:
                booted.add(node)
                self.boot_s[node] = time.monotonic() - reset_at

        hooks = [(0x700 + n, partial(on_bootup, n)) for n in expected]
        try:
            for cob, hook in hooks:
                self.network.subscribe(cob, hook)
            reset_at = time.monotonic()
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
                                       f"{', '.join(map(str, missing))} within {timeout:g} s ([can] boot_timeout_s)",
                                       missing[0])
                configured = set()
                for i, d in enumerate(self.drives):
                    self._configure(i, d, d.motor.node_id not in configured)
                    configured.add(d.motor.node_id)
                self._interrupt_bring_up()
                self._count_velocity_pdos()
                self.network.nmt.send_command(0x01)  # start every node
            except BaseException as e:
                answering = [d for d in self.drives if d.motor.node_id not in silent]
                self._secure_by_sdo([d for d in answering if (self._sdo(d, 0x1000) or 0) & 0xFFFF ==
                                     cia402.DEVICE_PROFILE])
                self.shutdown()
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
            if d.axis == min(e.axis for e in self.drives if e.node is d.node):
                d.node.emcy.add_callback(partial(self._on_emcy, d))  # one EMCY producer a node
        return self

    def _interrupt_bring_up(self, sent=True):
        if self._stop_request is not None:
            reason, signal = self._stop_request
            raise Interrupted(reason, signal, phase="bring-up", sent=sent)

    def _secure_by_sdo(self, drives):
        """Outside the cycle: each of ``drives`` is brought to SWITCH ON DISABLED by SDO --
        the quick stop if it is OPERATION ENABLED or its state cannot be read, the quick
        stop's time to come to rest, Disable Voltage -- and its state read back. Returns {drive: state
        code, or None for one that did not answer}."""
        states = {d: self._sdo(d, 0x6041) for d in drives}
        moving = []
        for d, sw in states.items():
            state = None if sw is None else cia402.code_of(sw)
            # a drive whose state could not be read may be enabled: it is stopped as if it were
            if state in (ENABLED, None):
                self._sdo(d, 0x6040, cia402.CW_QUICK_STOP)
            if state in POWERED or state is None:
                moving.append(d)
        self._rest_by_sdo(moving)
        for d in states:
            self._sdo(d, 0x6040, cia402.CW_DISABLE_VOLTAGE)
            sw = self._sdo(d, 0x6041)
            states[d] = None if sw is None else cia402.code_of(sw)
        return states

    def _sdo(self, d, index, value=None, sub=None):
        """One SDO transfer outside the cycle, with a short timeout, sent again up to
        ``[can] sdo_retries`` times while no answer comes (a missed answer on a loaded bus
        must not leave a drive unsecured) or the request cannot be sent (a full transmit
        queue, a bus-off the controller recovers from: tried again after the time an answer
        is waited for): the value read (or written), None if it failed. Once the cycles
        have sent the master's heartbeat, each try sends it first: the drives' reaction to
        its loss stays armed while they are secured: a try then waits at most half the
        drives' consumer time (more tries, the same whole wait), or one drive that does not
        answer would let every drive's consumer lapse."""
        sdo = d.node.sdo
        index = d.index(index)
        var = sdo[index] if sub is None else sdo[index][sub]
        wait, tries = SECURE_SDO_TIMEOUT, self.settings.sdo_retries + 1
        if self.heartbeat.sent:
            wait = min(wait, 0.5e-3 * self.settings.host_heartbeat_timeout_ms())
            tries = math.ceil(tries * SECURE_SDO_TIMEOUT / wait - 1e-9)
        timeout, sdo.RESPONSE_TIMEOUT = sdo.RESPONSE_TIMEOUT, wait
        try:
            for _ in range(tries):
                if self.heartbeat.sent:
                    self.heartbeat.beat()
                try:
                    if value is None:
                        return var.raw
                    var.raw = value
                    return value
                except canopen.SdoCommunicationError:
                    continue  # no answer: ask again
                except can.CanError:
                    time.sleep(wait)  # not sent: again, as for a request not answered
                except canopen.SdoAbortedError:
                    return None  # an abort is an answer
            return None
        finally:
            sdo.RESPONSE_TIMEOUT = timeout

    def _rest_by_sdo(self, drives):
        """Wait, at most the quick stop's time from the speed limit, until each drive has
        its power stage off, reports the end of its quick stop (bit 10), or holds still
        between two reads; one that does not answer is waited for the whole time."""
        deadline = time.monotonic() + self._rest_cycles * self.period
        waiting = {d: None for d in drives}  # drive -> the position it last read
        while waiting and time.monotonic() < deadline:
            for d, last in list(waiting.items()):
                sw, position = self._sdo(d, 0x6041), self._sdo(d, 0x6064)
                state = None if sw is None else cia402.code_of(sw)
                if state is None:
                    continue  # not read: it may still be stopping, so it gets the whole time
                if state not in POWERED or sw & cia402.SW_TARGET_REACHED or \
                        (None not in (last, position) and abs(position - last) <= STANDSTILL_COUNTS):
                    del waiting[d]
                else:
                    waiting[d] = position
            if waiting:
                time.sleep(SDO_POLL_S)

    def _configure(self, i, d, first_of_node):
        """One axis: the node's own objects with its first axis; the profile's objects at
        the axis's place (:meth:`Drive.index`); its RPDO and TPDO (number = axis)."""
        m, node = d.motor, d.node

        def sdo(what, index, sub=None, value=None):
            index = d.index(index)
            var = node.sdo[index] if sub is None else node.sdo[index][sub]
            verb = "read" if value is None else f"write of {value}"

            def transfer():
                if value is None:
                    return var.raw
                var.raw = value

            return self._bring_up_sdo(m, f"SDO {verb} to 0x{index:04X} {what}", transfer)

        if first_of_node:
            device = sdo("device type", 0x1000)
            if device & 0xFFFF != cia402.DEVICE_PROFILE:
                raise BringUpError(f"node {m.node_id} ({m.name}) is not a CiA 402 drive (device type 0x{device:08X})",
                                   m.node_id)
        if self._axes[m.node_id] > 1:
            device = sdo(f"device type of axis {d.axis}", 0x67FF)
            if device & 0xFFFF != cia402.DEVICE_PROFILE:
                raise BringUpError(f"node {m.node_id} ({m.name}): its axis {d.axis} is not a CiA 402 drive (device "
                                   f"type 0x{device:08X} at 0x{d.index(0x67FF):04X})", m.node_id)
        increments, revolutions = sdo("encoder increments", 0x608F, 1), sdo("motor revolutions", 0x608F, 2)
        if increments != m.counts_per_rev * revolutions:
            raise BringUpError(f"node {m.node_id} ({m.name}): its encoder has {increments}/{revolutions} counts per "
                               f"revolution, the module file says {m.counts_per_rev}", m.node_id)
        found = cia402.code_of(sdo("statusword", 0x6041))
        if found in POWERED:
            # left enabled -- by a master that died, or another tool: stopped and disabled before
            # anything is written to it (a mode of operation written to a drive with its power
            # stage on is taken at once, and the new mode's target may be anywhere)
            self.found_powered[m.name] = cia402.name_of(found)
            state = self._secure_by_sdo([d])[d]
            if state not in DE_ENERGISED:
                raise BringUpError(f"node {m.node_id} ({m.name}): found in {cia402.name_of(found)} at the bring-up "
                                   f"and not brought to SWITCH ON DISABLED by SDO (it reports "
                                   f"{'nothing' if state is None else cia402.name_of(state)})", m.node_id)
        s = self.settings
        counts_per_rad = m.counts_per_rev / (2 * math.pi)
        value, index = cia402.interpolation_period(self.period)
        sdo("modes of operation", 0x6060, value=cia402.MODE_CSP)
        sdo("motor rated torque", 0x6076, value=round(1000 * m.rated_torque))
        sdo("max torque", 0x6072, value=d.max_torque_per_mille)
        sdo("following error window", 0x6065, value=round(2 * m.following_error_limit))
        sdo("following error time out", 0x6066, value=max(1, round(2000 * self.period)))
        # a drive quick-stopped by its own reaction to a lost master must not hold there powered
        sdo("quick stop option code", 0x605A,
            value=cia402.QUICK_STOP_DISABLE if s.host_loss_reaction == "quick-stop" else cia402.QUICK_STOP_HOLD)
        sdo("quick stop deceleration", 0x6085, value=round(s.quick_stop_deceleration * counts_per_rad))
        sdo("interpolation time period", 0x60C2, 1, value)
        sdo("interpolation time index", 0x60C2, 2, index)
        if first_of_node:
            sdo("communication cycle period", 0x1006, value=round(self.period * 1e6))
        held = sdo("interpolation time period", 0x60C2, 1), sdo("interpolation time index", 0x60C2, 2)
        if held != (value, index):
            raise BringUpError(f"node {m.node_id} ({m.name}): it holds an interpolation period 0x60C2 of "
                               f"{held[0] * 10.0 ** held[1] * 1e3:g} ms after {value * 10.0 ** index * 1e3:g} ms was "
                               f"written; the SYNC period is {self.period * 1e3:g} ms and CSP needs them equal",
                               m.node_id)
        if first_of_node:
            sdo("producer heartbeat time", 0x1017, value=s.heartbeat_ms)
            self.sync_loss_monitored[m.node_id] = self._optional_sdo(node, cia402.SYNC_LOSS_TIMEOUT, s.sync_loss_ms,
                                                                     m)
        d.project_drive = self.sync_loss_monitored[m.node_id]
        self._configure_host_loss(d, first_of_node)
        pdos = [(node.rpdo[d.axis], d.rpdo_map(), False), (node.tpdo[d.axis], d.tpdo_map(), False)]
        if d.velocity_pdo is not None:
            pdos.append((node.rpdo[d.velocity_pdo], d.velocity_rpdo_map(), True))
        for pdo, variables, optional in pdos:
            def map_pdo(pdo=pdo, variables=variables, optional=optional):  # every step again on a retry
                pdo.read(from_od=True)
                pdo.clear()
                for index, sub in variables:
                    pdo.add_variable(index, sub)
                pdo.trans_type = 1   # synchronous, every SYNC
                pdo.enabled = True
                try:
                    pdo.save()
                except canopen.SdoAbortedError as e:
                    if optional and e.code in NO_SUCH_OBJECT:
                        return False  # a drive without the PDO or 0x60B1: its own velocity feed-forward
                    raise
                return True

            if not self._bring_up_sdo(m, f"PDO mapping of {pdo.name}", map_pdo):
                d.velocity_pdo = None
        if first_of_node and d.velocity_pdo is not None:  # the velocity is fed forward by 0x60B1, not twice
            self._optional_sdo(node, cia402.VELOCITY_FEED_FORWARD, 0, m)
        try:
            d.compile_pdos()
        except ValueError as e:
            raise BringUpError(f"node {m.node_id}: {e}", m.node_id) from None
        self._by_tpdo[d.tpdo_cob] = (i, d)
        d.actual = sdo("position actual", 0x6064)
        d.statusword = sdo("statusword", 0x6041)
        d.state = cia402.code_of(d.statusword)

    def _count_velocity_pdos(self):
        """The bus load as configured: a drive without the velocity RPDO sends one frame less."""
        load = self.load
        self.load = bus_load(load.drives, load.rate_hz, load.bitrate, load.heartbeat_ms, load.nodes,
                             velocity_pdos=sum(d.velocity_pdo is not None for d in self.drives),
                             host_heartbeat=load.host_heartbeat)

    def _configure_host_loss(self, d, first_of_node):
        """The drive's reaction to a master that stops (:mod:`usrt.control.heartbeat`): its
        node's heartbeat consumer watching the master (with the node's first axis), then the
        axis's abort connection option code; each read back. A drive that has not both
        keeps no reaction of its own (``host_loss_monitored`` False for its node)."""
        node, s = d.motor.node_id, self.settings
        if first_of_node:
            index, sub = HEARTBEAT_CONSUMER
            self.host_loss_monitored[node] = self._optional_setting(d, "heartbeat consumer time", index, sub,
                                                                    consumer_entry(s))
        if self.host_loss_monitored[node]:
            self.host_loss_monitored[node] = self._optional_setting(d, "abort connection option code",
                                                                    d.index(ABORT_CONNECTION), None,
                                                                    abort_connection_code(s))

    def _optional_setting(self, d, what, index, sub, value):
        """Write ``value`` to an object the drive may not have, and read it back: False when
        it has not (an SDO abort: no such object or sub-index; or none in the master's
        object dictionary).

        :raises BringUpError: for a drive that holds another value after the write."""
        m = d.motor
        try:
            var = d.node.sdo[index] if sub is None else d.node.sdo[index][sub]
        except KeyError:
            return False

        def transfer():
            try:
                var.raw = value
                return var.raw
            except canopen.SdoAbortedError as e:
                if e.code in NO_SUCH_OBJECT:
                    return None
                raise

        where = f"0x{index:04X}" + ("" if sub is None else f" sub {sub}")
        held = self._bring_up_sdo(m, f"SDO write of {value:#x} to {where} ({what})", transfer)
        if held is None:
            return False
        if held != value:
            raise BringUpError(f"node {m.node_id} ({m.name}): its {what} {where} holds {held:#x} after {value:#x} was "
                               f"written", m.node_id)
        return True

    def _optional_sdo(self, node, index, value, m):
        """Write a manufacturer-specific object the drive may not have: False when it has
        not (SDO abort 0x06020000, "object does not exist")."""
        def write():
            try:
                node.sdo[index].raw = value
                return True
            except canopen.SdoAbortedError as e:
                if e.code == 0x06020000:
                    return False
                raise

        return self._bring_up_sdo(m, f"SDO write of {value} to 0x{index:04X}", write)

    def _bring_up_sdo(self, m, what, transfer):
        """``transfer()``, SDO exchanges with motor ``m``'s node, tried again while the
        node does not answer, at most ``[can] sdo_retries`` times (an abort is an answer:
        not retried). A late answer to an earlier try is harmless: every try repeats the
        same request, and canopen checks the object of an answer.

        :raises BringUpError: naming the node and ``what`` when the last try fails.
        :raises Interrupted: after :meth:`request_stop`, before the next try.
        """
        s = self.settings
        for attempt in range(s.sdo_retries + 1):
            self._interrupt_bring_up()
            try:
                return transfer()
            except canopen.SdoAbortedError as e:
                raise BringUpError(f"node {m.node_id} ({m.name}): {what} failed: {e}", m.node_id) from None
            except canopen.SdoCommunicationError as e:
                last = e
        tries = f"{s.sdo_retries + 1} tr{'ies' if s.sdo_retries else 'y'}"
        raise BringUpError(f"node {m.node_id} ({m.name}): {what} failed: {last} ({tries} of {s.sdo_timeout_s:g} s; "
                           f"[can] sdo_timeout_s, sdo_retries)", m.node_id) from None

    def _on_heartbeat(self, d, can_id, data, timestamp):
        d.take_heartbeat(self.clock(), data)

    def _on_emcy(self, d, entry):
        self.emcy_log.append((self.cycle, d, entry.code, entry.register, bytes(entry.data)))
        if entry.code & 0xFF00:
            self._emcy.append((d, entry))

    # ----- the cycle -----------------------------------------------------------------------

    def step(self):
        """One cycle; returns False once the run is over (finished or stopped)."""
        if self.phase in OVER:
            return False
        now = self.clock()
        if self.sync is None:
            self._receive()
        else:
            self._receive_periodic()
        if self.fault is None:
            self._check(now)
            if self.fault is None and self._stop_request is not None:
                reason, signal = self._stop_request
                self.fault = Interrupted(reason, signal, self.cycle, now, self.phase.value)
                self._enter(Phase.STOPPING)
        self._begin_phase(now)
        if self.feedback is not None and self.phase in (Phase.APPROACH, Phase.STREAM):
            self.feedback.on_cycle(self, self.cycle - self.phase_start if self.phase is Phase.STREAM else None)
        controlword, target, torque, velocity = self._transmit(now)
        self.heartbeat.beat()  # from the cycle itself: a loop that hangs stops it, and the drives react
        self._conclude_phase()
        drives, log = self.drives, self.log
        if self.phase is Phase.STREAM:
            for d in drives:
                d.count_stream_cycle()
        if log.active:
            log.record(self.cycle, now, self.phase.value, target, [d.actual for d in drives],
                       [d.following_error for d in drives], torque, [d.torque_actual for d in drives],
                       [d.state for d in drives], controlword, velocity)
        else:
            log.count += 1
        self.cycle += 1
        return self.phase not in OVER

    def _receive(self):
        """Lockstep: every frame waiting; a TPDO answers the SYNC the last cycle sent."""
        recv, by_tpdo = self.bus.recv, self._by_tpdo
        answered = self.cycle - 1
        # the target each drive's reference had reached when it sampled: sent the cycle before that SYNC
        before = self._sent[0][1] if len(self._sent) == 2 and self._sent[0][0] == answered - 1 else None
        while True:
            msg = recv(0.0)
            if msg is None:
                return
            if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
                self._not_a_frame_of_the_run(msg)
                continue
            at = by_tpdo.get(msg.arbitration_id)
            if at is None:
                self.network.notify(msg.arbitration_id, msg.data, msg.timestamp)
                continue
            i, d = at
            d.take_tpdo(msg.data, answered, None if before is None else before[i])

    def _receive_periodic(self):
        """A periodic SYNC: every frame waiting; the SYNCs, read among them (the kernel's)
        or as the producer reports them (python-can's thread), taken in time order, and a
        TPDO answers the last SYNC before its timestamp."""
        recv, by_tpdo = self.bus.recv, self._by_tpdo
        syncs, tpdos = self.sync.take(), []
        while True:
            msg = recv(0.0)
            if msg is None:
                break
            if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
                self._not_a_frame_of_the_run(msg)
                continue
            cob = msg.arbitration_id
            at = by_tpdo.get(cob)
            if at is not None:
                tpdos.append((msg, at))
            elif cob == SYNC_COB:
                syncs.append(msg.timestamp)
            else:
                self.network.notify(cob, msg.data, msg.timestamp)
        syncs.sort()
        p = 0
        for msg, (i, d) in tpdos:
            while p < len(syncs) and syncs[p] <= msg.timestamp:
                self._on_sync(syncs[p])
                p += 1
            answered = self.syncs - 1
            applied = self._applied[(answered - 1) % 4]
            before = applied[1][i] if applied is not None and applied[0] == answered - 1 else None
            d.take_tpdo(msg.data, answered, before)
        for t in syncs[p:]:
            self._on_sync(t)

    def _not_a_frame_of_the_run(self, msg):
        """A frame no drive of the run sends: a remote request, an extended identifier, or
        an error frame (SocketCAN reports bus errors as frames whose identifier is the
        error class: 0x080, a bus error, is the SYNC's COB-ID, 0x181 a TPDO's) -- never read
        as a PDO, a SYNC or an EMCY. An error frame is counted; one saying bus-off stops
        the run (the master's controller sends nothing until it recovers)."""
        if msg.is_error_frame:
            self.error_frames += 1
            if msg.arbitration_id & CAN_ERR_BUSOFF:
                self._bus_off = True

    def _on_sync(self, t):
        """A periodic SYNC went out at ``t`` (time.time()). Each drive takes the last RPDO
        that reached it before: one sent since the SYNC before met its window; none since
        is a missed window, the drive reusing its last target. Counted from the send
        times against the SYNC's -- an RPDO sent as the SYNC goes out counts as missed."""
        j, previous = self.syncs, self._sync_watch if self.syncs else None
        targets, missed = [], 0
        for d in self.drives:
            if d.sent_t is not None and d.sent_t <= t:
                at, target = d.sent_t, d.sent_target
            elif d.earlier_sent_t is not None and d.earlier_sent_t <= t:
                at, target = d.earlier_sent_t, d.earlier_sent_target
            else:
                at = target = None  # nothing sent before it: no window to miss yet
            if at is not None and previous is not None and at <= previous:
                d.missed_at.append(j)
                missed += 1
            targets.append(target)
        self._applied[j % 4] = (j, targets)
        self.window_misses.append(min(missed, 255))
        self.sync_times.append(t)
        self.syncs = j + 1
        self._sync_watch = t

    def _last_answerable(self):
        """With a periodic SYNC: the index of the last SYNC the drives have had time to
        answer (``tpdo_latency`` s ago) -- a burst of SYNCs after a stall of the producer
        comes faster than the TPDOs answering it."""
        times, k = self.sync_times, self.syncs - 1
        recent = self.wall() - self.tpdo_latency
        while k >= 0 and times[k] > recent:
            k -= 1
        return k

    def use_sync(self, producer):
        """From the next cycle on the SYNC comes from ``producer`` (a
        :class:`~usrt.control.sync.PeriodicSync`, started by then or within a period):
        the controller no longer sends it, and accounts each drive's RPDO windows
        against it."""
        self.sync = producer
        self._sync_watch = self.wall()

    def _enter(self, phase):
        self.phase, self.phase_start = phase, self.cycle

    def _stop(self, now, reason, d=None):
        m = d.motor if d is not None else None
        self.fault = DriveFault(reason, m.node_id if m else None, m.name if m else None, self.cycle, now)
        self._enter(Phase.STOPPING)

    def _check(self, now):
        if self._bus_off:
            return self._stop(now, "the master's CAN controller went bus-off (a SocketCAN error frame)")
        if self._emcy:
            d, e = self._emcy[0]
            return self._stop(now, f"EMCY 0x{e.code:04X} ({emcy_description(e.code, e.get_desc())}), "
                                   f"error register 0x{e.register:02X}", d)
        s = self.settings
        if self.sync is not None:
            quiet = self.wall() - self._sync_watch
            if quiet > s.sync_loss_ms * 1e-3:
                return self._stop(now, f"SYNC lost: none seen for {1e3 * quiet:.1f} ms ({self.sync.kind}; "
                                       f"[can] sync_loss_ms = {s.sync_loss_ms})")
        lost = s.heartbeat_loss_periods * s.heartbeat_ms * 1e-3
        phase = self.phase
        fresh = self.syncs - 1 if self.sync is None else self._last_answerable()
        timeout = s.tpdo_timeout_cycles
        settled = phase is not Phase.ENABLE  # the enable sequence resets a FAULT, and waits out the rest
        moving = phase is Phase.APPROACH or phase is Phase.STREAM
        refuse = phase is Phase.STREAM and s.refuse_torque_saturation
        for d in self.drives:
            age = now - d.heartbeat_t
            if age > lost:
                return self._stop(now, f"heartbeat lost: none for {1e3 * age:.0f} ms "
                                       f"({s.heartbeat_loss_periods} periods of {s.heartbeat_ms} ms)", d)
            if d.nmt_operational and d.nmt_state != NMT_OPERATIONAL:
                name = canopen.nmt.NMT_STATES.get(d.nmt_state, d.nmt_state)
                return self._stop(now, f"left NMT OPERATIONAL (heartbeat reports {name})", d)
            stale = fresh - d.tpdo_cycle
            if stale >= timeout:
                return self._stop(now, f"stale TPDO: none for {stale} cycles", d)
            if settled:
                state = d.state
                if state == FAULT:
                    return self._stop(now, "drive reports FAULT", d)
                if state == cia402.UNKNOWN:
                    return self._stop(now, f"statusword 0x{d.statusword:04X} matches no CiA 402 state", d)
            if moving:
                error, limit = d.following_error, d.motor.following_error_limit
                if error is not None and (error > limit or -error > limit):
                    return self._stop(now, f"following error {error} counts, beyond the limit {limit:g}", d)
                sw = d.statusword
                if sw & SW_FOLLOWING_ERROR:
                    return self._stop(now, f"the drive reports a following error (statusword 0x{sw:04X}, bit 13)", d)
                if d.state == ENABLED and not sw & SW_FOLLOWS_TARGET:
                    return self._stop(now, f"the drive ignores the target position (statusword 0x{sw:04X}: bit 12 "
                                           f"clear in OPERATION ENABLED)", d)
            if refuse and d.torque_at_limit():
                m = d.motor
                return self._stop(now, f"torque actual {d.torque_actual * m.rated_torque * 1e-3:.4g} N m at its "
                                       f"limit {m.torque_limit:g} N m ([can] refuse_torque_saturation)", d)

    def _begin_phase(self, now):
        """The phase changes due before this cycle's command; one can follow another."""
        while True:
            k = self.cycle - self.phase_start
            phase = self.phase
            if phase is Phase.ENABLE:
                if all(d.state == ENABLED for d in self.drives):
                    self._begin_approach()
                    continue
                if k * self.period > self.settings.enable_timeout_s:
                    d = next(d for d in self.drives if d.state != ENABLED)
                    self._stop(now, f"did not reach OPERATION ENABLED within {self.settings.enable_timeout_s:g} s: "
                                    f"stays in {d.described_state()}", d)
                return
            if phase is Phase.APPROACH and k >= self._approach_cycles:
                self._enter(Phase.STREAM)
                self.stream_start_cycle = self.cycle
                continue
            if phase is Phase.STREAM and k >= len(self.positions):
                self._enter(Phase.SETTLE)
                continue
            if phase is Phase.SETTLE and (self._all_at_rest() or k >= self._rest_cycles):
                self._enter_disable()
            elif phase is Phase.STOPPING:
                # every drive reports, in a fresh TPDO, that it has left OPERATION ENABLED and is
                # at rest -- or, for one that cannot say so, the longest wait is over
                confirmed = k >= 2 and all(d.state != ENABLED for d in self.drives) and self._all_at_rest()
                if confirmed or k >= max(QUICK_STOP_CYCLES, self._rest_cycles):
                    self._enter_disable()
            return

    def _all_at_rest(self):
        """Every drive, in the TPDO answering the last SYNC: not powered, or reporting the
        end of its quick stop (bit 10), or still over the last few TPDOs."""
        fresh = self.syncs - 1
        return all(d.tpdo_cycle == fresh and d.at_rest() for d in self.drives)

    def _enter_disable(self):
        self._enter(Phase.DISABLE)
        self._disable_from = self.syncs  # the SYNC its first Disable Voltage is for

    def _conclude_phase(self):
        """Disable ends once every drive has confirmed it in a TPDO (or after its longest
        wait); the cycle that ends it is logged as done / stopped."""
        if self.phase is Phase.DISABLE:
            k = self.cycle - self.phase_start
            if k >= 2 and all(self._confirmed_off(d) for d in self.drives) or k > DISABLE_CYCLES:
                self.phase = Phase.DONE if self.fault is None else Phase.STOPPED

    def _confirmed_off(self, d):
        """The drive reported a de-energised state in a TPDO sampled after Disable Voltage
        reached it (sent at step s, applied at SYNC s, reported at SYNC s + 1)."""
        return self._disable_from is not None and d.tpdo_cycle > self._disable_from and d.state in DE_ENERGISED

    def _command(self):
        """This cycle's (controlwords, targets, torque offsets, velocity offsets) for the
        phase; velocity offsets in counts/s: the planned velocity while streaming, the
        approach's own, else zero (a quick stop ramps the drive's reference itself)."""
        n = len(self.drives)
        k = self.cycle - self.phase_start
        phase = self.phase
        if phase is Phase.STREAM:
            target = self.positions[k]
            if self.feedback is not None:
                target = tuple(p + c for p, c in zip(target, self.feedback.offsets))
            return (cia402.CW_ENABLE_OPERATION,) * n, target, self.torque_per_mille[k], self.velocity_counts[k]
        still = (0,) * n
        if phase is Phase.ENABLE:
            cw = tuple(cia402.controlword_towards_enabled(cia402.STATES[d.state], d.controlword)
                       if d.state >= 0 else cia402.CW_DISABLE_VOLTAGE for d in self.drives)
            return cw, self._hold(), still, still
        if phase is Phase.APPROACH:
            cycles = self._approach_cycles
            s = 0.5 * (1 - math.cos(math.pi * k / cycles))
            rate = 0.5 * math.pi * math.sin(math.pi * k / cycles) / (cycles * self.period)  # ds/dt
            target = tuple(round(a + (b - a) * s) for a, b in zip(self._approach_from, self.positions[0]))
            torque = tuple(round(s * t) for t in self.torque_per_mille[0])
            velocity = tuple(round((b - a) * rate) for a, b in zip(self._approach_from, self.positions[0]))
            return (cia402.CW_ENABLE_OPERATION,) * n, target, torque, velocity
        if phase is Phase.SETTLE:
            return (cia402.CW_ENABLE_OPERATION,) * n, self.last_sent, self.torque_sent, still
        if phase is Phase.STOPPING:
            return (cia402.CW_QUICK_STOP,) * n, self.last_sent or self._hold(), self.torque_sent, still
        return (cia402.CW_DISABLE_VOLTAGE,) * n, self.last_sent or self._hold(), still, still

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

    def _send(self, controlword, target, torque, velocity):
        sent = self._sent
        if sent and sent[-1][0] == self.cycle:  # a retry within the cycle replaces what it tried
            sent.pop()
        sent.append((self.cycle, target))
        self.torque_sent, self.velocity_sent = torque, velocity
        bus = self.bus
        if self.sync is None:
            send = bus.send
            for d, cw, position, tq, v in zip(self.drives, controlword, target, torque, velocity):
                self._sending = d
                d.controlword = cw
                # one Message a drive, refilled: the bus copies or transmits it within send()
                msg = d.rpdo_msg
                msg.data = d.rpdo_data(cw, position, tq)
                send(msg)
                msg = d.velocity_msg
                if msg is not None:
                    msg.data = d.velocity_data(v)
                    send(msg)
            self._sending = None
            bus.send(self._sync)
            self.sync_times.append(self.clock())
            self.syncs += 1
            return
        sent = []
        with self.sync.lock:  # no SYNC goes out between these sends and their stamp
            try:
                for d, cw, position, tq, v in zip(self.drives, controlword, target, torque, velocity):
                    self._sending = d
                    d.controlword = cw
                    d.rpdo_msg.data = d.rpdo_data(cw, position, tq)
                    bus.send(d.rpdo_msg)
                    if d.velocity_msg is not None:
                        d.velocity_msg.data = d.velocity_data(v)
                        bus.send(d.velocity_msg)
                    sent.append((d, position))
            finally:
                stamp = self.wall()
                for d, position in sent:
                    d.earlier_sent_t, d.earlier_sent_target = d.sent_t, d.sent_target
                    d.sent_t, d.sent_target = stamp, position
        self._sending = None

    @property
    def last_sent(self):
        """The targets (counts) last sent, None before the first cycle."""
        return self._sent[-1][1] if self._sent else None

    def stream_reached(self):
        """Controller (lockstep: module) time at which the first streamed sample was
        reached, one period after it was sent; None before the stream."""
        return None if self.stream_start_cycle is None else (self.stream_start_cycle + 1) * self.period

    def send_stop(self):
        """The last resort of a runner whose cycles keep failing, outside the cycle: the
        quick stop to every configured drive at once, the time the quick stop needs from
        the speed last commanded, then Disable Voltage; send errors are passed over."""
        self._send_outside_cycle(cia402.CW_QUICK_STOP)
        time.sleep(self._stop_time())
        self._send_outside_cycle(cia402.CW_DISABLE_VOLTAGE)

    def _send_outside_cycle(self, controlword):
        hold = self.last_sent or self._hold()
        for d, position, tq in zip(self.drives, hold, self.torque_sent):
            if d.rpdo_msg is None:
                continue
            try:
                self.bus.send(can.Message(arbitration_id=d.rpdo_msg.arbitration_id, is_extended_id=False,
                                          data=d.rpdo_data(controlword, position, tq)))
                if d.velocity_msg is not None:
                    self.bus.send(can.Message(arbitration_id=d.velocity_msg.arbitration_id, is_extended_id=False,
                                              data=d.velocity_data(0)))
            except can.CanError:
                pass
        try:
            self.bus.send(self._sync)
        except can.CanError:
            pass

    def _stop_time(self):
        """s: the quick stop's time from the fastest speed the last two targets commanded,
        at most its time from the speed limit."""
        if len(self._sent) < 2:
            return 0.0
        (c0, a), (c1, b) = self._sent
        rad_per_count = [2 * math.pi / m.counts_per_rev for m in self.motors]
        speed = max(abs(y - x) * r for x, y, r in zip(a, b, rad_per_count)) / (max(1, c1 - c0) * self.period)
        return min(speed / self.settings.quick_stop_deceleration + REST_MARGIN_S, self._rest_cycles * self.period)

    def finish(self):
        """After the cycles, on every way out: every node to NMT PRE-OPERATIONAL (no PDO
        acts there any more, and SDO does, even for a node that had gone to STOPPED), then
        each drive that did not confirm SWITCH ON DISABLED in a TPDO is secured by SDO
        (:meth:`_secure_by_sdo`), the master's heartbeat going out before every transfer:
        should the master die or hang in between, the drives' consumers (running in
        PRE-OPERATIONAL too) see it stop and each drive takes its 0x6007 reaction. Last,
        the consumer is turned off on the nodes whose every axis is confirmed de-energised
        (the master's heartbeat ends with the run). ``not_disabled`` names the drives that
        confirmed it neither way (no answer, or another state), with the state last known;
        one makes the run's fault when it had none."""
        if self.heartbeat.sent:
            self.heartbeat.beat()
        self.shutdown()
        unconfirmed = [d for d in self.drives if d.rpdo_msg is not None and not self._confirmed_off(d)]
        secured = {}
        if unconfirmed or self.heartbeat.sent:
            notifier = can.Notifier(self.bus, self.network.listeners, 0.01)  # the SDO answers
            try:
                if unconfirmed:
                    secured = self._secure_by_sdo(unconfirmed)
                self._disarm_host_loss(secured)
            finally:
                notifier.stop()
        for d, state in secured.items():
            if state is not None:
                d.state = state
            if state not in DE_ENERGISED:
                self.not_disabled[d.motor.name] = d.state_name
        if self.not_disabled and self.fault is None:
            d = next(d for d in self.drives if d.motor.name in self.not_disabled)
            self.fault = DriveFault(f"did not confirm SWITCH ON DISABLED at the end of the run (last known state: "
                                    f"{d.state_name})", d.motor.node_id, d.motor.name)

    def _disarm_host_loss(self, secured):
        """Heartbeat consumer time 0 on each node that took it and whose every axis is
        de-energised, confirmed in a TPDO or by SDO (``secured``: drive -> state read); a
        drive not confirmed keeps it, and its reaction should the master stop."""
        if not self.heartbeat.sent:
            return  # no consumer has started
        index, sub = HEARTBEAT_CONSUMER
        for node, monitored in self.host_loss_monitored.items():
            axes = [d for d in self.drives if d.motor.node_id == node]
            if monitored and all(self._confirmed_off(d) or secured.get(d) in DE_ENERGISED for d in axes):
                self._sdo(axes[0], index, 0, sub)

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
