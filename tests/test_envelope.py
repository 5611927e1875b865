"""The capability envelope: the limiting constraint is the one that binds (raising the
torque limit raises the envelope where torque limited it and nowhere else), the reported
figures are the simulated run's, the cells are the same serially and on Dask, and
usrt-envelope writes its table, JSON and figure, resuming a finished table."""

import csv
import json
import math

import numpy as np
import pytest

import usrt
from usrt.capability import sinusoid
from usrt.capability.cli import main as envelope_main
from usrt.control import ActuationModule, Motor
from usrt.errors import InputError

from helpers import central_difference, run_main

YAW = math.radians(90.0)
QUICK = sinusoid.Cycles(ramp=1, settle=1, measure=1, samples=48)
AMPLITUDES = np.radians([2.0, 6.0, 10.0, 14.0, 18.0])


def module(torque_limit, velocity_limit=200.0):
    return ActuationModule(motors=[Motor(name=f"m{3 * (k - 1) + j}", segment=k, cable=j, torque_limit=torque_limit,
                                         velocity_limit=velocity_limit) for k in (1, 2) for j in (1, 2, 3)])


def quick_envelope(m, **kw):
    return usrt.envelope(usrt.Parameters(), m, frequencies=[0.5, 1.0], directions=[YAW], amplitudes=AMPLITUDES,
                         cycles=QUICK, rtol=1e-8, atol=1e-10, **kw)


@pytest.fixture(scope="module")
def tight():
    # 0.025 N m holds 25 N on the 10 mm spool through the 10:1 gearbox; 200 rad/s is 0.2 m/s of cable
    return quick_envelope(module(0.025))


def test_raising_the_torque_limit_raises_the_envelope_only_where_torque_limited_it(tight):
    slow, fast = tight.rows
    assert slow["limiting"] == "torque" and fast["limiting"] == "speed", (slow["limiting_detail"],
                                                                          fast["limiting_detail"])
    assert slow["torque_use"] <= 1.0 and fast["speed_use"] <= 1.0
    loose = quick_envelope(module(0.25))
    slow2, fast2 = loose.rows
    assert slow2["amplitude_deg"] > slow["amplitude_deg"]
    assert slow2["limiting"] != "torque"
    for name in ("amplitude_deg", "peak_moment_Nm", "rms_moment_Nm", "tip_amplitude_m", "speed_use"):
        assert fast2[name] == fast[name], name
    assert fast2["limiting"] == "speed"
    # the torque fractions scale with the limit alone: the same runs, read against another limit
    assert fast2["torque_use"] == pytest.approx(fast["torque_use"] / 10, rel=1e-12)


def test_a_cell_reports_the_runs_own_figures(tight):
    slow = tight.rows[0]
    tail = usrt.Tail()
    run = sinusoid.simulate(tail, module(0.025), 0.5, YAW, math.radians(slow["amplitude_deg"]), QUICK,
                            usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    assert slow["peak_moment_Nm"] == run.peak_moment and slow["tip_amplitude_m"] == run.tip_amplitude
    # the motor torque is the largest tension times spool radius over gear ratio (no friction: tie-off tension)
    t = np.linspace(0.0, QUICK.total / 0.5, int(round(QUICK.total * QUICK.samples)) + 1)
    delta, _, _ = sinusoid.commanded(tail, 0.5, YAW, math.radians(slow["amplitude_deg"]), QUICK, t)
    T = tail.simulate(usrt.Trajectory(t, delta_des=delta), t, options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10)).T
    assert slow["torque_use"] == pytest.approx(T.max() * 0.010 / 10.0 / 0.025, rel=1e-12)
    # the oscillating moment's peak is at least its RMS, and near sqrt(2) of it for a near-sinusoid
    assert run.rms_moment <= run.peak_moment <= 1.5 * run.rms_moment


def test_with_cable_friction_the_torque_is_the_motors_tension():
    # mu_cable > 0: the motor pulls the tie-off tension through the holes' friction, and the
    # torque fraction is that tension's (recomputed here from each output's q, T and J v
    # through Tail.cable_tensions, not the simulator's record)
    tail, amplitude = usrt.Tail(usrt.Parameters(mu_cable=0.15)), math.radians(10.0)
    options = usrt.SimulationOptions(rtol=1e-8, atol=1e-10)
    run = sinusoid.simulate(tail, module(0.025), 0.5, YAW, amplitude, QUICK, options)
    t = np.linspace(0.0, QUICK.total / 0.5, int(round(QUICK.total * QUICK.samples)) + 1)
    delta, _, _ = sinusoid.commanded(tail, 0.5, YAW, amplitude, QUICK, t)
    res = tail.simulate(usrt.Trajectory(t, delta_des=delta), t, options=options)
    S = tail.n_segments
    motor = np.array([tail.cable_tensions(q, T, delta_rate=(tail.cable_jacobian(q) @ v).reshape(S, 3).T)["motor"]
                      for q, v, T in zip(res.q, res.v, res.T)])
    assert run.usage["torque"]["fraction"] == pytest.approx(np.abs(motor).max() * 0.010 / 10.0 / 0.025, rel=1e-9)
    assert abs(np.abs(motor).max() - res.T.max()) > 1e-3 * res.T.max()  # friction changes what the motors hold


def test_the_motion_is_a_sinusoid_on_every_cable_and_its_rates_its_derivatives():
    tail = usrt.Tail()
    t = np.linspace(0.0, 2.0, 4001)
    d, a = math.radians(20.0), math.radians(20.0)
    delta, rate, acc = sinusoid.commanded(tail, 1.0, d, a, sinusoid.Cycles(), t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(rate[1:-1], (delta[2:] - delta[:-2]) / (2 * dt), atol=1e-6)
    np.testing.assert_allclose(acc[1:-1], (rate[2:] - rate[:-2]) / (2 * dt), atol=1e-4)
    assert np.abs(delta[0]).max() == 0.0 and np.abs(rate[0]).max() == 0.0   # eased in from rest
    # past the ramp every cable is a sin(w t) u, u the cables' rate along the bend at the straight pose
    n = usrt.capability.bend_direction(d, 6)
    u = central_difference(lambda s: tail.cable_displacements(s[0] * n), np.zeros(1))[..., 0]
    after = t >= 1.0
    np.testing.assert_allclose(delta[after], a * np.sin(2 * np.pi * t[after])[:, None, None] * u, rtol=0, atol=1e-10)
    assert (np.abs(u) > 0.01).all()                          # every cable moves, the followers too


def test_the_joint_motion_is_the_bend_mapped_into_the_cables_and_its_rates_its_derivatives():
    tail = usrt.Tail()
    t = np.linspace(0.0, 2.0, 4001)
    d, a = math.radians(30.0), math.radians(20.0)
    delta, rate, acc = sinusoid.commanded(tail, 1.0, d, a, sinusoid.Cycles(), t, motion="joint")
    dt = t[1] - t[0]
    np.testing.assert_allclose(rate[1:-1], (delta[2:] - delta[:-2]) / (2 * dt), atol=1e-6)
    np.testing.assert_allclose(acc[1:-1], (rate[2:] - rate[:-2]) / (2 * dt), atol=1e-4)
    n = usrt.capability.bend_direction(d, 6)
    for i in (0, 1500, 3000):   # ramp and after: s(t) sin(w t) of the bend
        x = min(t[i], 1.0)
        s = x ** 3 * (10 - 15 * x + 6 * x * x)
        np.testing.assert_allclose(delta[i], tail.cable_displacements(a * s * np.sin(2 * np.pi * t[i]) * n),
                                   atol=1e-12)
    with pytest.raises(InputError, match="motion 'task': expected one of cable, joint"):
        usrt.envelope(motion="task")


def test_every_cable_plays_its_sinusoid_and_none_is_stretched_by_the_shape():
    # a large motion: the pulled cables hold their sinusoid, the others lie slack beyond it
    tail = usrt.Tail()
    d, a = math.radians(45.0), math.radians(30.0)
    t = np.linspace(0.0, QUICK.total, int(round(QUICK.total * QUICK.samples)) + 1)
    delta, _, _ = sinusoid.commanded(tail, 1.0, d, a, QUICK, t)
    res = tail.simulate(usrt.Trajectory(t, delta_des=delta), t, options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    shape = np.array([tail.cable_displacements(q) for q in res.q])
    assert (shape - delta).max() < 1e-5                        # no cable longer than its motor lets it be
    taut = np.abs(shape - delta) < 1e-5
    assert taut.any(axis=0).all() and (~taut).any(axis=0).all()  # each cable pulls for a while and follows slack
    assert len(res.events) > 4                                 # the pull handed over as the bend turns


def test_a_bend_and_its_mirror_image_make_the_mirrored_wrench():
    # the tail is symmetric about its x-z plane (cables 2 and 3 swap): a bend towards -y and its
    # mirror towards +y give F_y, M_x and M_z of opposite signs, the rest equal
    tail, m = usrt.Tail(), module(0.5, 600.0)
    options = usrt.SimulationOptions(rtol=1e-8, atol=1e-10)
    a = sinusoid.simulate(tail, m, 1.0, math.radians(60.0), math.radians(6.0), QUICK, options)
    b = sinusoid.simulate(tail, m, 1.0, math.radians(-60.0), math.radians(6.0), QUICK, options)
    mirror = np.array([1, -1, 1, -1, 1, -1])
    np.testing.assert_allclose(a.body_wrench, b.body_wrench * mirror, rtol=0, atol=1e-4 * np.abs(a.body_wrench).max())
    assert a.peak_moment == pytest.approx(b.peak_moment, rel=1e-5)
    for c in a.usage:
        assert a.usage[c]["fraction"] == pytest.approx(b.usage[c]["fraction"], rel=1e-6), c


def test_bad_lists_are_refused():
    with pytest.raises(InputError, match="amplitudes: must be strictly increasing"):
        usrt.envelope(amplitudes=[0.2, 0.1])
    with pytest.raises(InputError, match="frequencies: every value must be > 0"):
        usrt.envelope(frequencies=[0.0])


def test_the_cells_are_the_same_on_two_dask_workers(dask_scheduler, tight):
    on_dask = quick_envelope(module(0.025), scheduler=dask_scheduler)
    for a, b in zip(tight.rows, on_dask.rows):
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])), k


def test_usrt_envelope_writes_and_resumes(tmp_path):
    out = tmp_path / "env"
    args = ["--frequencies", "1", "--directions-deg", "0,90", "--amplitudes-deg", "2,4", "--cycles", "1,1,1",
            "--workers", "0", "--out", out, "--plot", "--rtol", "1e-8", "--atol", "1e-10"]
    r = run_main(envelope_main, *args)
    assert r.returncode == 0, r.stderr
    with open(out / "envelope.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(float(x["frequency_hz"]), float(x["direction_deg"])) for x in rows] == [(1.0, 0.0), (1.0, 90.0)]
    summary = json.loads((out / "envelope.json").read_text())
    assert len(summary["cells"]) == 2 and summary["small_signal"]["modes"]
    assert (out / "envelope.png").stat().st_size > 10_000
    before = (out / "envelope.csv").read_text()
    args.remove("--plot")
    again = run_main(envelope_main, *args)
    assert again.returncode == 0 and (out / "envelope.csv").read_text() == before
    other = run_main(envelope_main, *[("2,6" if a == "2,4" else a) for a in args])
    assert other.returncode == 2 and "other settings" in other.stderr


@pytest.mark.parametrize("args, message", [
    (["--amplitudes-deg", "4,2"], "amplitudes: must be strictly increasing"),
    (["--amplitudes-deg", "2,95"], "is a bend of each joint past 90 degrees"),
    (["--frequencies", "0,1"], "frequencies: every value must be > 0"),
    (["--workers", "-1"], "--workers -1: expected a whole number >= 0"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "a cluster given by its scheduler has its own workers"),
    (["--rtol", "nan"], "--rtol nan: must be a finite number > 0"),
    (["--cycles", "1,1"], "expected RAMP,SETTLE,MEASURE"),
    (["--cycles", "0,1,1"], "cycles: ramp must be a number of periods > 0"),
    (["--frequencies", "one"], "expected a,b,c or start:stop:step"),
])
def test_usrt_envelope_refuses_bad_options_with_exit_2(tmp_path, args, message):
    r = run_main(envelope_main, "--out", tmp_path / "env", "--workers", "0", *args) if "--workers" not in args \
        else run_main(envelope_main, "--out", tmp_path / "env", *args)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / "env" / "envelope.csv").exists()
