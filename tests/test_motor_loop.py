"""usrt._core.MotorLoop, the simulated drives' motor and CSP position loop, against an
integration written here: J w' = tau + load - b w, semi-implicit Euler (w first, theta
with the new w), tau the PD law plus the torque offset clamped to +-tau_max, the
reference from the substep's index (not accumulated as the loop does), the quick stop's
speed a closed form of the substep, the following error counted in substeps."""

import math

import numpy as np
import pytest

from usrt._core import MotorLoop, TorqueProfile

J, B, H, PERIOD = 2e-5, 1e-4, 5e-4, 4e-3
W = 2 * math.pi * 40.0
KP, KD = J * W * W, 2 * J * W


def loop(**fields):
    m = MotorLoop()
    m.inertia, m.viscous_friction, m.kp, m.kd, m.h, m.period = J, B, KP, KD, H, PERIOD
    m.tau_max, m.feed_forward, m.fe_window, m.fe_timeout, m.rad_per_count = 1.0, 1.0, 1.0, 1.0, 2 * math.pi / 4096
    for k, v in fields.items():
        setattr(m, k, v)
    return m


def clamp(x, limit):
    return max(-limit, min(limit, x))


def motor_substep(theta, omega, ref, r, tau_offset, tau_max, load):
    tau = clamp(KP * (ref - theta) + KD * (r - omega) + tau_offset, tau_max)
    omega = omega + H / J * (tau + load - B * omega)
    return theta + H * omega, omega, tau


def test_csp_segments_with_the_clamp_and_a_spring_load():
    """Fifty 4 ms segments of a fast sine, one substep a call: the torque limit holds the
    motor back in places, a spring load (a Python callable) pulls it, the velocity offset
    and feed-forward shape the rate reference; every substep as the integration here."""
    tau_max, k_spring, feed, v_off, tau_off = 0.02, 0.05, 0.7, 0.3, 0.004
    m = loop(tau_max=tau_max, feed_forward=feed, fe_window=1e3)
    theta = omega = 0.0
    ref_to, clamped, now = 0.0, 0, 0.0
    for cycle in range(50):
        target = 0.5 * math.sin(2 * math.pi * 20 * (cycle + 1) * PERIOD)
        ref_from, rate = ref_to, (target - ref_to) / PERIOD
        ref_to = target
        m.segment(target, tau_off, v_off)
        for i in range(1, 9):
            load = -k_spring * theta
            # along the segment to its end on the eighth substep (the next SYNC), its rate held there
            ref, r = ref_from + rate * (i * H), feed * rate + v_off
            theta, omega, tau = motor_substep(theta, omega, ref, r, tau_off, tau_max, load)
            clamped += abs(tau) == tau_max
            assert m.run(1, False, now, lambda th, w, t: -k_spring * th) == 0
            now += H
            assert (m.theta, m.omega, m.tau) == pytest.approx((theta, omega, tau), rel=1e-9, abs=1e-12)
    assert clamped > 20  # the clamp is part of what was compared


def test_the_reference_holds_at_the_segment_end_and_a_profile_loads_it():
    """Past its period the segment holds at ref_to with the velocity offset alone; the
    load a TorqueProfile over module time (its offset moved), against np.interp."""
    t, y = [0.0, 0.01, 0.02, 0.05], [0.0, 0.01, -0.005, 0.002]
    profile = TorqueProfile(t, y, t_offset=0.1)
    m = loop(velocity_offset=-0.2, ref_from=0.0, ref_to=0.02, ref_rate=0.02 / PERIOD)
    theta = omega = 0.0
    now0 = 0.095
    assert m.run(200, False, now0, profile) == 0
    for i in range(1, 201):
        s = i * H
        ref, r = (0.02 * s / PERIOD, 0.02 / PERIOD - 0.2) if s < PERIOD + 0.5 * H else (0.02, -0.2)
        load = float(np.interp(now0 + s - 0.1, t, y))
        theta, omega, tau = motor_substep(theta, omega, ref, r, 0.0, 1.0, load)
    assert (m.theta, m.omega, m.tau) == pytest.approx((theta, omega, tau), rel=1e-9, abs=1e-13)
    assert m.segment_t == pytest.approx(200 * H)
    assert profile.at(0.1 + 0.015) == pytest.approx(0.0025) and profile.at(0.0) == 0.0 and profile.at(1.0) == 0.002


def test_the_quick_stop_ramps_to_rest_under_a_constant_load():
    """From 50 rad/s the reference speed falls by decel h a substep to zero and holds:
    at rest only once the ramp is over and the shaft has settled."""
    decel, v0, load = 2000.0, 50.0, 0.003
    m = loop(quick_stop_decel=decel, ref_to=0.0, ref_rate=v0, omega=v0, fe_window=1e3)
    theta, omega, ref = 0.0, v0, 0.0
    states = []
    for i in range(1, 301):
        v = math.copysign(max(abs(v0) - i * decel * H, 0.0), v0)
        ref += v * H
        theta, omega, tau = motor_substep(theta, omega, ref, v, 0.0, 1.0, load)
        states.append((theta, omega, tau, ref, v))
    assert m.run(20, True, 0.0, load) == 0  # still ramping
    assert (m.theta, m.omega, m.ref_to, m.ref_rate) == pytest.approx(states[19][:2] + states[19][3:], rel=1e-9)
    flags = m.run(280, True, 0.0, load)
    theta, omega, tau, ref, v = states[-1]
    assert flags == MotorLoop.AT_REST
    assert m.ref_rate == 0.0 and v == 0.0
    assert (m.theta, m.omega, m.tau, m.ref_to) == pytest.approx((theta, omega, tau, ref), rel=1e-9, abs=1e-12)
    assert m.tau == pytest.approx(-load, rel=1e-3)  # holding the load at rest
    # the ramp's length: v0^2 / 2 decel less the half substep the discrete ramp takes off
    assert ref == pytest.approx(v0 ** 2 / (2 * decel) - v0 * H / 2, abs=decel * H * H)


def test_the_following_error_stops_the_run_at_its_substep():
    """A reference too fast for the torque limit: out of the window for more than the
    timeout (2.3 ms: the fifth substep out) stops the run there, not at its end."""
    window, timeout, rate = 0.01, 2.3e-3, 20.0
    m = loop(tau_max=0.005, fe_window=window, fe_timeout=timeout, ref_from=0.0, ref_to=rate * 0.1, ref_rate=rate)
    m.period = 0.1
    theta = omega = 0.0
    out, fault_at = 0, None
    for i in range(1, 201):
        ref = rate * i * H
        theta, omega, tau = motor_substep(theta, omega, ref, rate, 0.0, 0.005, 0.0)
        out = out + 1 if abs(ref - theta) > window else 0
        if out * H > timeout:
            fault_at = i
            break
    assert fault_at is not None and 5 < fault_at < 200 and out == 5
    assert m.run(200, False, 0.0, 0.0) == MotorLoop.FOLLOWING_ERROR
    assert (m.theta, m.omega, m.tau) == pytest.approx((theta, omega, tau), rel=1e-9)
    assert m.segment_t == pytest.approx(fault_at * H)
    assert m.fe_time == pytest.approx(5 * H)


def test_no_substep_leaves_no_torque_and_bad_loads_are_named():
    m = loop(tau=0.3, theta=0.1)
    assert m.run(0, False, 0.0, 0.0) == 0 and m.tau == 0.0 and m.theta == 0.1
    with pytest.raises(TypeError, match="load must be"):
        m.run(1, False, 0.0, "heavy")
    with pytest.raises(ZeroDivisionError):  # a load that raises leaves the state as it was
        m.run(5, False, 0.0, lambda th, w, t: 1 / 0)
    assert m.theta == 0.1
    with pytest.raises(ValueError, match="increase strictly"):
        TorqueProfile([0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="NaN or inf"):
        TorqueProfile([0.0, 1.0], [1.0, math.nan])
    with pytest.raises(ValueError, match="same length"):
        TorqueProfile([0.0, 1.0], [1.0])


def test_the_reported_position_and_torque_round_as_python_does():
    """Half to even (Python's round) and the torque saturated to 16 bits."""
    m = loop(rated_torque=0.5)
    c = m.rad_per_count
    for counts in (0.5, 1.5, -2.5, 3.49, 1e6 + 0.5):
        m.theta = counts * c
        assert m.position_counts() == round(m.theta / c)
    for tau in (0.25e-3, 0.75e-3, -1.25e-3, 0.3, 20.0, -20.0):
        m.tau = tau
        assert m.torque_per_mille() == max(-32768, min(32767, round(1000.0 * tau / 0.5)))
    m.tau = math.nan
    with pytest.raises(ValueError, match="NaN"):
        m.torque_per_mille()


def test_firmware_sims_profile_copies_and_pickles_to_the_same_torques():
    """firmware_sim.loads.TorqueProfile, now the engine's class underneath: copy, deepcopy and
    a pickle round trip give a profile of its own with the same samples, offset and torques
    (old: TypeError, the engine's class could not be pickled), evaluated after the original
    was read near its end (the index it keeps is not part of the value)."""
    import copy
    import pickle

    from firmware_sim.loads import TorqueProfile as SimProfile

    t = np.linspace(0.0, 1.0, 21)
    profile = SimProfile(t, np.sin(3 * t), t_offset=0.25)
    profile.at(1.1)
    probes = np.linspace(-0.1, 1.4, 61)
    for twin in (copy.copy(profile), copy.deepcopy(profile), pickle.loads(pickle.dumps(profile))):
        assert type(twin) is SimProfile and twin is not profile
        assert twin.t == profile.t and twin.torque == profile.torque and twin.t_offset == 0.25
        assert [twin(0.0, 0.0, x) for x in probes] == [profile(0.0, 0.0, x) for x in probes]
        assert np.allclose([twin.at(x) for x in probes], np.interp(probes - 0.25, t, np.sin(3 * t)), rtol=0, atol=1e-15)
        twin.t_offset = 0.5  # its own
        assert profile.t_offset == 0.25
