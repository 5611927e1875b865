"""The Python contract: parameters, shapes, dtypes, and errors that name the argument."""

import threading
import time

import numpy as np
import pytest

import usrt
from helpers import sweep_q


def test_parameter_defaults_are_the_spec():
    p = usrt.Parameters()
    assert p.n_links == 6 and p.n_segments == 2
    assert (p.l_j2j, p.l_h2h0, p.l_j2d, p.l_j2c, p.l_d2j0, p.r_hl) == (0.080, 0.080, 0.075, 0.072, 0.005, 0.0325)
    np.testing.assert_array_equal(p.mass, [0.075] * 6)
    np.testing.assert_array_equal(p.inertia[2], [43.021e-6, 44.337e-6, 28.548e-6])
    np.testing.assert_array_equal(p.k_ex, [700.8, 527.7, 342.4, 279.6, 115.1, 0.0])
    E, G, I_w, n, r = 210e9, 80e9, 2.13e-12, 2.7, 8.06e-3
    np.testing.assert_allclose(p.k_cp, 2 * E * G * I_w / (np.pi * n * r * (E + 2 * G)), rtol=1e-15)
    assert abs(p.k_cp[0] - 2.829) < 5e-4
    np.testing.assert_array_equal(p.p1, [0.030, 0, 0.005])
    np.testing.assert_array_equal(p.p2, [0.020, 0, -0.010])
    assert (p.l_spg0, p.f_spg0, p.g) == (0.0381, 0.0, 9.81)
    assert p.beta_lim == pytest.approx(np.radians(35.0), abs=1e-15)
    assert (p.k0, p.c1, p.kp, p.kv) == (50.0, 5.0, 1e4, 200.0)
    np.testing.assert_array_equal(p.c_dmp, [0.1] * 6)
    assert p.tie_off == [3, 6]


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("mass", [0.075] * 5 + [-1.0], "mass[5]"),
        ("k_ex", [1.0] * 5, "k_ex: expected 6 values"),
        ("beta_lim", 1.7, "beta_lim"),
        ("r_hl", float("nan"), "r_hl"),
        ("inertia", np.ones((6, 2)), "inertia"),
        ("tie_off", [4, 2], "tie_off[1]"),
        ("p1", [0.0, 0.0], "p1"),
        ("l_j2j", "long", "l_j2j"),
        # booleans and strings are not numbers, even where NumPy would convert them
        ("g", True, "Parameters.g: expected real numbers, got True"),
        ("g", "9.81", "Parameters.g: expected real numbers, got '9.81'"),
        ("k_ex", [1, 2, 3, 4, 5, "6"], "Parameters.k_ex: expected real numbers"),
        ("k_ex", [1.0] * 5 + [True], "Parameters.k_ex: expected real numbers"),
        ("k_cp", np.ones(6, dtype=complex), "Parameters.k_cp: expected real numbers"),
        ("tie_off", [True, 6], "Parameters.tie_off: expected real numbers"),
    ],
)
def test_bad_parameter_is_refused_naming_the_field(field, value, words):
    p = usrt.Parameters()
    before = p.to_dict()
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("]", r"\]")):
        setattr(p, field, value)
    after = p.to_dict()
    for k in before:  # unchanged on failure
        np.testing.assert_array_equal(np.asarray(before[k]), np.asarray(after[k]))


def test_parameter_keywords_and_suggestions():
    p = usrt.Parameters(g=0.0, k_ex=[0.0] * 6)
    assert p.g == 0.0
    for bad in ({"g": True}, {"k_ex": [1, 2, 3, 4, 5, "6"]}):
        with pytest.raises(ValueError, match="expected real numbers"):
            usrt.Parameters(**bad)
    assert usrt.Parameters(k_ex=np.arange(6), g=np.float32(9.5)).g == 9.5  # integers and NumPy scalars are numbers
    with pytest.raises(ValueError, match="did you mean 'k_ex'"):
        usrt.Parameters(k_exx=[0.0] * 6)
    q = p.copy()
    q.g = 1.0
    assert p.g == 0.0


def test_more_links_and_other_tie_offs():
    n = 8
    p = usrt.Parameters(mass=[0.05] * n, inertia=[[3e-5, 3e-5, 2e-5]] * n, k_ex=[100.0] * n,
                        k_cp=[2.8] * n, c_dmp=[0.1] * n, tie_off=[4, 8])
    t = usrt.Tail(p)
    assert t.nq == 16 and t.n_segments == 2
    np.testing.assert_allclose(t.cable_displacements(np.zeros(16)), 0.0, atol=1e-16)
    assert t.cable_jacobian(np.zeros(16)).shape == (6, 16)
    assert t.mass_matrix(np.zeros(16)).shape == (16, 16)
    assert t.solve_unloaded().converged


def test_outputs_are_c_contiguous_float64(tail):
    q = np.linspace(-0.2, 0.2, 12)
    outs = [tail.cable_displacements(q), tail.cable_jacobian(q), tail.mass_matrix(q),
            tail.joint_equations(q, q, q, np.ones((3, 2))), tail.bias_forces(q, q),
            tail.cable_jacobian_dot_qdot(q, q), *tail.kinematics(q).values()]
    r = tail.solve_static(tail.cable_displacements(q))
    outs += [r.q, r.T, r.delta, r.stretch]
    for a in outs:
        assert a.dtype == np.float64 and a.flags["C_CONTIGUOUS"]
    assert tail.cable_displacements(q).shape == (3, 2)
    assert tail.cable_jacobian(q).shape == (6, 12)


def test_inputs_accept_sequences_and_non_contiguous_arrays(tail):
    q = np.zeros((12, 2))[:, 0]  # strided view
    np.testing.assert_array_equal(tail.cable_displacements(q), tail.cable_displacements([0.0] * 12))


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda t: t.cable_displacements(np.zeros(11)), r"q: expected shape \(12,\), got \(11,\)"),
        (lambda t: t.cable_jacobian(np.zeros((12, 1))), r"q: expected shape \(12,\)"),
        (lambda t: t.mass_matrix([0.0] * 11 + [np.nan]), "q: value at flat index 11 is not finite"),
        (lambda t: t.joint_equations(np.zeros(12), np.zeros(12), np.zeros(12), np.zeros(6)), r"T: expected shape \(3, 2\)"),
        (lambda t: t.joint_equations(np.zeros(12), np.full(12, np.inf), np.zeros(12), np.zeros((3, 2))), "qd:"),
        (lambda t: t.solve_static(np.zeros((2, 3))), r"delta_des: expected shape \(3, 2\)"),
        (lambda t: t.solve_static(np.zeros((3, 2)), q0=np.zeros(3)), "q0:"),
        (lambda t: t.solve_static(np.zeros((3, 2)), taut=((1, 2), (4, 5))), r"taut\[1\]: 4 is not a cable number"),
        (lambda t: t.solve_static(np.zeros((3, 2)), taut=[12, 23]), r"taut\[0\]: expected a tuple of cable numbers"),
        (lambda t: t.solve_static(np.zeros((3, 2)), taut=((1, 2),)), "taut: expected one tuple .* per segment"),
        (lambda t: t.solve_static(np.zeros((3, 2)), taut=((1, 1), (2, 3))), r"taut\[0\]: cable 1 given twice"),
        (lambda t: t.static_trajectory(np.zeros((5, 3))), r"delta_des_seq: expected shape \(steps, 3, 2\)"),
        (lambda t: t.kinematics("abc"), "q: expected real numbers, got 'abc'"),
        # NumPy would turn these into numbers: strings, complex values, booleans
        (lambda t: t.cable_displacements(["0"] * 12), "q: expected real numbers"),
        (lambda t: t.cable_displacements(np.zeros(12, dtype=complex)), "q: expected real numbers"),
        (lambda t: t.cable_displacements([True] + [0.0] * 11), "q: expected real numbers"),
        (lambda t: t.solve_static(np.zeros((3, 2), dtype=bool)), "delta_des: expected real numbers"),
    ],
)
def test_bad_arrays_raise_value_error_naming_the_argument(tail, call, words):
    with pytest.raises(ValueError, match=words):
        call(tail)


def test_static_options_validate():
    with pytest.raises(ValueError, match="tolerance"):
        usrt.StaticOptions(tolerance=-1.0)
    with pytest.raises(ValueError, match="slack_tolerance"):
        usrt.StaticOptions(slack_tolerance=float("nan"))


def test_long_solves_release_the_gil(tail):
    _, q = sweep_q()
    seq = np.array([tail.cable_displacements(x) for x in q])
    seq = np.concatenate([seq, seq[::-1]] * 10)  # ~10k steps, some 0.1 s
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())

    worker = threading.Thread(target=count)
    worker.start()
    t0 = time.perf_counter()
    tail.static_trajectory(seq)
    t1 = time.perf_counter()
    done.set()
    worker.join()
    during = [x for x in ticks if t0 < x < t1]
    # with the GIL held the counting thread would stall for the whole call
    assert len(during) > 1000
