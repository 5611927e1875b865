"""The BLAS libraries' threads around usrt's loops of small solves (usrt.blas_threads): one
inside them, as threadpoolctl reads the loaded libraries themselves -- in the spring design,
the body-moment plan, each fanned-out run (here and on a Dask worker) and the CLIs -- unless
the user chose: a BLAS variable in the environment, or a count given (``--blas-threads``)."""

import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import usrt
import usrt.control.moment_plan
import usrt.springs
from usrt import blas_threads
from usrt.blas_threads import USER_VARIABLES, small_solves
from usrt.errors import InputError
from usrt.fan_out import run_all
from usrt.springs_cli import main as springs_main

OUTSIDE = 2  # the threads outside: OpenBLAS's default on a 2-core machine, set here whatever the machine


def blas_counts():
    """The thread count of every BLAS library loaded (NumPy's and SciPy's OpenBLAS here)."""
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})


@pytest.fixture
def no_user_setting(monkeypatch):
    """No BLAS variable in the environment (the suite's conftest sets one), OUTSIDE threads
    around the test, as a user's process without a setting has them on this machine."""
    for name in USER_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    import scipy.linalg  # noqa: F401  (its BLAS loaded, so that the limit below holds it too)

    with threadpool_limits(OUTSIDE, user_api="blas"):
        assert blas_counts() == [OUTSIDE]
        yield


def test_inside_small_solves_every_blas_library_runs_on_one_thread(no_user_setting):
    with small_solves():
        assert blas_counts() == [1]
    assert blas_counts() == [OUTSIDE]  # restored on the way out


def recorded(monkeypatch, owner, name):
    """Replace ``owner.name`` by a call that records the BLAS threads it runs with, then calls it."""
    seen = []
    real = getattr(owner, name)

    def recording(*args, **kw):
        seen.append(blas_counts())
        return real(*args, **kw)
    monkeypatch.setattr(owner, name, recording)
    return seen


def test_the_spring_design_the_moment_plan_and_the_runs_are_limited(no_user_setting, monkeypatch):
    seen = recorded(monkeypatch, usrt.springs, "_minimise")
    usrt.springs.design(usrt.Parameters(), "vertical")
    assert seen and all(s == [1] for s in seen), seen

    fitted = []
    monkeypatch.setattr(usrt.control.moment_plan, "_fitted", lambda *args: fitted.append(blas_counts()))
    t = np.arange(0.0, 0.2, 0.004)
    usrt.control.moment_plan.plan_moment(usrt.Tail(), t, np.ones((len(t), 3)))
    assert fitted == [[1]]

    outcomes = list(run_all(lambda task: blas_counts(), [(0, None), (1, None)], workers=0))
    assert [o.value for o in outcomes] == [[1], [1]] and not any(o.error for o in outcomes)
    assert blas_counts() == [OUTSIDE]


@pytest.mark.parametrize("variable", ["OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"])
def test_a_users_environment_setting_is_kept(no_user_setting, monkeypatch, variable):
    # the user's variable, as the library read it when it loaded (OUTSIDE threads)
    monkeypatch.setenv(variable, str(OUTSIDE))
    with small_solves():
        assert blas_counts() == [OUTSIDE]
    seen = recorded(monkeypatch, usrt.springs, "_minimise")
    usrt.springs.design(usrt.Parameters(), "vertical")
    assert seen and all(s == [OUTSIDE] for s in seen), seen


def test_a_count_given_is_used_and_kept_by_the_loops_inside(no_user_setting, monkeypatch):
    with small_solves(3):
        assert blas_counts() == [3]
        with small_solves():  # a loop inside the command: the user's count, not one
            assert blas_counts() == [3]
        outcomes = list(run_all(lambda task: blas_counts(), [(0, None)], workers=0))
        assert outcomes[0].value == [3]
    assert blas_counts() == [OUTSIDE]
    assert list(run_all(lambda task: blas_counts(), [(0, None)], workers=0, blas_threads=2))[0].value == [2]
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match=f"threads {bad!r}: expected a whole number"):
            with small_solves(bad):
                pass
    with pytest.raises(InputError, match="blas_threads 0"):
        list(run_all(lambda task: None, [(0, None)], workers=0, blas_threads=0))


def test_blocks_overlapping_in_two_threads_restore_in_any_order(no_user_setting, monkeypatch):
    """A (this thread) enters, B (another) enters, A leaves while B is still inside, B
    leaves. Old: each block restored what it found on entry: A's exit put the process
    back to OUTSIDE under B (B ran unlimited), and B's restored A's one. Now only the last
    exit restores, the setting from before the first. (The end is read from the calls:
    this OpenBLAS ignores a count raised from any thread but the main one.)"""
    import threadpoolctl

    calls, real = [], threadpoolctl.threadpool_limits

    def recording(limits=None, user_api=None):
        calls.append((threading.current_thread().name, limits))
        limiter = real(limits=limits, user_api=user_api)
        restore = limiter.restore_original_limits

        def restoring():
            calls.append((threading.current_thread().name, "restore", limiter._original_info[0]["num_threads"]))
            restore()
        limiter.restore_original_limits = restoring
        return limiter
    monkeypatch.setattr(threadpoolctl, "threadpool_limits", recording)

    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()
    seen, errors = {}, []

    def b():
        try:
            a_in.wait(10)
            with small_solves():
                seen["B inside"] = blas_counts()
                b_in.set()
                a_out.wait(10)
                seen["B inside, A gone"] = blas_counts()
        except BaseException as e:  # shown by the test
            errors.append(e)
            b_in.set()

    thread = threading.Thread(target=b, name="B")
    thread.start()
    threading.current_thread().name, main_name = "A", threading.current_thread().name
    try:
        with small_solves():
            seen["A inside"] = blas_counts()
            a_in.set()
            b_in.wait(10)
        a_out.set()
        thread.join(20)
    finally:
        threading.current_thread().name = main_name
    assert not errors and not thread.is_alive()
    assert seen == {"A inside": [1], "B inside": [1], "B inside, A gone": [1]}
    assert calls == [("A", 1), ("B", "restore", OUTSIDE)]  # the first limits, the last restores what was before


def test_the_cli_option(no_user_setting, monkeypatch, capsys):
    seen = recorded(monkeypatch, usrt.springs, "_minimise")
    assert springs_main(["--method", "vertical", "--constrained", "--json"]) == 0
    assert seen and all(s == [1] for s in seen), seen
    seen.clear()
    assert springs_main(["--method", "vertical", "--constrained", "--json", "--blas-threads", "2"]) == 0
    assert seen and all(s == [2] for s in seen), seen
    assert blas_counts() == [OUTSIDE]
    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        springs_main(["--blas-threads", "0"])
    assert stop.value.code == 2
    assert "argument --blas-threads: '0': expected a whole number of threads >= 1" in capsys.readouterr().err


def test_on_dask_workers_a_run_has_one_thread_or_the_count_given(dask_scheduler):
    def counts(task):  # (a local function: Dask sends it by value)
        from threadpoolctl import threadpool_info

        return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})

    tasks = [(i, None) for i in range(4)]
    assert {tuple(o.value) for o in run_all(counts, tasks, scheduler=dask_scheduler)} == {(1,)}
    assert {tuple(o.value) for o in run_all(counts, tasks, scheduler=dask_scheduler, blas_threads=2)} == {(2,)}


def test_user_setting_reads_the_variables_in_order():
    assert blas_threads.user_setting({}) is None
    assert blas_threads.user_setting({"OMP_NUM_THREADS": " "}) is None
    assert blas_threads.user_setting({"OMP_NUM_THREADS": "4", "OPENBLAS_NUM_THREADS": "2"}) == ("OPENBLAS_NUM_THREADS", "2")
