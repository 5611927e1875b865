"""The cost of cable friction (docs/model.md section 10; issue 16's goals: a static solve within
1.3 x and a dynamic run within 1.5 x the frictionless cost), measured in one run against
mu_cable = 0 on the same motions: the 501-step reference sweep and examples/hysteresis.csv
(a bend and return, 1001 samples), statically with the commanded rates and dynamically
(IDA, rtol 1e-6). Run alone (`python benchmarks/cable_friction.py`) or from run.py."""

import os
import statistics
import time

import numpy as np

import usrt
from usrt.trajectory_file import read_trajectory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MU = 0.15


def _medians(fs, repeats):
    """Median CPU times of the callables fs, interleaved repeat by repeat: on a shared
    machine its load then weighs on each alike, and CPU time leaves out the waits."""
    times = [[] for _ in fs]
    for _ in range(repeats):
        for f, ts in zip(fs, times):
            t0 = time.process_time()
            f()
            ts.append(time.process_time() - t0)
    return [statistics.median(ts) for ts in times]


def motions(n_links):
    ts = np.linspace(0.0, 0.5, 501)
    qs = np.zeros((501, 2 * n_links))
    qs[:, n_links:] = (np.radians(15.0) * np.cos(np.pi * ts / 0.5))[:, None]
    h = read_trajectory(os.path.join(ROOT, "examples", "hysteresis.csv"), n_links, 2)
    return {"sweep": (ts, qs), "hysteresis": (h.t, h.q_des)}


def measure(repeats=21):
    """{motion: {static_ms, dynamic_ms, ..., ratios}} with and without friction."""
    out = {}
    for name, (t, q) in motions(6).items():
        row, static, dynamic = {}, [], []
        for label, mu in (("frictionless", 0.0), ("friction", MU)):
            tail = usrt.Tail(usrt.Parameters(mu_cable=mu))
            delta = np.array([tail.cable_displacements(x) for x in q])
            trajectory = usrt.Trajectory(t, q_des=q)
            rates = trajectory.cable_rates(tail, t)
            sol = tail.static_trajectory(delta, delta_rate_seq=rates)
            res = tail.simulate(trajectory, t)
            static.append(lambda tail=tail, delta=delta, rates=rates: tail.static_trajectory(delta, delta_rate_seq=rates))
            dynamic.append(lambda tail=tail, trajectory=trajectory: tail.simulate(trajectory, t))
            row[label] = {"static_newton_iterations": int(sol.iterations.sum()), "static_failed_steps": sol.failed_steps,
                          "dynamic_steps": res.stats["steps"], "dynamic_residuals": res.stats["residual_evals"],
                          "dynamic_events": res.stats["events"]}
        for label, s_time, d_time in zip(("frictionless", "friction"), _medians(static, repeats),
                                         _medians(dynamic, repeats)):
            row[label].update(static_ms=s_time * 1e3, dynamic_ms=d_time * 1e3)
        row["static_ratio"] = row["friction"]["static_ms"] / row["frictionless"]["static_ms"]
        row["dynamic_ratio"] = row["friction"]["dynamic_ms"] / row["frictionless"]["dynamic_ms"]
        out[name] = row
    return out


def print_report(report):
    for name, row in report.items():
        f0, f1 = row["frictionless"], row["friction"]
        print(f"friction, {name:10s}  static {f1['static_ms']:7.3f} ms vs {f0['static_ms']:7.3f} ms "
              f"({row['static_ratio']:.2f} x, target <= 1.3; Newton {f1['static_newton_iterations']} vs "
              f"{f0['static_newton_iterations']}), dynamic {f1['dynamic_ms']:7.3f} ms vs {f0['dynamic_ms']:7.3f} ms "
              f"({row['dynamic_ratio']:.2f} x, target <= 1.5; steps {f1['dynamic_steps']} vs {f0['dynamic_steps']})")


if __name__ == "__main__":
    print_report(measure())
