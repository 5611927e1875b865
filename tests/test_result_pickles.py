"""Pickled states carry their layout's number (cpp/bindings/pickle_layout.hpp): a round trip
keeps every field, the states written before layouts were numbered load where they hold
this build's fields (the 18-entry SimulationResult of the builds before 1f147c4 converted to
what this build holds), and every other layout is refused with a message naming it."""

import copyreg
import pickle

import numpy as np
import pytest

import usrt
from helpers import sweep_q
from test_objects import BENT, assert_round_trip, public_values, same

STATS = ("steps", "residual_evals", "jacobian_evals", "nonlinear_iterations", "error_test_failures",
         "nonlinear_failures", "matrix_setups")


class Written:
    """Pickles as an object of like's class with `state`, as a file another build wrote holds it:
    the class's new object, then its state set."""

    def __init__(self, like, state):
        self.like, self.state = like, state

    @property
    def __class__(self):  # what pickle checks a new object's class against
        return type(self.like)

    def __reduce_ex__(self, protocol):
        return copyreg.__newobj__, (type(self.like),), self.state


def unpickled(like, state):
    return pickle.loads(pickle.dumps(Written(like, state)))


def simulation():
    t, q = sweep_q(steps=101, t_end=0.5)
    return usrt.Tail().simulate(usrt.Trajectory(t, q_des=q), t[:11])


def moving_base_simulation():
    t = np.linspace(0.0, 0.05, 11)
    base = usrt.BaseMotion(t, rpy=np.c_[0.5 * t, 0 * t, 0 * t], position=np.c_[t ** 2, 0 * t, 0 * t])
    return usrt.Tail().simulate_passive(BENT, np.zeros(12), 0.05, t, base=base)


def partial_simulation():
    with pytest.raises(usrt.SimulationError) as err:
        usrt.Tail().simulate_passive(BENT, np.zeros(12), 1.0, np.linspace(0, 1, 11),
                                     options=usrt.SimulationOptions(max_steps=20))
    return err.value.partial


def task_trajectory():
    tail = usrt.Tail()
    shapes = [tail.solve_static(tail.cable_displacements(BENT * s)) for s in (0.3, 0.6)]
    return tail.task_trajectory(tips=np.array([tail.kinematics(r.q)["disks"][-1] for r in shapes]))


MAKERS = {
    "Trajectory": lambda: usrt.Trajectory(*sweep_q(steps=5)),
    "SimulationOptions": lambda: usrt.SimulationOptions(rtol=1e-7, max_events=7),
    "StaticOptions": lambda: usrt.StaticOptions(tolerance=1e-11, max_step=0.125),
    "TaskOptions": lambda: usrt.TaskOptions(max_working_sets=17),
    "StaticResult": lambda: usrt.Tail().solve_static(usrt.Tail().cable_displacements(BENT)),
    "StaticTrajectory": lambda: usrt.Tail().static_trajectory(
        np.array([usrt.Tail().cable_displacements(BENT * s) for s in (0.2, 0.5, 1.0)])),
    "TaskResult": lambda: usrt.Tail().solve_task(tip=[0.0, 0.0, 0.6]),
    "TaskTrajectory": task_trajectory,
    "SimulationResult": simulation,
}


@pytest.mark.parametrize("name", MAKERS)
def test_a_state_is_its_layouts_number_then_its_fields_and_round_trips(name):
    obj = MAKERS[name]()
    assert type(obj).__name__ == name
    state = obj.__getstate__()
    assert type(state[0]) is int and state[0] == 1
    assert_round_trip(obj)
    # the same fields without the number: the state every build wrote before layouts were numbered
    assert same(public_values(unpickled(obj, state[1:])), public_values(obj))


@pytest.mark.parametrize("name", MAKERS)
def test_another_layouts_number_or_none_is_refused_by_name(name):
    obj = MAKERS[name]()
    state = obj.__getstate__()
    with pytest.raises(ValueError, match=rf"^{name}: the unpickled state is in layout 99, written by another build; "
                                         rf"this build reads layout 1 \({len(state)} entries\)"):
        unpickled(obj, (99,) + state[1:])
    with pytest.raises(ValueError, match=rf"^{name}: .*in layout 1 but has {len(state) + 1} entries, not "
                                         rf"{len(state)} \(damaged\)"):
        unpickled(obj, state + (0,))
    with pytest.raises(ValueError, match=rf"^{name}: the unpickled state has {len(state)} entries and no layout "
                                         "number, a layout no build wrote"):
        unpickled(obj, ("1",) + state[1:])


@pytest.mark.parametrize("name", MAKERS)
def test_a_later_layout_with_an_unnumbered_states_entries_is_read_by_its_number(name):
    """A later build's layout 2 that happens to have as many entries as a state written
    before layouts were numbered (here: this build's fields' count). Old: the entries were
    matched first, and the state read by position as the unnumbered one."""
    obj = MAKERS[name]()
    state = obj.__getstate__()
    later = (2,) + state[2:]
    assert len(later) == len(state) - 1  # an unnumbered state of this build's fields has as many
    with pytest.raises(ValueError, match=rf"^{name}: the unpickled state is in layout 2, written by another build; "):
        unpickled(obj, later)


@pytest.mark.parametrize("name", ["TaskResult", "TaskTrajectory"])
def test_an_unnumbered_task_state_of_the_kind_1_is_not_taken_for_layout_1(name):
    """Their first field, the kind, is an int: 1 (directions) is layout 1's number too; the
    entries tell them apart."""
    obj = MAKERS[name]()
    state = obj.__getstate__()
    assert state[1] == 0  # a tip task
    directions = unpickled(obj, (1,) + state[2:])
    assert same(directions.__getstate__(), (1, 1) + state[2:])  # layout 1, the kind 1, the rest as it was


@pytest.mark.parametrize("make", [simulation, moving_base_simulation, partial_simulation])
def test_simulation_results_round_trip_every_field(make):
    r = make()
    back = assert_round_trip(r)
    assert repr(back) == repr(r)
    if make is moving_base_simulation:
        assert r.body_position.shape == (len(r), 3) and np.isfinite(r.body_orientation).all()
    else:
        assert r.body_position is None and r.body_angular_velocity is None


# ----- the states of the builds before layouts were numbered ------------------------------


def masks(sets):
    """Per segment the taut cables' bits (cable j + 1: bit j), as the engine holds a taut set."""
    return [sum(1 << (c - 1) for c in cables) for cables in sets]


def engine_rows(r, rows):
    """The 18 entries the builds from 32121ae to 1f147c4 pickled, in their binding's order (t, q,
    v, T, delta, taut, events, stats, outputs, n_segments, partial, body_wrench, body_position,
    body_orientation, body_velocity, body_angular_velocity, motor_T, vdot), made from what r shows:
    the engine's column-major matrices of `rows` rows (NaN, and taut -1, past the outputs
    reached, as the engine allocates them), T, delta and motor_T (rows, 3 n_segments) with column
    3 segment + cable, a fixed base's pose arrays (0, 3) and (0, 4)."""
    n, S = len(r), r.T.shape[2]

    def padded(a, fill=np.nan):
        out = np.full((rows,) + a.shape[1:], fill, dtype=a.dtype)
        out[:n] = a
        return np.asfortranarray(out)

    def cables(a):
        return padded(np.ascontiguousarray(a.transpose(0, 2, 1)).reshape(n, 3 * S))

    def posed(a, cols):
        return np.zeros((0, cols)) if a is None else padded(a)

    taut = np.array([masks(sets) if sets is not None else [-1] * S for sets in r.taut], dtype=np.int32)
    events = [(e["t"], e["segment"] - 1, masks([e["from"]])[0], masks([e["to"]])[0], e["reason"]) for e in r.events]
    t = np.r_[r.t, r.t[-1] + np.arange(1.0, rows - n + 1)]
    return (t, padded(r.q), padded(r.v), cables(r.T), cables(r.delta), padded(taut.reshape(n, S), -1), events,
            tuple(r.stats[k] for k in STATS), n, S, r.partial, padded(r.body_wrench), posed(r.body_position, 3),
            posed(r.body_orientation, 4), posed(r.body_velocity, 3), posed(r.body_angular_velocity, 3),
            cables(r.motor_tensions), padded(r.vdot))


@pytest.mark.parametrize("make, extra_rows", [(simulation, 0), (moving_base_simulation, 0), (partial_simulation, None)])
def test_the_unnumbered_18_entries_before_1f147c4_load_as_this_builds_result(make, extra_rows):
    r = make()
    rows = 11 if extra_rows is None else len(r) + extra_rows  # a partial run: the rows of all 11 outputs asked
    assert rows >= len(r) and (extra_rows is not None or rows > len(r))
    old = engine_rows(r, rows)
    assert len(old) == 18 and old[3].ndim == 2
    back = unpickled(r, old)
    assert same(public_values(back), public_values(r))
    assert len(back) == len(r) and back.T.shape == (len(r), 3, 2) and repr(back) == repr(r)


def test_the_unnumbered_18_entries_are_refused_where_the_conversion_would_not_be_exact():
    r = simulation()
    old = engine_rows(r, len(r))
    short = old[:3] + (old[3][:-1],) + old[4:]  # T with fewer rows than the outputs
    with pytest.raises(ValueError, match=r"^SimulationResult: .*18 entries, no layout number and a 2-D T .*but T has "
                                         r"shape \(10, 6\), not \(>= 11, 6\)"):
        unpickled(r, short)
    narrow = old[:16] + (old[16][:, :4],) + old[17:]  # motor tensions of fewer cables than 3 n_segments
    with pytest.raises(ValueError, match=r"but motor_T has shape \(11, 4\), not \(>= 11, 6\)"):
        unpickled(r, narrow)
    flat_pose = old[:12] + (np.zeros((0, 4)),) + old[13:]  # a fixed base's pose array of the wrong width
    with pytest.raises(ValueError, match=r"but body_position has shape \(0, 4\), not \(>= 11, 3\)"):
        unpickled(r, flat_pose)


def test_the_earlier_simulation_result_layouts_are_refused_with_what_they_lack():
    """The states of 3d52283 (11 entries), 4df4b1a (12: the motor tensions after them) and
    b642476 (16: the body's arrays after the 11), made from a result in those orders."""
    r = simulation()
    old = engine_rows(r, len(r))
    first = old[:11]
    for state, lacks in [(first, "the motor tensions, the body's arrays and vdot were stored"),
                         (first + (old[16],), "the body's arrays and vdot were stored"),
                         (first + old[11:16], "the motor tensions and vdot were stored")]:
        with pytest.raises(ValueError) as err:
            unpickled(r, state)
        assert str(err.value) == (f"SimulationResult: the unpickled state has {len(state)} entries and no layout "
                                  f"number: written by a build before {lacks}; re-run the simulation")


def test_the_earlier_static_layouts_are_refused_with_what_they_lack():
    """StaticResult: 13 entries (3d52283), 14 with the motor tensions (4df4b1a) or the body
    wrench (b642476) after them; StaticTrajectory: 8, 9 with either."""
    result, trajectory = MAKERS["StaticResult"](), MAKERS["StaticTrajectory"]()
    fields, steps = result.__getstate__()[1:], trajectory.__getstate__()[1:]
    for obj, state, lacks in [(result, fields[:13], "the motor tensions and the body wrench were stored"),
                              (result, fields[:13] + fields[14:], "both the motor tensions and the body wrench"),
                              (result, fields[:14], "both the motor tensions and the body wrench"),
                              (trajectory, steps[:8], "the motor tensions and the body wrenches were stored"),
                              (trajectory, steps[:8] + steps[9:], "both the motor tensions and the body wrenches"),
                              (trajectory, steps[:9], "both the motor tensions and the body wrenches")]:
        name = type(obj).__name__
        with pytest.raises(ValueError, match=rf"^{name}: the unpickled state has {len(state)} entries and no layout "
                                             rf"number: written by a build before {lacks}.*; solve "):
            unpickled(obj, state)
