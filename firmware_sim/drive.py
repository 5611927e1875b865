"""One simulated CiA 402 cable drive: a canopen local node with the project's EDS
(:data:`usrt.control.cia402.EDS`), the 402 state machine, and a motor with its position
loop.

Cycle (SYNC-driven, cyclic synchronous position): on SYNC the drive transmits its TPDO
(statusword, position actual, torque actual, sampled at the SYNC), then applies the
RPDO it latched (controlword, target position, torque offset); over the next
interpolation period the position reference moves linearly from the last target to the
new one, so the drive is one cycle behind its target, as a CSP drive is.

Motor (SI, at the motor shaft): J w' = tau + tau_cable(theta, w, t) - b w, with
tau = clamp(Kp (theta_ref - theta) + Kd (w_ref - w) + tau_offset, +-tau_max),
Kp = J (2 pi f)^2, Kd = 2 zeta J (2 pi f), integrated semi-implicitly at the loop rate.
The encoder reports round(theta * counts_per_rev / 2 pi). With the power stage off
(every state but OPERATION ENABLED and QUICK STOP ACTIVE) the holding brake holds the
shaft. QUICK STOP ACTIVE ramps the reference speed to zero at 0x6085 and holds there,
keeping the torque offset (quick stop option code 6).
"""

import math

import can
import canopen

from firmware_sim.cia402_drive import Cia402StateMachine
from firmware_sim.faults import DriveFaults
from firmware_sim.loads import ConstantLoad
from usrt.control.cia402 import (CONTROLWORD, EDS, MODE_CSP, POSITION_ACTUAL, POWERED, STATUSWORD, TARGET_POSITION,
                                 TORQUE_ACTUAL, TORQUE_OFFSET)
from usrt.control.motor_model import MotorModel
from usrt.control.pdo_layout import pdo_struct

EMCY_FOLLOWING_ERROR = 0x8611
ERROR_REGISTER = {0x2310: 0x03, 0x8611: 0x21}  # generic + current / generic + manufacturer


class SimulatedDrive:
    def __init__(self, node_id, network, motor=None, load=None, faults=None, rng=None, eds=EDS):
        self.motor = motor or MotorModel()
        self.load = load or ConstantLoad()
        self.faults = faults or DriveFaults()
        self.rng, self.drop_fraction, self.drop_from = rng, 0.0, 0.0
        self.node = canopen.LocalNode(node_id, canopen.import_od(eds, node_id))
        network.add_node(self.node)
        self.id = node_id
        self.sm = Cia402StateMachine(self.faults.refuse)
        m = self.motor
        self.rad_per_count = 2 * math.pi / m.counts_per_rev
        self.theta = m.initial_counts * self.rad_per_count
        self.omega = 0.0
        w = 2 * math.pi * m.bandwidth_hz
        self.kp, self.kd = m.rotor_inertia * w * w, 2 * m.damping_ratio * m.rotor_inertia * w
        self.h = 1.0 / m.loop_rate_hz
        self.tau = self.tau_offset = 0.0
        self.now = 0.0
        self._pending = 0.0
        self.error_code = 0
        self.emcy_sent = False
        self.latched = None
        self.operational = False  # NMT OPERATIONAL: kept by the module as NMT commands arrive
        self._layout = None
        self._ref_from = self._ref_to = self.theta
        self._ref_rate = 0.0
        self._segment_t = 0.0
        self._fe_time = 0.0
        self.node.add_read_callback(self._on_read)
        self.node.add_write_callback(self._on_write)
        self._load_settings()
        self.node.sdo[0x608F][1].raw = m.counts_per_rev

    # ----- object dictionary -------------------------------------------------------------

    def _setting(self, index, sub=None):
        return (self.node.sdo[index] if sub is None else self.node.sdo[index][sub]).raw

    def _load_settings(self):
        self.mode = self._setting(0x6060)
        self.rated_torque = self._setting(0x6076) * 1e-3          # N m
        self.max_torque = self._setting(0x6072) * 1e-3 * self.rated_torque
        self.fe_window = self._setting(0x6065)                    # counts
        self.fe_timeout = self._setting(0x6066) * 1e-3            # s
        self.qs_decel = self._setting(0x6085) * self.rad_per_count  # rad/s^2
        self.period = self._setting(0x60C2, 1) * 10.0 ** self._setting(0x60C2, 2)
        self._tau_max = min(self.motor.peak_torque, self.max_torque)

    def _on_write(self, index, subindex, od, data):
        if 0x1400 <= index <= 0x1BFF:
            self._layout = None
        elif (index, subindex) == CONTROLWORD:  # by SDO it acts at once, as one in an RPDO does at its SYNC
            before = self.sm.state
            self.sm.command(int.from_bytes(data, "little"))
            self._apply(before, self._ref_to)
        elif index >= 0x6000:
            self.node.data_store.setdefault(index, {})[subindex] = bytes(data)
            self._load_settings()

    def _on_read(self, index, subindex, od):
        live = {0x6041: self.sm.statusword, 0x6064: self.position_counts, 0x6077: self.torque_per_mille,
                0x6061: lambda: self.mode, 0x603F: lambda: self.error_code,
                0x1001: lambda: ERROR_REGISTER.get(self.error_code, 0),
                0x60F4: lambda: round((self._reference() - self.theta) / self.rad_per_count)}
        return live[index]() if index in live and subindex == 0 else None

    def reset_communication(self):
        """NMT reset: communication objects back to the EDS, then boot-up and PRE-OPERATIONAL."""
        for index in [i for i in self.node.data_store if i < 0x2000]:
            del self.node.data_store[index]
        self._layout = None
        self.node.nmt.send_command(0x82)   # INITIALISING: the boot-up message
        self.node.nmt.send_command(0x80)   # PRE-OPERATIONAL: heartbeat from 0x1017
        if self.sm.state == "NOT READY TO SWITCH ON":
            self.sm.boot()

    def _compile_layout(self):
        self.node.rpdo.read()
        self.node.tpdo.read()
        rpdo, tpdo = self.node.rpdo[1], self.node.tpdo[1]
        self._rx, rx_keys = pdo_struct(rpdo)
        self._tx, tx_keys = pdo_struct(tpdo)
        self._rx_at = {key: rx_keys.index(key) if key in rx_keys else None
                       for key in (CONTROLWORD, TARGET_POSITION, TORQUE_OFFSET)}
        live = {STATUSWORD: self.sm.statusword, POSITION_ACTUAL: self.position_counts,
                TORQUE_ACTUAL: self.torque_per_mille}
        self._tx_values = [live.get(key, lambda: 0) for key in tx_keys]
        self._bus = self.node.network.bus
        self._tpdo_msg = can.Message(arbitration_id=tpdo.cob_id, data=bytes(self._tx.size), is_extended_id=False)
        self.rpdo_cob, self.tpdo_cob = rpdo.cob_id, tpdo.cob_id
        self._layout = (rpdo.enabled, tpdo.enabled)

    def layout(self):
        if self._layout is None:
            self._compile_layout()
        return self._layout

    # ----- live values -------------------------------------------------------------------

    def position_counts(self):
        return round(self.theta / self.rad_per_count)

    def torque_per_mille(self):
        return max(-32768, min(32767, round(1000.0 * self.tau / self.rated_torque)))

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

    def on_rpdo(self, data):
        if not self.dropped():
            self.latched = data

    def on_sync(self):
        if not self.operational or self.dropped():
            return
        rx_on, tx_on = self.layout()
        if tx_on and self.may_send(self.tpdo_cob):
            self._tpdo_msg.data = self._tx.pack(*[get() for get in self._tx_values])
            self._bus.send(self._tpdo_msg)
        if rx_on and self.latched is not None:
            values = self._rx.unpack(self.latched)
            at = self._rx_at
            before = self.sm.state
            if at[CONTROLWORD] is not None:
                self.sm.command(values[at[CONTROLWORD]])
            target = values[at[TARGET_POSITION]] * self.rad_per_count if at[TARGET_POSITION] is not None else \
                self._ref_to
            self.tau_offset = values[at[TORQUE_OFFSET]] * 1e-3 * self.rated_torque \
                if at[TORQUE_OFFSET] is not None else 0.0
            self._apply(before, target)

    def _apply(self, before, target):
        state = self.sm.state
        if state == "OPERATION ENABLED" and self.mode == MODE_CSP:
            if before != "OPERATION ENABLED":
                self._ref_to = self.theta   # enabling takes over from where the shaft is
            self._ref_from, self._ref_to = self._ref_to, target
            self._ref_rate = (self._ref_to - self._ref_from) / self.period
            self._segment_t = 0.0
        elif state == "QUICK STOP ACTIVE" and before != state:
            self._ref_to = self._reference_at_stop()
        elif state not in POWERED:
            self._ref_to, self._ref_rate = self.theta, 0.0

    def _reference_at_stop(self):
        """The quick stop starts from the reference where it is, at its speed if the
        segment is not done."""
        if self._segment_t >= self.period:
            self._ref_rate = 0.0
        return self._interpolated()

    def fault(self, code):
        """Fault reaction: FAULT, brake on, EMCY with the code and the error register."""
        self.sm.fault()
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
        self._run(steps)

    def _run(self, steps):
        h = self.h
        state = self.sm.state
        if state not in POWERED:
            self.omega = self.tau = 0.0
            self.now += steps * h
            return
        J, b = self.motor.rotor_inertia, self.motor.viscous_friction
        kp, kd, tau_max, tau_offset = self.kp, self.kd, self._tau_max, self.tau_offset
        # a constant load (the common case) is read once, not called every substep
        load, external = (None, self.load.torque) if isinstance(self.load, ConstantLoad) else (self.load, 0.0)
        theta, omega, now = self.theta, self.omega, self.now
        window, fe_time, fe_timeout = self.fe_window * self.rad_per_count, self._fe_time, self.fe_timeout
        segment_t, period, ref_from, ref_to, rate = self._segment_t, self.period, self._ref_from, self._ref_to, \
            self._ref_rate
        quick_stop, dv = state == "QUICK STOP ACTIVE", self.qs_decel * h
        tau, end = 0.0, now + steps * h
        for _ in range(steps):
            now += h
            if not quick_stop:
                segment_t += h
                if segment_t < period:
                    ref, r = ref_from + rate * segment_t, rate
                else:
                    ref, r = ref_to, 0.0
            else:  # the reference speed ramps to zero, then holds
                rate = rate - dv if rate > dv else rate + dv if rate < -dv else 0.0
                ref_to += rate * h
                ref, r = ref_to, rate
            tau = kp * (ref - theta) + kd * (r - omega) + tau_offset
            tau = tau_max if tau > tau_max else -tau_max if tau < -tau_max else tau
            if load is not None:
                external = load(theta, omega, now)
            omega += h * (tau + external - b * omega) / J
            theta += h * omega
            if abs(ref - theta) > window:
                fe_time += h
                if fe_time > fe_timeout:
                    break
            else:
                fe_time = 0.0
        self.theta, self.omega, self.tau, self.now, self._fe_time = theta, omega, tau, end, fe_time
        self._segment_t, self._ref_to = segment_t, ref_to
        if quick_stop:
            self._ref_rate = rate
        self.sm.following_error = fe_time > 0
        if fe_time > fe_timeout:
            self.fault(EMCY_FOLLOWING_ERROR)  # the rest of the period passes braked
