"""Benchmarks of the engine (`make bench`). Reports medians, and ratios against
baselines measured in the same run:

* engine timings from the C++ harness (no Python in the way): joint equations, mass
  matrix, one warm-started static solve, the 501-step reference sweep;
* the same sweep through the Python API;
* the pure NumPy/SciPy statics of benchmarks/numpy_statics.py (scipy.optimize.root,
  warm-started, pairs given) on the same steps: the code a user would otherwise write;
* ``usrt-springs --method all`` wall time including start-up, against the start-up of a
  bare ``python -c "import numpy, scipy.optimize"``;
* the dynamic model on IDA: 1 s passive from a bent rest state and the 0.5 s reference
  sweep at rtol 1e-6, against scipy.integrate.solve_ivp (Radau) on the same passive model
  (usrt's mass matrix, bias and loads) at the same tolerance; the sweep per simulated
  second over the passive run's, from pairs of the two run back to back on CPU time;
* the same passive second against MuJoCo (the project's MJCF export with the exact passive
  callback, RK4) at equal accuracy: each at the coarsest setting (IDA's rtol, MuJoCo's
  time step) whose largest joint-angle error against IDA at rtol 1e-10 is within 1e-4 rad.
* the body wrench (C++ harness): its cost in statics against a warm static solve, and at
  the dynamic outputs against the sweep's run; and the sweep on a trotting base against the
  same sweep on the fixed base;
* cable friction (benchmarks/cable_friction.py): static and dynamic runs with mu_cable =
  0.15 against the frictionless ones on the same motions.
"""

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

import usrt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from numpy_statics import NumpyTail  # noqa: E402


def sweep_commands(tail, steps=501):
    t = np.linspace(0.0, 0.5, steps)
    q = np.zeros((steps, tail.nq))
    q[:, tail.n_links:] = (np.radians(15.0) * np.cos(np.pi * t / 0.5))[:, None]
    return np.array([tail.cable_displacements(x) for x in q])


def coarsest(settings, error, limit):
    """The first of `settings` (coarsest first) whose error(setting) <= limit, and its error."""
    for x in settings:
        e = error(x)
        if e <= limit:
            return x, e
    raise RuntimeError(f"none of {settings} reaches {limit}")


def mujoco_passive(tail, q0, t_out, exact=True):
    """A runner of the passive release in MuJoCo (RK4; the exact passive callback, or the
    native approximation of the loads): run(timestep) returns q at t_out, (outputs, nq)."""
    from usrt.export.free_motion import FreeMotion

    motion = FreeMotion(tail.params, exact=exact)
    return lambda timestep: motion.run(q0, np.zeros(tail.nq), t_out, timestep)


def cpu_time(f):
    t0 = time.process_time()
    f()
    return time.process_time() - t0


def median_time(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", help="path of the bench_engine binary (C++ timings)")
    ap.add_argument("--baseline-steps", type=int, default=40, help="sweep steps the NumPy baseline solves")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    report = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"}
    if args.engine:
        out = subprocess.run([args.engine], check=True, capture_output=True, text=True).stdout
        report["engine"] = json.loads(out)

    tail = usrt.Tail()
    seq = sweep_commands(tail)
    sol = tail.static_trajectory(seq)
    assert sol.failed_steps == 0
    sweep_s = median_time(lambda: tail.static_trajectory(seq), 21)
    report["python_sweep_501_steps_ms"] = sweep_s * 1e3
    report["python_sweep_per_step_us"] = sweep_s / len(seq) * 1e6

    ref = NumpyTail(tail.params)
    steps = range(1, 1 + args.baseline_steps)

    def baseline():
        q, T = sol.q[0], sol.T[0]
        for s in steps:
            q, T, ok, _ = ref.solve_fixed(seq[s], sol.taut[s], q, T)
            assert ok
        return q

    base_s = median_time(baseline, 3) / len(steps)
    q_ref = baseline()
    report["numpy_scipy_per_step_us"] = base_s * 1e6
    report["numpy_scipy_max_q_difference_rad"] = float(np.abs(q_ref - sol.q[steps[-1]]).max())
    report["speedup_python_api_vs_numpy_scipy"] = base_s / (sweep_s / len(seq))
    if args.engine:
        report["speedup_engine_warm_solve_vs_numpy_scipy"] = base_s / (report["engine"]["warm_static_solve_us_median"] * 1e-6)

    exe = os.path.join(os.path.dirname(sys.executable), "usrt-springs")
    springs_s = median_time(lambda: subprocess.run([exe, "--method", "all"], check=True, capture_output=True), 5)
    startup_s = median_time(lambda: subprocess.run([sys.executable, "-c", "import numpy, scipy.optimize"],
                                                   check=True), 5)
    report["usrt_springs_all_s"] = springs_s
    report["python_numpy_scipy_startup_s"] = startup_s

    from scipy.integrate import solve_ivp

    q0 = np.r_[np.full(tail.n_links, 0.25), np.full(tail.n_links, -0.1)]
    v0 = np.zeros(tail.nq)
    t_out = np.linspace(0.0, 1.0, 101)
    passive = tail.simulate_passive(q0, v0, 1.0, t_out)
    report["ida_passive_1s_ms"] = median_time(lambda: tail.simulate_passive(q0, v0, 1.0, t_out), 11) * 1e3
    report["ida_passive_stats"] = passive.stats
    nq = tail.nq

    def rhs(_, x):
        q, v = x[:nq], x[nq:]
        f = tail.gravity_forces(q) + tail.spring_forces(q) + tail.damping_forces(q, v)
        return np.r_[v, np.linalg.solve(tail.mass_matrix(q), f - tail.bias_forces(q, v))]

    radau = {}

    def run_radau():
        radau["sol"] = solve_ivp(rhs, (0.0, 1.0), np.r_[q0, v0], method="Radau", t_eval=t_out, rtol=1e-6, atol=1e-8)

    report["radau_passive_1s_ms"] = median_time(run_radau, 3) * 1e3
    report["radau_passive_stats"] = {"rhs_evals": int(radau["sol"].nfev), "jacobian_evals": int(radau["sol"].njev)}
    report["ida_vs_radau_max_q_difference_rad"] = float(np.abs(passive.q - radau["sol"].y[:nq].T).max())
    report["speedup_ida_vs_radau"] = report["radau_passive_1s_ms"] / report["ida_passive_1s_ms"]

    # MuJoCo at equal accuracy: the coarsest IDA rtol and MuJoCo step within 1e-4 rad
    exact = tail.simulate_passive(q0, v0, 1.0, t_out, options=usrt.SimulationOptions(rtol=1e-10, atol=1e-12)).q
    accuracy = 1e-4

    def ida_at(rtol):
        return tail.simulate_passive(q0, v0, 1.0, t_out, options=usrt.SimulationOptions(rtol=rtol, atol=1e-2 * rtol))

    rtol, ida_error = coarsest([1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6],
                               lambda r: float(np.abs(ida_at(r).q - exact).max()), accuracy)
    import mujoco

    mj = mujoco_passive(tail, q0, t_out)
    mujoco.set_mju_user_warning(lambda message: None)  # the coarser steps blow up (RK4's stability), as tried
    try:
        step, mj_error = coarsest([2e-3, 1e-3, 6.25e-4, 5e-4, 2.5e-4],
                                  lambda h: float(np.nan_to_num(np.abs(mj(h) - exact), nan=np.inf).max()), accuracy)
    finally:
        mujoco.set_mju_user_warning(None)
    report["equal_accuracy_rad"] = accuracy
    report["ida_equal_accuracy"] = {"rtol": rtol, "error_rad": ida_error,
                                    "ms": median_time(lambda: ida_at(rtol), 11) * 1e3}
    report["mujoco_rk4_equal_accuracy"] = {"timestep_s": step, "error_rad": mj_error,
                                           "ms": median_time(lambda: mj(step), 3) * 1e3,
                                           "native_loads_ms": median_time(lambda: mujoco_passive(tail, q0, t_out,
                                                                                                exact=False)(step),
                                                                          3) * 1e3}
    report["speedup_ida_vs_mujoco_rk4"] = report["mujoco_rk4_equal_accuracy"]["ms"] / report["ida_equal_accuracy"]["ms"]

    ts = np.linspace(0.0, 0.5, 501)
    qs = np.zeros((501, nq))
    qs[:, tail.n_links:] = (np.radians(15.0) * np.cos(np.pi * ts / 0.5))[:, None]
    traj = usrt.Trajectory(ts, q_des=qs)
    sweep = tail.simulate(traj, ts)
    report["ida_sweep_ms"] = median_time(lambda: tail.simulate(traj, ts), 11) * 1e3
    report["ida_sweep_stats"] = sweep.stats
    # per simulated second: the cable-constrained sweep (0.5 s) over the passive run (1 s), in
    # pairs run back to back on CPU time (both one thread): a neighbour's load moves both alike
    ratios = []
    for _ in range(11):
        passive_s = cpu_time(lambda: tail.simulate_passive(q0, v0, 1.0, t_out))
        ratios.append((cpu_time(lambda: tail.simulate(traj, ts)) / 0.5) / passive_s)
    report["sweep_over_passive_per_simulated_second"] = statistics.median(ratios)
    report["sweep_over_passive_range"] = [min(ratios), max(ratios)]

    from cable_friction import measure as friction_costs, print_report as print_friction

    report["cable_friction"] = friction_costs()

    if args.json:
        print(json.dumps(report, indent=2))
        return
    e = report.get("engine")
    print(f"machine: {report['machine']}")
    if e:
        print(f"joint equations        {e['joint_equations_us']:8.3f} us   (target <= 2)")
        print(f"mass matrix            {e['mass_matrix_us']:8.3f} us   (target <= 2)")
        print(f"warm static solve      {e['warm_static_solve_us_median']:8.3f} us   median, p90 "
              f"{e['warm_static_solve_us_p90']:.3f} (target <= 25)")
        print(f"sweep, 501 steps       {e['sweep_501_steps_ms']:8.3f} ms   C++ (target <= 15), "
              f"{e['sweep_mean_newton_iterations']:.2f} Newton iterations a step")
        ratio = e["warm_task_step_us"] / e["warm_static_solve_us_median"]
        print(f"warm task step (tip)   {e['warm_task_step_us']:8.3f} us   a step of the tip circle, "
              f"{ratio:.1f} x the warm static solve (target <= 2 x)")
        print(f"tip circle, 501 steps  {e['tip_circle_501_steps_ms']:8.3f} ms   C++ (target <= 30), of which the "
              f"first (cold) step {e['tip_circle_first_step_ms']:.3f} ms; {e['tip_circle_mean_iterations']:.2f} "
              f"iterations a step, {e['tip_circle_failed_steps']} failed")
        statics = e["static_body_wrench_us"] / e["warm_static_solve_us_median"]
        extra = e["output_pass_us"] - e["output_pass_before_us"]
        dynamics = extra * e["dynamic_sweep_outputs"] / (e["dynamic_sweep_ms"] * 1e3)
        print(f"body wrench, statics   {e['static_body_wrench_us']:8.4f} us   {100 * statics:.2f} % of a warm static solve "
              "(goal < 10 %)")
        print(f"body wrench, dynamics  {extra:8.3f} us   added per output ({e['output_pass_us']:.3f} against "
              f"{e['output_pass_before_us']:.3f} us without it); over {e['dynamic_sweep_outputs']} outputs "
              f"{100 * dynamics:.1f} % of the {e['dynamic_sweep_ms']:.2f} ms dynamic sweep (goal < 5 %)")
        print(f"friction, one residual {e['static_forces_friction_us']:8.3f} us   the static rows at mu_cable 0.15, "
              f"{e['static_forces_friction_us'] / e['static_forces_us']:.2f} x the frictionless "
              f"{e['static_forces_us']:.3f} us; the joint equations {e['joint_equations_friction_us']:.3f} us, "
              f"{e['joint_equations_friction_us'] / e['joint_equations_us']:.2f} x")
        ratio = e["trot_ratio_median"]
        per_step = ratio * e["dynamic_sweep_steps"] / e["trot_sweep_steps"]
        print(f"moving base            {e['trot_sweep_ms']:8.3f} ms   the sweep on a trotting base (1 cm, 3 deg at 2 Hz, "
              f"sampled at 1 kHz), CPU time: {ratio:.2f} x the fixed base's {e['dynamic_sweep_ms']:.3f} ms (the median "
              f"of 15 pairs' ratios; goal <= 1.3 x); {e['trot_sweep_steps']} steps against "
              f"{e['dynamic_sweep_steps']}, {per_step:.2f} x per step")
    print(f"sweep, 501 steps       {report['python_sweep_501_steps_ms']:8.3f} ms   through usrt.Tail.static_trajectory")
    print(f"NumPy/SciPy baseline   {report['numpy_scipy_per_step_us'] / 1e3:8.3f} ms   a step "
          f"(agrees to {report['numpy_scipy_max_q_difference_rad']:.1e} rad)")
    print(f"ratio                  {report['speedup_python_api_vs_numpy_scipy']:8.0f} x    usrt (Python API) over NumPy/SciPy")
    if e:
        print(f"ratio                  {report['speedup_engine_warm_solve_vs_numpy_scipy']:8.0f} x    "
              "engine warm solve over NumPy/SciPy (goal >= 5000)")
        print(f"ratio                  {report['python_sweep_501_steps_ms'] / e['sweep_501_steps_ms']:8.2f} x    "
              "static_trajectory through Python over the C++ loop (goal <= 1.2)")
    print(f"usrt-springs all       {springs_s:8.3f} s    wall, start-up included (target <= 1); "
          f"bare numpy+scipy start-up {startup_s:.3f} s ({springs_s / startup_s:.2f} x)")
    ps, ss = report["ida_passive_stats"], report["ida_sweep_stats"]
    print(f"dynamic, passive 1 s   {report['ida_passive_1s_ms']:8.3f} ms   IDA rtol 1e-6 (target <= 5): {ps['steps']} steps, "
          f"{ps['residual_evals']} residuals, {ps['jacobian_evals']} Jacobians ({ps['matrix_setups']} Newton matrices)")
    print(f"  solve_ivp Radau      {report['radau_passive_1s_ms']:8.3f} ms   same model and tolerance: "
          f"{report['radau_passive_stats']['rhs_evals']} rhs, {report['radau_passive_stats']['jacobian_evals']} "
          f"Jacobians; IDA {report['speedup_ida_vs_radau']:.0f} x faster, agree to "
          f"{report['ida_vs_radau_max_q_difference_rad']:.1e} rad")
    print(f"dynamic, sweep 0.5 s   {report['ida_sweep_ms']:8.3f} ms   IDA rtol 1e-6 (target <= 10): {ss['steps']} steps, "
          f"{ss['residual_evals']} residuals, {ss['jacobian_evals']} Jacobians ({ss['matrix_setups']} Newton matrices), "
          f"{ss['events']} switches")
    lo, hi = report["sweep_over_passive_range"]
    print(f"ratio                  {report['sweep_over_passive_per_simulated_second']:8.2f} x    the sweep per simulated "
          f"second over the passive run's, CPU time, median of 11 pairs ({lo:.1f}-{hi:.1f}; goal <= 3)")
    ia, ma = report["ida_equal_accuracy"], report["mujoco_rk4_equal_accuracy"]
    print(f"passive 1 s, 1e-4 rad  {ia['ms']:8.3f} ms   IDA at rtol {ia['rtol']:.0e} ({ia['error_rad']:.1e} rad); "
          f"MuJoCo RK4 at {ma['timestep_s'] * 1e3:g} ms with the exact passive callback {ma['ms']:.1f} ms "
          f"({ma['error_rad']:.1e} rad): IDA {report['speedup_ida_vs_mujoco_rk4']:.0f} x faster (goal >= 20); "
          f"MuJoCo's own stepping at that step (native loads, no callback) {ma['native_loads_ms']:.1f} ms")
    print_friction(report["cable_friction"])


if __name__ == "__main__":
    main()
