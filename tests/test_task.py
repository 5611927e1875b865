"""Inverse statics (docs/model.md section 9) against what it must satisfy, checked with the
forward model only: the solved displacements' static shape meets the target; a tip's answer
is the least-tension member of its family (perturbed along the family, the effort rises);
the derivatives are central differences of solves; an out-of-reach answer is as near as a
derivative-free search over static shapes gets; a path is followed without jumps."""

import numpy as np
import pytest

import usrt
from usrt import _core
from usrt.reachable import bend_angles

TAIL = usrt.Tail(usrt.Parameters())
P = TAIL.params


def tip_of(q):
    return TAIL.kinematics(q)["disks"][-1]


def directions_of(q):
    R = TAIL.kinematics(q)["rotations"]
    return np.array([R[d][:, 2] for d in P.tie_off])


def within_stops(q):
    return bool((bend_angles(q, P.n_links) <= P.beta_lim).all())


def static_shapes(seed, count, scale=0.3, pairs=True):
    """Static shapes of random commanded displacements, within the stops (with two taut
    cables a segment when ``pairs``)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        s = TAIL.solve_static(TAIL.cable_displacements(rng.uniform(-scale, scale, TAIL.nq)))
        if s.converged and within_stops(s.q) and (not pairs or all(len(c) == 2 for c in s.taut)):
            out.append(s)
    return out


def taut_cables(taut):
    return [(j - 1, k) for k, cables in enumerate(taut) for j in cables]


def test_directions_round_trip_gives_the_shape_back():
    for s in static_shapes(1, 6):
        r = TAIL.solve_task(directions=directions_of(s.q))
        assert r.converged and r.reachable, r.message
        assert r.residual < 1e-10  # TaskOptions.tolerance on the direction rows
        assert np.abs(r.q - s.q).max() < 1e-9
        assert r.taut == s.taut
        assert np.abs(r.directions - directions_of(s.q)).max() < 1e-9
        # forward statics of the solved displacements: the same shape
        f = TAIL.solve_static(r.delta, taut=r.taut)
        assert np.abs(f.q - s.q).max() < 1e-9


def effort_along_family(r, eps):
    """The tension effort of the static shape with the target's tip and the first taut
    cable's displacement moved by eps (m): the other taut cables' displacements found by
    Newton with a finite-difference Jacobian on forward statics."""
    target = r.tip
    cables = taut_cables(r.taut)
    delta = r.delta.copy()
    delta[cables[0]] += eps
    warm = dict(q0=r.q, T0=r.T, taut=r.taut)

    def solve(d):
        s = TAIL.solve_static(d, **warm)
        assert s.converged and s.taut == r.taut
        return s

    for _ in range(20):
        s = solve(delta)
        e = tip_of(s.q) - target
        if np.abs(e).max() < 1e-10:
            return float(np.sum(s.T ** 2))
        J = np.empty((3, len(cables) - 1))
        for c, cable in enumerate(cables[1:]):
            d = delta.copy()
            d[cable] += 1e-7
            J[:, c] = (tip_of(solve(d).q) - tip_of(s.q)) / 1e-7
        step = np.linalg.lstsq(J, -e, rcond=None)[0]
        for c, cable in enumerate(cables[1:]):
            delta[cable] += step[c]
    raise AssertionError("the family member did not converge")


def test_tip_round_trip_is_the_least_tension_member_of_its_family():
    checked = 0
    for s in static_shapes(2, 6):
        target = tip_of(s.q)
        r = TAIL.solve_task(tip=target)
        assert r.converged and r.reachable, r.message
        assert np.abs(r.tip - target).max() < 1e-9 and r.residual < 1e-9
        # the shape the target came from is in the family: the answer needs no more effort
        assert r.effort <= np.sum(s.T ** 2) + 1e-9
        # forward statics of the solved displacements reaches the target
        f = TAIL.solve_static(r.delta, q0=r.q, T0=r.T, taut=r.taut)
        assert np.abs(tip_of(f.q) - target).max() < 1e-9
        assert abs(np.sum(f.T ** 2) - r.effort) < 1e-6
        if len(taut_cables(r.taut)) < 4:
            continue  # a bound holds the optimum (a cable at zero tension); no family inside the taut set
        assert abs(effort_along_family(r, 0.0) - r.effort) < 1e-6
        for eps in (-5e-5, 5e-5):  # m: small enough to keep every taut tension positive
            assert effort_along_family(r, eps) > r.effort + 1e-6
        checked += 1
    assert checked >= 3


def central_difference(solve, target, h):
    """d(q, delta, T)/d target of the warm solves at target +- h e_i."""
    flat = np.asarray(target, float).ravel()
    out = {"q": [], "delta": [], "T": []}
    for i in range(flat.size):
        e = np.zeros_like(flat)
        e[i] = h
        a, b = solve((flat + e).reshape(np.shape(target))), solve((flat - e).reshape(np.shape(target)))
        for name in out:
            out[name].append((getattr(a, name) - getattr(b, name)) / (2 * h))
    return {name: np.stack(v, axis=-1) for name, v in out.items()}


@pytest.mark.parametrize("kind", ["tip", "directions"])
def test_derivatives_are_central_differences_of_solves(kind):
    s = static_shapes(3, 1)[0]
    target = tip_of(s.q) if kind == "tip" else directions_of(s.q)
    r = TAIL.solve_task(**{kind: target})
    assert r.converged and r.reachable
    fd = central_difference(lambda x: TAIL.solve_task(**{kind: x}, q0=r.q), target, 1e-6)
    scale = max(1.0, np.abs(r.dq_dtarget).max())
    assert np.abs(r.dq_dtarget - fd["q"]).max() < 1e-5 * scale
    assert np.abs(r.ddelta_dtarget - fd["delta"]).max() < 1e-5 * max(1.0, np.abs(r.ddelta_dtarget).max())
    assert np.abs(r.dT_dtarget - fd["T"]).max() < 1e-5 * max(1.0, np.abs(r.dT_dtarget).max())
    if kind == "tip":  # the achieved tip follows the target one for one
        D = np.stack([tip_of(r.q + 1e-7 * dq) - tip_of(r.q - 1e-7 * dq) for dq in r.dq_dtarget.T], axis=1) / 2e-7
        assert np.abs(D - np.eye(3)).max() < 1e-6


def nearest_by_search(target, seed=0):
    """The least distance from target to a tip of a static shape within the stops, by
    derivative-free search: random commanded shapes, then random steps from the nearest
    in the cable displacements (shrinking), each step a forward static solve."""
    rng = np.random.default_rng(seed)
    best, shape = np.inf, None
    for _ in range(1500):
        d = TAIL.cable_displacements(rng.uniform(-1, 1, TAIL.nq) * P.beta_lim)
        s = TAIL.solve_static(d)
        if s.converged and within_stops(s.q) and np.linalg.norm(tip_of(s.q) - target) < best:
            best, shape = np.linalg.norm(tip_of(s.q) - target), (d, s)
    d, s = shape
    sigma = 5e-3
    for it in range(400):
        dn = d + rng.normal(0.0, sigma, d.shape)
        sn = TAIL.solve_static(dn, q0=s.q, T0=s.T, taut=s.taut)
        if sn.converged and within_stops(sn.q) and np.linalg.norm(tip_of(sn.q) - target) < best:
            best, d, s = np.linalg.norm(tip_of(sn.q) - target), dn, sn
        elif it % 50 == 49:
            sigma *= 0.6
    return best


@pytest.mark.parametrize("target", [(0.3, 0.3, 0.5), (0.0, 0.0, 0.6)])
def test_an_out_of_reach_tip_is_the_nearest_reachable_one(target):
    target = np.array(target)
    r = TAIL.solve_task(tip=target)
    assert r.converged and not r.reachable and r.status == "unreachable"
    assert abs(r.residual - np.linalg.norm(r.tip - target)) < 1e-12
    assert within_stops(r.q + 0.0) or max(bend_angles(r.q, P.n_links)) < P.beta_lim + 1e-9
    f = TAIL.solve_static(r.delta, q0=r.q, T0=r.T, taut=r.taut)  # a static shape of its displacements
    assert np.abs(tip_of(f.q) - r.tip).max() < 1e-9
    search = nearest_by_search(target)
    assert r.residual <= search + 1e-9  # no static shape the search found is nearer
    assert search - r.residual < 1e-4  # and the search, refined, comes within 0.1 mm of it


def tip_circle(n=501):
    a = np.linspace(0.0, 2 * np.pi, n)
    return np.c_[0.1 * np.cos(a), 0.1 * np.sin(a), np.full(n, 0.42)]


def test_task_trajectory_follows_the_tip_circle_without_jumps():
    tips = tip_circle()
    tr = TAIL.task_trajectory(tips=tips)
    assert tr.failed_steps == 0 and tr.unreachable_steps == 0
    assert np.asarray(tr.reachable).all() and np.nanmax(tr.residual) < 1e-9
    assert np.abs(tr.achieved - tips).max() < 1e-9
    # each step's change in delta within twice what the derivative predicts for the tip's move
    d = tr.delta.reshape(len(tips), -1)
    moved = np.linalg.norm(np.diff(tips, axis=0), axis=1)
    slope = max(np.linalg.norm(TAIL.solve_task(tip=tips[s], q0=tr.q[s]).ddelta_dtarget.reshape(6, 3), 2)
                for s in range(0, len(tips), 50))
    assert (np.abs(np.diff(d, axis=0)).max(axis=1) <= 2 * slope * moved).all()
    # every step is the warm solve of its target: the same as solve_task from the step before
    for s in (1, 137, 400):
        r = TAIL.solve_task(tip=tips[s], q0=tr.q[s - 1])
        assert np.abs(r.q - tr.q[s]).max() < 1e-7


def test_task_trajectory_switches_pairs_with_the_directions_of_the_sweep():
    # the reference sweep's static shapes switch segment 2's pair twice (docs/model.md section 7)
    t = np.linspace(0.0, 0.5, 101)
    q_des = np.zeros((len(t), TAIL.nq))
    q_des[:, P.n_links:] = np.radians(15.0) * np.cos(np.pi * t / 0.5)[:, None]
    sweep = TAIL.static_trajectory(np.stack([TAIL.cable_displacements(q) for q in q_des]))
    assert len({s[1] for s in sweep.taut}) == 3
    tr = TAIL.task_trajectory(directions=np.stack([directions_of(q) for q in sweep.q]))
    assert tr.failed_steps == 0 and np.asarray(tr.reachable).all()
    assert np.abs(tr.q - sweep.q).max() < 1e-8
    assert [s[1] for s in tr.taut] == [s[1] for s in sweep.taut]


def test_an_unconverged_solve_is_nan_with_its_status():
    tail = usrt.Tail(usrt.Parameters())
    tail.task_options = _core.TaskOptions(tolerance=1e-30)  # not reachable in floating point
    r = tail.solve_task(tip=tip_circle()[0])
    assert not r.converged and not r.reachable and r.status == "max_iterations"
    assert np.isnan(r.q).all() and np.isnan(r.T).all() and np.isnan(r.delta).all() and np.isnan(r.residual)
    assert r.dq_dtarget.size == 0
    tr = tail.task_trajectory(tips=tip_circle(3))
    assert tr.failed_steps == 3 and np.isnan(tr.q).all() and tr.status == ["max_iterations"] * 3
    assert tr.taut == [None] * 3


def test_bad_targets_name_the_argument():
    with pytest.raises(ValueError, match="exactly one of tip"):
        TAIL.solve_task()
    with pytest.raises(ValueError, match="exactly one of tip"):
        TAIL.solve_task(tip=[0, 0, 0.4], directions=np.eye(3)[:2])
    with pytest.raises(ValueError, match="tip"):
        TAIL.solve_task(tip=[0, 0.4])
    with pytest.raises(ValueError, match="directions"):
        TAIL.solve_task(directions=[[0, 0, 1], [0, 0, 0]])
    with pytest.raises(ValueError, match="tips"):
        TAIL.task_trajectory(tips=[[0, 0, np.nan]])
    with pytest.raises(ValueError, match="q0"):
        TAIL.solve_task(tip=[0, 0, 0.4], q0=np.zeros(3))


def test_task_options_results_and_tails_pickle():
    import pickle

    from test_objects import assert_round_trip, public_values, same

    options = _core.TaskOptions(tolerance=1e-11, optimality_tolerance=2e-9, max_iterations=31, max_step=0.125,
                                tension_tolerance=3e-9, stop_tolerance=2e-12, reach_tolerance=5e-9, max_working_sets=17)
    assert_round_trip(options)
    assert same(public_values(eval(repr(options), {"usrt": usrt})), public_values(options))
    tail = usrt.Tail(usrt.Parameters())
    tail.task_options = options
    back = pickle.loads(pickle.dumps(tail))
    assert same(public_values(back.task_options), public_values(options))
    r = TAIL.solve_task(tip=tip_circle()[0])
    assert repr(assert_round_trip(r)) == repr(r)
    assert_round_trip(TAIL.solve_task(tip=[0.0, 0.0, 0.6]))  # out of reach
    assert_round_trip(TAIL.task_trajectory(directions=np.stack([directions_of(s.q) for s in static_shapes(4, 3)])))


def gravity_rows(q, g_b, h=1e-6):
    """The generalised gravity forces -dV/dq, V = -sum_j m_j g_b . c_j(q), by central
    differences of the centres of mass alone."""
    def V(x):
        return -sum(m * np.dot(g_b, c) for m, c in zip(P.mass, TAIL.kinematics(x)["coms"]))

    e = np.eye(TAIL.nq)
    return np.array([-(V(q + h * e[a]) - V(q - h * e[a])) / (2 * h) for a in range(TAIL.nq)])


def test_a_tilted_base_solves_the_statics_under_gravity_in_base_axes():
    tilt = usrt.BaseMotion.still(rpy=(0.4, -0.3, 0.2))
    g_b = tilt.at(0.0).rotation.T @ [-9.81, 0.0, 0.0]
    q_level = np.r_[np.full(6, 0.05), np.full(6, 0.1)]
    # the differences hold the engine's gravity rows on the level base: the sign and the size
    np.testing.assert_allclose(gravity_rows(q_level, np.array([-9.81, 0, 0])), TAIL.gravity_forces(q_level),
                               atol=1e-6)
    for kind, target in (("tip", tip_of(q_level)), ("directions", directions_of(q_level))):
        r = TAIL.solve_task(**{kind: target}, base=tilt)
        level = TAIL.solve_task(**{kind: target})
        assert r.converged and r.reachable and level.converged
        achieved = tip_of(r.q) if kind == "tip" else directions_of(r.q)
        np.testing.assert_allclose(achieved, target, atol=1e-9)
        # in equilibrium with gravity along g_b: springs, cables and the weight in base axes
        rows = TAIL.spring_forces(r.q) + TAIL.cable_forces(r.q, r.T) + gravity_rows(r.q, g_b)
        np.testing.assert_allclose(rows, 0.0, atol=1e-6)
        assert np.abs(TAIL.spring_forces(r.q) + TAIL.cable_forces(r.q, r.T) + TAIL.gravity_forces(r.q)).max() > 0.01
        assert np.abs(r.q - level.q).max() > 1e-3  # the tilt moved the shape
        # the solved displacements hold the shape on that base (forward statics)
        f = TAIL.solve_static(r.delta, q0=r.q, base=tilt)
        np.testing.assert_allclose(f.q, r.q, atol=1e-8)
    # along a path, each step as its own solve on the base; the base a pose as well
    tips = np.array([tip_of(q_level * s) for s in (0.8, 1.0)])
    path = TAIL.task_trajectory(tips=tips, base=tilt.at(0.0))
    for s in range(2):
        np.testing.assert_allclose(path.q[s], TAIL.solve_task(tip=tips[s], base=tilt).q, atol=1e-7)
    moving = usrt.BaseMotion(np.array([0.0, 1.0]), rpy=np.array([[0.0, 0, 0], [0.5, 0, 0]]))
    with pytest.raises(ValueError, match="statics takes a still base"):
        TAIL.solve_task(tip=tips[0], base=moving)
    with pytest.raises(ValueError, match="statics takes a still base"):
        TAIL.task_trajectory(tips=tips, base=moving)


def test_the_taut_cables_of_an_answer_are_its_pairs():
    r = TAIL.solve_task(tip=tip_circle()[0])
    assert type(r).taut is type(r).pairs  # one property under the statics' name too
    assert r.converged and all(1 <= len(c) <= 2 for c in r.pairs)
    for k, cables in enumerate(r.pairs):
        for j in range(1, 4):
            assert (r.T[j - 1, k] > 0) if j in cables else (r.T[j - 1, k] == 0)
    # the pairs hold the shape: the forward statics of the displacements with those cables taut
    f = TAIL.solve_static(r.delta, q0=r.q, T0=r.T, taut=r.pairs)
    assert f.converged and f.taut == r.pairs
    np.testing.assert_allclose(f.q, r.q, atol=1e-8)
    tr = TAIL.task_trajectory(tips=tip_circle(5))
    assert type(tr).taut is type(tr).pairs and tr.pairs[0] == TAIL.solve_task(tip=tip_circle(5)[0]).pairs


def rotation_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_the_workspace_on_a_tilted_base_turns_with_the_base_where_gravity_does_not_change():
    # The base-frame statics see gravity only as g_b = R_b^T g: two bases with the same g_b
    # have the same base-frame workspace, and in the world the second's is the first's turned
    # by R_2 R_1^T. Gravity here is along -x (docs/model.md section 8), so a turn about x
    # (the robot's yaw, R_b = Rx(yaw) Ry(pitch) Rz(roll)) keeps g_b; without gravity any turn does.
    rpy = np.array([0.4, -0.3, 0.2])
    first = usrt.BasePose(rpy=rpy, position=[0.1, -0.2, 0.3])
    turned = usrt.BasePose(rpy=rpy + [0, 0, 0.7], position=[0.1, -0.2, 0.3])
    a, b = TAIL.workspace(n=41, base=first), TAIL.workspace(n=41, base=usrt.BaseMotion.still(rpy=turned.rpy,
                                                                                            position=turned.position))
    level = TAIL.workspace(n=41)
    np.testing.assert_allclose(b.tip, a.tip, atol=1e-10)
    x = np.array(first.position)
    np.testing.assert_allclose(b.tip_world - x, (a.tip_world - x) @ rotation_x(0.7).T, atol=1e-10)
    np.testing.assert_allclose(a.tip_world, x + a.tip @ np.asarray(first.rotation).T, atol=1e-12)
    assert np.abs(a.tip - level.tip).max() > 1e-3  # the tilt changed the statics
    # each point is the forward static shape of its displacements under that base's gravity
    for s in range(1, len(a), 7):
        f = TAIL.solve_static(a.delta[s], base=first)
        np.testing.assert_allclose(tip_of(f.q), a.tip[s], atol=1e-8)
    # the unloaded tail sags along gravity in the world
    straight = np.asarray(first.rotation) @ tip_of(np.zeros(TAIL.nq)) + x
    sag = a.tip_world[0] - straight
    assert a.ray[0] == -1 and np.dot(sag, [-1.0, 0, 0]) > 0.5 * np.linalg.norm(sag) > 0
    # without gravity every base gives the level set, turned
    p = P.copy()
    p.g = 0.0
    weightless = usrt.Tail(p)
    flat, tilted = weightless.workspace(n=41), weightless.workspace(n=41, base=first)
    np.testing.assert_allclose(tilted.tip_world, x + flat.tip @ np.asarray(first.rotation).T, atol=1e-10)
    moving = usrt.BaseMotion(np.array([0.0, 1.0]), rpy=np.array([[0.0, 0, 0], [0.5, 0, 0]]))
    with pytest.raises(ValueError, match="still base"):
        TAIL.workspace(n=9, base=moving)
