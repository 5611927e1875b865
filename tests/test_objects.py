"""The engine's objects as Python values: reprs that show their values, Parameters
equality, pickling (what multiprocessing and Dask send to workers) of parameters, tails,
trajectories, options and every result type, and Tail.params read-only."""

import concurrent.futures
import multiprocessing
import os
import pickle

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, sweep_q

BENT = np.r_[np.zeros(6), np.radians([10.0, -5, 8, 3, -6, 4])]


def changed(p, name):
    """A copy of p with field ``name`` moved off its value (and still valid): scalars and
    arrays by a factor and an offset, tie_off by moving segment 1's end a disk."""
    value = getattr(p, name)
    if name == "tie_off":
        candidates = [[value[0] + 1] + value[1:], [value[0] - 1] + value[1:]]
    else:
        value = np.asarray(value)
        candidates = [value * 1.01 + 1e-3, value * 0.99]
    for candidate in candidates:
        try:
            return usrt.Parameters(**{**p.to_dict(), name: candidate})
        except ValueError:
            continue
    raise AssertionError(f"no valid change of Parameters.{name} from {value!r}")


def same(a, b):
    """Exactly equal values: arrays (NaN equal to NaN), lists, dicts, scalars."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    return type(a) is type(b) and a == b


def public_values(obj):
    """Every public attribute that is not a method: the object's fields as Python sees them."""
    names = [n for n in dir(obj) if not n.startswith("_") and not callable(getattr(obj, n))]
    return {n: getattr(obj, n) for n in names}


def assert_round_trip(obj):
    back = pickle.loads(pickle.dumps(obj))
    assert type(back) is type(obj)
    before, after = public_values(obj), public_values(back)
    assert before.keys() == after.keys() and len(before) > 0
    for name in before:
        assert same(before[name], after[name]), name
    if hasattr(obj, "__len__"):
        assert len(back) == len(obj)
    return back


# ----- Parameters -----------------------------------------------------------------------


@pytest.mark.parametrize("name", usrt.Parameters.field_names)
def test_parameters_are_equal_field_by_field(name):
    p = usrt.Parameters()
    q = changed(p, name)
    assert q != p and not (q == p)
    assert usrt.Parameters(**q.to_dict()) == q
    back = usrt.Parameters(**q.to_dict())
    setattr(back, name, getattr(p, name))
    assert back == p


@pytest.mark.parametrize("name", usrt.Parameters.field_names)
def test_parameters_pickle_every_field(name):
    q = changed(usrt.Parameters(), name)
    back = pickle.loads(pickle.dumps(q))
    assert type(back) is usrt.Parameters and back == q
    for field in usrt.Parameters.field_names:
        assert same(getattr(back, field), getattr(q, field)), field


@pytest.mark.parametrize("name", usrt.Parameters.field_names)
def test_the_repr_of_parameters_shows_every_value_and_evaluates_back(name):
    q = changed(usrt.Parameters(), name)
    text = repr(q)
    assert text.startswith("usrt.Parameters(")
    for field in usrt.Parameters.field_names:
        assert f"{field}=" in text
    assert eval(text, {"usrt": usrt}) == q


def test_parameters_compare_only_with_parameters_and_are_not_hashable():
    p = usrt.Parameters()
    assert p != "usrt.Parameters()" and p != p.to_dict()
    assert p == usrt.Tail().params  # a tail's read-only copy holds the same values
    with pytest.raises(TypeError, match="unhashable"):
        hash(p)


def test_an_unpickled_state_is_validated():
    """What pickle does: a new object, then its state (here as a newer or a damaged pickle
    would hold it)."""
    for state, words in [({"k_exx": [1.0] * 6}, "unknown field 'k_exx'; did you mean 'k_ex'"),
                         ({"mass": [0.1] * 5}, "mass")]:  # five links, the other per-link fields six
        with pytest.raises(ValueError, match=words):
            usrt.Parameters.__new__(usrt.Parameters).__setstate__(state)


# ----- Tail.params ------------------------------------------------------------------------


@pytest.mark.parametrize("name", usrt.Parameters.field_names)
def test_a_tails_parameters_are_read_only(name):
    tail = usrt.Tail()
    value = getattr(tail.params, name)
    with pytest.raises(AttributeError, match=rf"Tail.params.{name}: .*read-only.*tail.params.copy\(\)"):
        setattr(tail.params, name, value)


def test_a_changed_copy_of_a_tails_parameters_makes_a_new_tail():
    tail = usrt.Tail()
    p = tail.params.copy()
    p.g = 0.0
    assert type(p) is usrt.Parameters and p != tail.params
    np.testing.assert_array_equal(usrt.Tail(p).gravity_forces(BENT), np.zeros(12))
    assert np.abs(tail.gravity_forces(BENT)).max() > 1e-3  # the first tail kept its gravity
    back = pickle.loads(pickle.dumps(tail.params))
    assert type(back) is type(tail.params) and back == tail.params
    with pytest.raises(AttributeError, match="read-only"):
        back.g = 0.0


# ----- tails, trajectories, options -------------------------------------------------------


def test_tails_pickle_with_their_parameters_and_static_options():
    p = changed(usrt.Parameters(), "g")
    tail = usrt.Tail(p)
    tail.static_options = usrt.StaticOptions(tolerance=1e-9, max_iterations=40, tension_tolerance=2e-9,
                                             max_step=0.2, slack_tolerance=2e-6)
    back = pickle.loads(pickle.dumps(tail))
    assert type(back) is usrt.Tail and back.params == tail.params
    assert same(public_values(back.static_options), public_values(tail.static_options))
    np.testing.assert_array_equal(back.gravity_forces(BENT), tail.gravity_forces(BENT))
    assert repr(tail) == "usrt.Tail(n_links=6, n_segments=2, tie_off=[3, 6])"


@pytest.mark.parametrize("kind", ["q_des", "delta_des"])
def test_trajectories_pickle_with_their_samples(kind):
    t, q = sweep_q(steps=101, t_end=0.5)
    t, q = t[:21], q[:21]
    samples = q if kind == "q_des" else np.array([usrt.Tail().cable_displacements(x) for x in q])
    traj = usrt.Trajectory(t, **{kind: samples})
    np.testing.assert_array_equal(traj.t, t)
    np.testing.assert_array_equal(getattr(traj, kind), samples)
    assert getattr(traj, "delta_des" if kind == "q_des" else "q_des") is None
    back = assert_round_trip(traj)
    # the same spline: the same dynamic run
    tail = usrt.Tail()
    a, b = tail.simulate(traj, t[:4]), tail.simulate(back, t[:4])
    np.testing.assert_array_equal(a.q, b.q)
    assert repr(traj) == f"usrt.Trajectory(kind='{traj.kind}', samples=21, t_begin=0.0, t_end=0.1)"


@pytest.mark.parametrize("options", [
    usrt.StaticOptions(tolerance=1e-11, max_iterations=7, tension_tolerance=3e-9, max_step=0.125, slack_tolerance=1e-5),
    usrt.SimulationOptions(rtol=1e-7, atol=3e-9, max_steps=1234, max_events=55, tension_tolerance=2e-9,
                           slack_tolerance=4e-9),
])
def test_options_pickle_and_their_repr_evaluates_back(options):
    assert_round_trip(options)
    back = eval(repr(options), {"usrt": usrt})
    assert same(public_values(back), public_values(options))


# ----- results ----------------------------------------------------------------------------


def test_static_results_pickle_every_field(tail):
    delta = tail.cable_displacements(BENT)
    solved = tail.solve_static(delta)
    assert solved.converged
    back = assert_round_trip(solved)
    assert repr(back) == repr(solved) and "status='converged'" in repr(solved)
    assert f"q={np.round(solved.q, 4).tolist()!r}" in repr(solved)
    # an unconverged answer: NaN q, T and delta, its status and message
    tail.static_options = usrt.StaticOptions(max_iterations=1)
    failed = tail.solve_static(delta * 3)
    assert not failed.converged and np.isnan(failed.q).all()
    assert_round_trip(failed)


def test_static_trajectories_pickle_every_field(tail):
    _, q = sweep_q(steps=6, t_end=0.1)
    seq = np.array([tail.cable_displacements(x) for x in q])
    seq[3] = -0.05  # every cable pulled 5 cm in: no physical set, NaN, its status
    traj = tail.static_trajectory(seq)
    assert traj.failed_steps >= 1
    assert_round_trip(traj)
    assert repr(traj) == f"usrt.StaticTrajectory(steps=6, n_segments=2, failed_steps={traj.failed_steps})"


def test_simulation_results_pickle_every_field():
    tail = usrt.Tail()
    t, q = sweep_q(steps=101, t_end=0.5)
    result = tail.simulate(usrt.Trajectory(t, q_des=q), t[:11])
    assert len(result.events) == 2  # a switch each segment: the events' fields go too
    back = assert_round_trip(result)
    assert not back.partial and repr(back) == repr(result)
    assert repr(result).startswith("usrt.SimulationResult(outputs=11, t_begin=0.0, t_end=0.05")


def test_a_failed_runs_error_pickles_with_its_partial_result():
    with pytest.raises(usrt.SimulationError) as err:
        usrt.Tail().simulate_passive(BENT, np.zeros(12), 1.0, np.linspace(0, 1, 11),
                                     options=usrt.SimulationOptions(max_steps=20))
    e = err.value
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is usrt.SimulationError and str(back) == str(e)
    assert (back.t, back.flag) == (e.t, e.flag)
    assert back.partial.partial and 1 <= len(back.partial) < 11
    assert same(public_values(back.partial), public_values(e.partial))


def test_solutions_pickle():
    sol = usrt.run(os.path.join(EXAMPLES, "sweep.csv"))
    back = pickle.loads(pickle.dumps(sol))
    assert type(back) is usrt.Solution
    assert same(vars(back), vars(sol))


# ----- worker processes -------------------------------------------------------------------


def _solve(tail, delta):
    return tail.solve_static(delta)


def test_a_worker_process_solves_with_a_pickled_tail():
    """What Dask and multiprocessing do: the tail goes to a fresh process (spawned: no
    memory shared with this one) and the result comes back, both by pickle."""
    p = changed(usrt.Parameters(), "k_ex")
    tail = usrt.Tail(p)
    deltas = [tail.cable_displacements(BENT * s) for s in (0.5, 1.0)]
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        results = list(pool.map(_solve, [tail] * len(deltas), deltas))
    for delta, r in zip(deltas, results):
        here = tail.solve_static(delta)
        assert r.converged and same(public_values(r), public_values(here))


def test_the_elastic_plant_shows_its_cables_and_its_time():
    plant = usrt.ElasticPlant(usrt.Tail(), stiffness=1e4)
    assert repr(plant) == "usrt.ElasticPlant(stiffness=10000.0, damping=50.0, toe_tension=1.0, t=None)"
    plant.reset(0.25, np.zeros(12))
    assert repr(plant).endswith(", t=0.25)")
