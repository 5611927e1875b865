"""Dynamic model on IDA: energy, constraints, the static limit, switching events, an
independent integrator, and failures reported with their partial results."""

import os

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import usrt
from helpers import EXAMPLES, assert_cables_hold, sweep_q


def no_damping(**kw):
    return usrt.Parameters(c_dmp=[0.0] * 6, c1=0.0, k0=0.0, **kw)


BENT = np.r_[np.full(6, 0.25), np.full(6, -0.1)]  # a bent state, released from rest


def test_passive_energy_is_conserved_without_damping():
    tail = usrt.Tail(no_damping())
    opts = usrt.SimulationOptions(rtol=1e-9, atol=1e-11)
    r = tail.simulate_passive(BENT, np.zeros(12), 2.0, np.linspace(0, 2, 201), options=opts)
    e = np.array([tail.energy(q, v) for q, v in zip(r.q, r.v)])
    assert np.abs(e - e[0]).max() < 1e-6 * abs(e[0])
    assert np.abs(r.q - BENT).max() > 0.05  # it swung
    assert r.stats["steps"] > 0 and r.stats["jacobian_evals"] > 0
    # fresh Jacobians are kept over steps and re-formed for IDA's new cj in between
    assert r.stats["matrix_setups"] > r.stats["jacobian_evals"]


def test_passive_energy_never_increases_with_damping():
    tail = usrt.Tail()
    r = tail.simulate_passive(BENT, np.zeros(12), 1.0, np.linspace(0, 1, 201),
                              options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    e = np.array([tail.energy(q, v) for q, v in zip(r.q, r.v)])
    assert (np.diff(e) <= 1e-9 * abs(e[0])).all()
    assert e[-1] < e[0] - 1e-3  # and it does dissipate


def test_passive_agrees_with_scipy_radau():
    tail = usrt.Tail()
    q0, v0 = BENT, np.zeros(12)

    def rhs(_, x):
        q, v = x[:12], x[12:]
        forces = tail.gravity_forces(q) + tail.spring_forces(q) + tail.damping_forces(q, v)
        return np.r_[v, np.linalg.solve(tail.mass_matrix(q), forces - tail.bias_forces(q, v))]

    t = np.linspace(0, 0.5, 51)
    ref = solve_ivp(rhs, (0, 0.5), np.r_[q0, v0], method="Radau", t_eval=t, rtol=1e-11, atol=1e-12)
    assert ref.success
    r = tail.simulate_passive(q0, v0, 0.5, t, options=usrt.SimulationOptions(rtol=1e-10, atol=1e-12))
    np.testing.assert_allclose(r.q, ref.y[:12].T, atol=1e-6)


def test_stops_engage_without_stalling():
    tail = usrt.Tail()
    q0 = np.zeros(12)
    q0[:6] = np.radians(33.0)
    v0 = np.zeros(12)
    v0[:6] = 6.0  # swinging through the stops at 35 deg
    r = tail.simulate_passive(q0, v0, 0.3, np.linspace(0, 0.3, 61))
    beta = np.arccos(np.cos(r.q[:, :6]) * np.cos(r.q[:, 6:]))
    assert beta.max() > np.radians(35.5)
    assert len(r) == 61


@pytest.fixture(scope="module")
def sweep_run():
    tail = usrt.Tail()
    t, q = sweep_q()
    res = tail.simulate(usrt.Trajectory(t, q_des=q), t)
    return tail, t, q, res


def assert_physical(tail, q_des, r, after, tol=1e-6):
    """Past `after` (the outputs of a start-up transient): the taut cables hold their
    commanded displacements and pull, the slack ones carry nothing and are not stretched
    (to `tol`, m and N)."""
    delta_des = np.array([tail.cable_displacements(x) for x in q_des])
    for s in np.nonzero(after)[0]:
        for k, cables in enumerate(r.taut[s]):
            for j in range(3):
                if j + 1 in cables:
                    assert abs(r.delta[s, j, k] - delta_des[s, j, k]) < tol
                    assert r.T[s, j, k] >= -tol
                else:
                    assert r.T[s, j, k] == 0.0
                    assert r.delta[s, j, k] <= delta_des[s, j, k] + tol  # slack cables stay slack


def test_sweep_tracks_the_taut_cables(sweep_run):
    tail, t, q, r = sweep_run
    assert len(r) == len(t) and not r.partial
    assert_physical(tail, q, r, t >= 0.05)  # past the start-up transient


def test_the_results_arrays_are_the_engines_in_c_order(sweep_run):
    """The arrays are the engine's buffers handed over without a copy (a long run's result
    is held once): C-contiguous float64 of the documented shapes, the same array at every
    access, laid out as the kinematics and the body wrench computed here from q say; the
    taut sets once per distinct set, and as a mask."""
    tail, t, q, r = sweep_run
    N = len(t)
    shapes = {"t": (N,), "q": (N, 12), "v": (N, 12), "vdot": (N, 12), "T": (N, 3, 2), "motor_tensions": (N, 3, 2),
              "delta": (N, 3, 2), "body_wrench": (N, 6)}
    for name, shape in shapes.items():
        a = getattr(r, name)
        assert a.shape == shape and a.dtype == np.float64 and a.flags["C_CONTIGUOUS"], name
        assert getattr(r, name) is a, name
    np.testing.assert_array_equal(r.t, t)
    np.testing.assert_allclose(r.delta, [tail.cable_displacements(x) for x in r.q], atol=1e-12)
    np.testing.assert_allclose(r.body_wrench, tail.body_wrench(r.q, r.v, r.vdot), rtol=1e-9, atol=1e-9)
    mask = np.zeros((N, 2, 3), dtype=bool)
    for s, sets in enumerate(r.taut):
        for k, cables in enumerate(sets):
            mask[s, k, [c - 1 for c in cables]] = True
    np.testing.assert_array_equal(r.taut_mask, mask)
    assert (np.moveaxis(r.T, 1, 2)[~mask] == 0).all() and (np.moveaxis(r.T, 1, 2)[mask] > 0).any()
    assert len({id(sets) for sets in r.taut}) == len(set(r.taut))  # one tuple per distinct set


@pytest.mark.parametrize("rtol, tol", [(1e-4, 1e-4), (1e-6, 1e-6), (1e-8, 1e-6)])
def test_a_start_inside_the_moving_sweep(rtol, tol):
    """From the static shape at rest at t = 0.05 s, with the cables already moving: the
    follower of segment 2 is drawn taut at once, at the rate the motor pulls it in, and the
    impact of that take-up (not the velocity before it, at which it would have to push)
    decides which cables hold. It used to fail at every tolerance, 69 us in."""
    tail = usrt.Tail()
    t, q = sweep_q()
    late = t >= 0.05 - 1e-12
    r = tail.simulate(usrt.Trajectory(t, q_des=q), t[late], options=usrt.SimulationOptions(rtol=rtol, atol=1e-2 * rtol))
    assert len(r) == late.sum() and not r.partial
    assert any(e["reason"] == "stretch" for e in r.events)
    assert_physical(tail, q[late], r, t[late] >= 0.1, tol)


def test_the_sweep_on_zero_actuation_springs():
    """The README's dynamics after `p.k_ex = usrt.springs.zero_actuation(p)`: a segment on one
    cable has its others drawn in under it, and holds. It used to fail at 0.266 s."""
    p = usrt.Parameters()
    p.k_ex = usrt.springs.zero_actuation(p)
    tail = usrt.Tail(p)
    t, q = sweep_q()
    r = tail.simulate(usrt.Trajectory(t, q_des=q), t)
    assert len(r) == len(t) and not r.partial
    assert_physical(tail, q, r, t >= 0.05)
    # segment 1 has its cable 3 go slack at zero tension as its cable 2 takes over: released
    # where it would be stretched at once, it used to be drawn taut again at the same instant
    assert len(r.events) < 20
    # as usrt-run --model dynamic --springs zero solves it (it left 235 of 501 samples unsolved)
    sol = usrt.run(os.path.join(EXAMPLES, "sweep.csv"), model="dynamic", springs="zero")
    assert sol.solved.all() and sol.summary["failed_samples"] == 0


def test_sweep_passes_segment_two_through_the_static_pairs(sweep_run, capsys):
    """The fast sweep goes through the static model's pairs in order; when is the slow
    sweep's business (test_slow_sweep_releases_where_the_corrected_statics_does): at 0.5 s
    the links' inertia moves the switches by tens of milliseconds."""
    tail, t, q, r = sweep_run
    statics = tail.static_trajectory(np.array([tail.cable_displacements(x) for x in q]))
    seg2 = [e for e in r.events if e["segment"] == 2]
    # the same passage as the static model (12 -> 23 -> 13), possibly through one-cable sets
    # (at 0.213 s segment 1's take-up would make segment 2 push: it dips to (3,) and back)
    sets = [seg2[0]["from"]] + [e["to"] for e in seg2]
    pairs = [p for p in sets if len(p) == 2]
    assert [p for i, p in enumerate(pairs) if i == 0 or p != pairs[i - 1]] == [(1, 2), (2, 3), (1, 3)]
    static_seg2 = [s[1] for s in statics.taut]
    static_switch = t[[s for s in range(1, len(t)) if static_seg2[s] != static_seg2[s - 1]]]
    dyn_into_23 = next(e["t"] for e in seg2 if e["to"] == (2, 3))
    dyn_out_of_23 = next(e["t"] for e in seg2 if e["from"] == (2, 3))
    with capsys.disabled():
        print(f"\nsegment 2 leaves 1+2 at t = {seg2[0]['t']:.4f} s (static {static_switch[0]:.4f} s), "
              f"2+3 from {dyn_into_23:.4f} to {dyn_out_of_23:.4f} s (static {static_switch[0]:.4f} to "
              f"{static_switch[1]:.4f} s)")


def test_static_limit_of_a_slow_sweep():
    """At T_end = 20 s the dynamic answer is the static one: angles within 1e-3 rad, and
    tensions within 1e-2 N once the viscous joint load of the slow motion (which statics
    leaves out: ~0.1 N at the default damping) is added to the statics to first order,
    [K -J_t^T; J_t 0] [dq; dT] = [-f_damping; 0]."""
    tail = usrt.Tail()
    t, q = sweep_q(steps=2001, t_end=20.0)
    sel = slice(None, None, 50)
    res = tail.simulate(usrt.Trajectory(t, q_des=q), t[sel])
    statics = tail.static_trajectory(np.array([tail.cable_displacements(x) for x in q[sel]]))
    # past the start-up transient and the short ring-down after each switch
    late = t[sel] > 1.0
    for e in res.events:
        late &= ~((t[sel] >= e["t"]) & (t[sel] < e["t"] + 0.25))
    same = np.nonzero(np.array([a == b for a, b in zip(res.taut, statics.taut)]) & late)[0]
    assert len(same) > 0.8 * late.sum()
    np.testing.assert_allclose(res.q[same], statics.q[same], atol=1e-3)
    for s in same:
        qs, Ts = statics.q[s], statics.T[s]
        taut = [(j, k) for k, cables in enumerate(statics.taut[s]) for j in range(3) if j + 1 in cables]
        J = tail.cable_jacobian(qs)[[3 * k + j for j, k in taut]]
        K = tail.static_stiffness(qs, Ts)
        A = np.block([[K, -J.T], [J, np.zeros((len(taut), len(taut)))]])
        f = tail.damping_forces(qs, res.v[s])
        dT = np.linalg.solve(A, np.r_[-f, np.zeros(len(taut))])[12:]
        expected = Ts.copy()
        for (j, k), d in zip(taut, dT):
            expected[j, k] += d
        np.testing.assert_allclose(res.T[s], expected, atol=1e-2)
    # the correction is what closes the gap: without it the tensions differ by more
    assert np.abs(res.T[same] - statics.T[same]).max() > 2e-2


def test_slow_sweep_releases_where_the_corrected_statics_does():
    """At T_end = 20 s a pair's cable goes slack where the statics with the first-order
    viscous correction (as in the slow-sweep test above) brings its tension to zero: the
    damping moves the crossing by ~40 ms, its correction predicts it to well within the
    10 ms sampling (what is left: the neglected inertia and the rates by finite differences)."""
    tail = usrt.Tail()
    t, q = sweep_q(steps=2001, t_end=20.0)
    trajectory = usrt.Trajectory(t, q_des=q)
    t, q = t[t <= 12.0], q[t <= 12.0]  # past both releases
    res = tail.simulate(trajectory, t[::100])
    statics = tail.static_trajectory(np.array([tail.cable_displacements(x) for x in q]))
    v = np.gradient(statics.q, t, axis=0)
    releases = [e for e in res.events if e["segment"] == 2 and len(e["from"]) == 2]
    assert [(e["from"], e["to"]) for e in releases] == [((1, 2), (2,)), ((2, 3), (3,))]
    for e in releases:
        cable = next(c for c in e["from"] if c not in e["to"]) - 1
        s = next(s for s in range(len(t)) if statics.taut[s][1] != e["from"] and t[s] > e["t"] - 0.1)
        corrected = []
        for x in range(s - 10, s):
            qs, Ts, sets = statics.q[x], statics.T[x], statics.taut[x]
            taut = [(j, k) for k, cables in enumerate(sets) for j in range(3) if j + 1 in cables]
            J = tail.cable_jacobian(qs)[[3 * k + j for j, k in taut]]
            A = np.block([[tail.static_stiffness(qs, Ts), -J.T], [J, np.zeros((len(taut), len(taut)))]])
            dT = np.linalg.solve(A, np.r_[-tail.damping_forces(qs, v[x]), np.zeros(len(taut))])[12:]
            corrected.append(Ts[cable, 1] + dT[taut.index((cable, 1))])
        slope, intercept = np.polyfit(t[s - 10:s], corrected, 1)
        assert abs(-intercept / slope - e["t"]) < 5e-3
        assert abs(t[s] - e["t"]) > 0.02  # the uncorrected statics is off by more


def test_one_switch_at_the_right_time():
    """Segment 2's cable 1 loses its tension once as the sweep comes back towards the
    middle; the event time agrees with a fine re-run bisected by hand."""
    tail = usrt.Tail()
    t, q = sweep_q()
    tr = usrt.Trajectory(t, q_des=q)
    first = tail.simulate(tr, np.linspace(0, 0.16, 161))
    events = [e for e in first.events if e["segment"] == 2]
    assert len(events) == 1 and events[0]["from"] == (1, 2) and events[0]["reason"] == "tension"
    te = events[0]["t"]
    # hand bisection on a dense re-run of the tension of cable 1, segment 2
    dense = np.linspace(te - 0.01, te - 1e-6, 2001)
    fine = tail.simulate(tr, np.r_[0.0, dense], options=usrt.SimulationOptions(rtol=1e-9, atol=1e-11))
    T1 = fine.T[1:, 0, 1]
    assert (T1 > 0).all() and T1[0] > T1[-1]
    slope = (T1[-1] - T1[-2]) / (dense[-1] - dense[-2])
    crossing = dense[-1] - T1[-1] / slope
    assert abs(crossing - te) < 1e-4


def test_gravity_taken_away_at_once_releases_and_takes_up_cables():
    """On a fixed base without gravity, started from the shape at rest under gravity: the
    load changes at once, cables release and take up again (impacts) and every switch is
    judged after its impact, so the run goes on to the end with every cable pulling or paid out."""
    t, q = sweep_q()
    rest = usrt.Tail().solve_static(usrt.Tail().cable_displacements(q[0]))
    weightless = usrt.Tail(usrt.Parameters(g=0.0))
    res = weightless.simulate(usrt.Trajectory(t, q_des=q), t, q0=rest.q)
    assert res.t[-1] == t[-1]
    reasons = [e["reason"] for e in res.events if e["t"] < 0.03]
    assert "tension" in reasons and "stretch" in reasons
    assert_cables_hold(weightless, q, res)


def test_progress_callback_reports_every_output():
    tail = usrt.Tail()
    t, q = sweep_q(steps=51)
    seen = []
    tail.simulate(usrt.Trajectory(t, q_des=q), t[:11], progress=lambda done, total: seen.append((done, total)))
    assert seen == [(i, 11) for i in range(2, 12)]


def test_cable_displacement_trajectories_and_a_given_start():
    tail = usrt.Tail()
    t, q = sweep_q(steps=101, t_end=0.5)
    d = np.array([tail.cable_displacements(x) for x in q])
    a = tail.simulate(usrt.Trajectory(t, delta_des=d), t[:21])
    b = tail.simulate(usrt.Trajectory(t, q_des=q), t[:21])
    np.testing.assert_allclose(a.q, b.q, atol=1e-5)
    c = tail.simulate(usrt.Trajectory(t, q_des=q), t[:21], q0=a.q[0], v0=np.zeros(12))
    np.testing.assert_allclose(c.q[-1], a.q[-1], atol=1e-5)


def test_failures_raise_with_the_time_flag_and_partial_result():
    tail = usrt.Tail()
    with pytest.raises(usrt.SimulationError) as err:
        tail.simulate_passive(BENT, np.zeros(12), 1.0, np.linspace(0, 1, 11),
                              options=usrt.SimulationOptions(max_steps=20))
    e = err.value
    assert e.flag == "IDA_TOO_MUCH_WORK" and 0 < e.t < 1.0
    assert e.partial.partial and 1 <= len(e.partial) < 11
    assert np.isfinite(e.partial.q).all()
    n = len(e.partial)  # only the rows reached
    assert e.partial.t.shape == (n,) and e.partial.q.shape == e.partial.vdot.shape == (n, 12)
    assert e.partial.T.shape == (n, 3, 2) and e.partial.taut_mask.shape == (n, 2, 3) and len(e.partial.taut) == n


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda t, tr: t.simulate(tr, np.linspace(0, 0.6, 5)), "outside the trajectory's time range"),
        (lambda t, tr: t.simulate(tr, [0.1, 0.05]), r"t_out\[1\] does not increase"),
        (lambda t, tr: t.simulate(tr, [0.0, 0.1], q0=np.zeros(5)), "q0"),
        (lambda t, tr: t.simulate_passive(np.zeros(12), np.zeros(12), -1.0), "t_end"),
        (lambda t, tr: t.simulate_passive(np.zeros(12), np.zeros(12), 1.0, [0.5, 2.0]), r"\[0, t_end\]"),
        (lambda t, tr: usrt.Trajectory([0.0, 0.0, 1.0], q_des=np.zeros((3, 12))), r"t\[1\]"),
        (lambda t, tr: usrt.Trajectory([0.0, 1.0], q_des=np.zeros((2, 12)), delta_des=np.zeros((2, 3, 2))),
         "exactly one"),
        (lambda t, tr: t.simulate(usrt.Trajectory([0.0, 1.0], q_des=np.zeros((2, 11))), [0.0]), "channels"),
        (lambda t, tr: usrt.SimulationOptions(rtol=0.0), "rtol"),
    ],
)
def test_bad_input(call, words):
    tail = usrt.Tail()
    t, q = sweep_q(steps=51)
    with pytest.raises(ValueError, match=words):
        call(tail, usrt.Trajectory(t, q_des=q))
