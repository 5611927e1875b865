"""Helpers shared by the tests (importable as ``helpers``; pytest puts tests/ on the path)."""

import io
import os
import subprocess
from contextlib import redirect_stderr, redirect_stdout

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = os.path.join(ROOT, "examples")


def central_difference(f, x, h=1e-6):
    """d f / d x, columns per component of x."""
    cols = []
    for a in range(len(x)):
        e = np.zeros_like(x)
        e[a] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def wrap_angles(tail, q):
    """(n_links, 3) psi_{i,j}, the bend of cable j through the hole of disk i (docs/model.md
    section 10), from the hole positions of tail.kinematics."""
    holes = tail.kinematics(q)["holes"]  # (n + 1, 3, 3)
    u = holes[:-1] - holes[1:]  # chord i + 1 (rows 0..n-1), towards the motor
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    below = np.concatenate([np.broadcast_to([0.0, 0.0, -1.0], (1, 3, 3)), u[:-1]])  # at disk 0 the lead to the motor
    # the angle between the chords on either side of each hole (atan2: exact near 0, where arccos is not)
    return np.arctan2(np.linalg.norm(np.cross(below, u), axis=-1), np.sum(below * u, axis=-1))


def capstan_motor_tensions(tail, q, v, T):
    """(3, n_segments) N: the tie-off tensions T through every hole to the motor,
    T exp(s mu sum psi) with s = -tanh(rate / v_eps), the rates J(q) v, the wrap angles from
    the holes (an implementation of docs/model.md section 10 apart from the engine's)."""
    p = tail.params
    psi = wrap_angles(tail, q)
    rate = (tail.cable_jacobian(q) @ v).reshape(tail.n_segments, 3).T
    s = -np.tanh(rate / p.v_eps)
    out = np.empty_like(T)
    for k, end in enumerate(p.tie_off):
        out[:, k] = T[:, k] * np.exp(s[:, k] * p.mu_cable * psi[:end].sum(axis=0))
    return out


def run_main(main, *args, cwd=None):
    """A console script's ``main(argv)`` run in this process, its output captured: a
    CompletedProcess like ``subprocess.run`` gives (argparse's exits become return codes)."""
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with redirect_stdout(out), redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def sweep_q(steps=501, amplitude_deg=15.0, t_end=0.5):
    """The reference sweep of docs/model.md section 7: phi = 0, theta_i = A cos(pi t / T)."""
    t = np.linspace(0.0, t_end, steps)
    q = np.zeros((steps, 12))
    q[:, 6:] = (np.radians(amplitude_deg) * np.cos(np.pi * t / t_end))[:, None]
    return t, q


def csv_rows(path):
    """The rows of a usrt CSV file as dicts, its leading # lines (run id, units) skipped."""
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def csv_comments(path):
    """The # lines of a usrt CSV file, without the #."""
    with open(path, newline="") as f:
        return [line[1:].strip() for line in f if line.startswith("#")]


def realtime_priority():
    """SCHED_FIFO priority 1 for the tests' real-time CAN runs where this process may have
    it, else None: a real-time run is meant to run so, and the suite shares its machine."""
    from usrt.control.scheduling import check_realtime
    from usrt.errors import InputError

    try:
        check_realtime(1)
        return 1
    except InputError:
        return None


RT_PRIORITY = realtime_priority()
RT_ARGS = ["--rt-priority", str(RT_PRIORITY)] if RT_PRIORITY is not None else []


def assert_cables_hold(tail, q_des, res, tol=1e-6):
    """At every output of a run along q_des (outputs at its samples): each taut cable at its
    prescribed displacement and pulling, each slack one paid out (not stretched) and without
    tension; displacements from the kinematics of the run's shapes."""
    S = tail.n_segments
    des = np.array([tail.cable_displacements(x) for x in q_des])
    act = np.array([tail.cable_displacements(x) for x in res.q])
    taut = np.array([[[j + 1 in sets[k] for k in range(S)] for j in range(3)] for sets in res.taut])
    assert np.abs(act - des)[taut].max() < tol
    assert (act - des)[~taut].max() < tol
    assert res.T[taut].min() > -tol and np.abs(res.T[~taut]).max() == 0.0
