"""Benchmark of model-based tracking (`make bench`): the closed loop through the plant
(firmware_sim's drives and the tail itself on 2e4 N/m elastic cables, lockstep at 250 Hz,
the default drives), over the reference sweep (examples/sweep.csv) and a tip circle (every
joint phi_i = 10 deg sin s, theta_i = 10 deg cos s, s a cycloidal ramp 0 -> 2 pi over
1 s: the tip once round a cone, from rest to rest), all in one run:

* the estimators against the plant's true state over the stream (the report of each cycle
  against the plant at the SYNC it was sampled at): RMS and peak joint error (rad) and tip
  error (mm), open loop;
* the tip and joint error of the plant against the plan over the stream, RMS and peak, for
  the open-loop stream of the static plan (today's), the feedback alone on it (each
  estimator), the dynamic feed-forward, and the dynamic feed-forward with the feedback;
* the goal: tip RMS error over the sweep >= 5x smaller than the open-loop stream's;
* what the loop adds to a cycle: the median CPU time of each estimator's update and of the
  feedback's cable step over the sweep's stream, against the 4 ms cycle (body-moment tracking: benchmarks/body_moment.py).

The plant is the engine's own ElasticPlant, and the dynamic feed-forward is learnt on that
same model (the cables' stiffness known): a real tail's mismatch to its model is not in
these figures.
"""

import argparse
import json
import os
import tempfile
import time

import numpy as np

import usrt
from usrt.control import ActuationModule, CableElasticity, ControlSettings, ShapeEstimator, ShapeFeedback
from usrt.control.streaming import StreamRun
from usrt.control.tracking import prepare_tracking

HERE = os.path.dirname(os.path.abspath(__file__))
SWEEP = os.path.join(HERE, "..", "examples", "sweep.csv")
STIFFNESS, DAMPING = 2.0e4, 50.0
GAIN = 0.02
GOAL = 5.0


def tip_circle(folder, n_links=6, seconds=1.0, amplitude_deg=10.0):
    """The tip circle as a trajectory file in ``folder``; its path."""
    t = np.linspace(0.0, seconds, 1001)
    s = 2 * np.pi * (t / seconds - np.sin(2 * np.pi * t / seconds) / (2 * np.pi))
    a = np.radians(amplitude_deg)
    path = os.path.join(folder, "tip_circle.csv")
    with open(path, "w") as f:
        f.write("t," + ",".join([f"phi{i}" for i in range(1, n_links + 1)] +
                                [f"theta{i}" for i in range(1, n_links + 1)]) + "\n")
        for ti, si in zip(t, s):
            f.write(",".join(f"{v:.12g}" for v in [ti] + [a * np.sin(si)] * n_links + [a * np.cos(si)] * n_links) + "\n")
    return path


def plan(trajectory, module):
    solution = usrt.run(trajectory, model="static", module=module)
    tension = np.where(np.isfinite(solution.T), solution.T, 0.0)
    t, delta, T, taut = module.resample(solution.t, solution.delta, tension, solution.taut_sets)
    return solution, module.setpoints(t, delta, T, taut), taut


def closed_loop(name, tail, module, setpoints, feedback, solution):
    run = StreamRun(module, setpoints, {"interface": "virtual", "channel": f"bench-tracking-{name}"}, sim=True,
                    plant=dict(tail=tail, stiffness=STIFFNESS, damping=DAMPING), feedback=feedback)
    try:
        started = time.perf_counter()
        report = run.run()
        wall = time.perf_counter() - started
        if report.fault is not None:
            raise SystemExit(f"{name}: the run stopped: {report.fault}")
        t = np.array(run.plant.t)
        q = np.array(run.plant.q)
        reached = run.stream_reached()
        tr = solution.t
        on_plan = t - reached + tr[0]
        inside = (on_plan >= tr[0] - 1e-9) & (on_plan <= tr[-1] + 1e-9)
        planned = np.array([np.interp(on_plan[inside], tr, solution.q[:, i]) for i in range(tail.nq)]).T
        tip = lambda x: tail.kinematics(x)["disks"][-1]
        tip_err = np.array([np.linalg.norm(tip(a) - tip(b)) for a, b in zip(q[inside], planned)])
        joint_err = np.abs(q[inside] - planned).max(axis=1)
        figures = dict(tip_rms_mm=1e3 * float(np.sqrt(np.mean(tip_err ** 2))), tip_peak_mm=1e3 * float(tip_err.max()),
                       joint_rms_rad=float(np.sqrt(np.mean(joint_err ** 2))), joint_peak_rad=float(joint_err.max()),
                       wall_s=wall)
        estimator = feedback.estimator if feedback is not None else None
        if estimator is not None and estimator.keep:
            window = (t[inside][0], t[inside][-1])
            eq, et = [], []
            for e in estimator.history:
                k = int(np.argmin(np.abs(t - e.t)))
                if abs(t[k] - e.t) < 1e-9 and window[0] <= e.t <= window[1] and e.converged:
                    eq.append(np.abs(e.q - q[k]).max())
                    et.append(np.linalg.norm(tip(e.q) - tip(q[k])))
            eq, et = np.array(eq), np.array(et)
            figures["estimate"] = dict(samples=len(eq), joint_rms_rad=float(np.sqrt(np.mean(eq ** 2))),
                                       joint_peak_rad=float(eq.max()),
                                       tip_rms_mm=1e3 * float(np.sqrt(np.mean(et ** 2))), tip_peak_mm=1e3 * float(et.max()))
        return figures
    finally:
        run.close()


def measure(label, trajectory):
    module = ActuationModule().validate()
    tail = usrt.Tail(usrt.Parameters())
    solution, setpoints, taut = plan(trajectory, module)
    elastic = CableElasticity(STIFFNESS)
    t = setpoints.t
    q_plan = np.array([np.interp(t, solution.t, solution.q[:, i]) for i in range(tail.nq)]).T
    out = {}

    def watcher(model, gain):
        est = ShapeEstimator(tail, module, model, elasticity=elastic, keep=True)
        return ShapeFeedback(tail, module, q_plan, taut, est, gain=gain)

    for model in ("static", "kalman"):
        out[f"open loop, {model} estimator watching"] = closed_loop(f"{label}-open-{model}", tail, module, setpoints,
                                                                    watcher(model, 0.0), solution)
        out[f"feedback ({model}, gain {GAIN})"] = closed_loop(f"{label}-fb-{model}", tail, module, setpoints,
                                                              watcher(model, GAIN), solution)
    settings = ControlSettings(feedback_gain=GAIN, estimator="kalman", cable_stiffness=STIFFNESS).validate()
    started = time.perf_counter()
    tracking = prepare_tracking(tail, module, setpoints, solution.t, solution.q, taut, settings, dynamic=True,
                                plant_damping=DAMPING)
    plan_s = time.perf_counter() - started
    dynamic = tracking.setpoints
    out["dynamic feed-forward"] = closed_loop(f"{label}-dff", tail, module, dynamic, None, solution)
    fb = tracking.feedback
    fb.estimator.keep = True
    out[f"dynamic feed-forward + feedback (kalman, gain {GAIN})"] = closed_loop(f"{label}-dff-fb", tail, module,
                                                                              dynamic, fb, solution)
    out["dynamic plan"] = dict(learning_s=plan_s, iterations=len(tracking.plan.tip_rms) - 1,
                               model_tip_rms_mm={"static plan": 1e3 * tracking.plan.tip_rms[0],
                                                 "kept": 1e3 * tracking.plan.tip_rms[tracking.plan.best]})
    return out


def cycle_costs():
    """Median CPU ms a cycle of each estimator's update and of the cable step, replaying
    the reports of an open-loop sweep through the plant."""
    module = ActuationModule().validate()
    tail = usrt.Tail(usrt.Parameters())
    solution, setpoints, taut = plan(SWEEP, module)
    t = setpoints.t
    q_plan = np.array([np.interp(t, solution.t, solution.q[:, i]) for i in range(tail.nq)]).T
    run = StreamRun(module, setpoints, {"interface": "virtual", "channel": "bench-tracking-costs"}, sim=True,
                    keep_log=True, plant=dict(tail=tail, stiffness=STIFFNESS, damping=DAMPING))
    try:
        run.run()
        c = run.controller
        rated = np.array([m.rated_torque * 1e-3 for m in module.motors])
        reports = [(row[1] - c.period, row[4], np.array(row[7]) * rated, row[2]) for row in c.log.cycles
                   if row[2] in ("approach", "stream")]
    finally:
        run.close()
    costs = {}
    for model in ("static", "kalman"):
        est = ShapeEstimator(tail, module, model, elasticity=CableElasticity(STIFFNESS))
        fb = ShapeFeedback(tail, module, q_plan, taut, est, gain=GAIN)
        update, step = [], []
        k = 0
        for t_, counts, torque, phase in reports:
            c0 = time.process_time()
            e = est.update(t_, counts, torque)
            c1 = time.process_time()
            if phase == "stream":
                fb.cable_step(e.q, e.T, q_plan[min(k, len(q_plan) - 1)], taut[min(k, len(q_plan) - 1)])
                step.append(time.process_time() - c1)
                update.append(c1 - c0)
                k += 1
        costs[model] = {"update_ms": 1e3 * float(np.median(update)), "cable_step_ms": 1e3 * float(np.median(step))}
    return costs


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        results = {"reference sweep": measure("sweep", SWEEP), "tip circle": measure("circle", tip_circle(folder))}
    for what, rows in results.items():
        print(f"\n{what} (closed loop through the plant, 250 Hz lockstep, {STIFFNESS:g} N/m cables)")
        print(f"  {'':58s} {'tip RMS':>9s} {'tip peak':>9s} {'joint RMS':>10s} {'joint peak':>10s}")
        for name, f in rows.items():
            if name == "dynamic plan":
                continue
            print(f"  {name:58s} {f['tip_rms_mm']:7.2f}mm {f['tip_peak_mm']:7.2f}mm {f['joint_rms_rad']:8.4f}rad "
                  f"{f['joint_peak_rad']:8.4f}rad")
            if "estimate" in f:
                e = f["estimate"]
                print(f"  {'   its estimate against the plant':58s} {e['tip_rms_mm']:7.2f}mm {e['tip_peak_mm']:7.2f}mm "
                      f"{e['joint_rms_rad']:8.4f}rad {e['joint_peak_rad']:8.4f}rad")
        d = rows["dynamic plan"]
        print(f"  dynamic plan: {d['iterations']} iterations in {d['learning_s']:.1f} s, the model's tip RMS "
              f"{d['model_tip_rms_mm']['static plan']:.2f} mm -> {d['model_tip_rms_mm']['kept']:.2f} mm")
    costs = cycle_costs()
    results["cycle costs"] = costs
    print("\nper stream cycle (CPU, median; the cycle is 4 ms):")
    for model, c in costs.items():
        print(f"  {model} estimator update {c['update_ms']:.2f} ms, the feedback's cable step {c['cable_step_ms']:.2f} ms")
    sweep = results["reference sweep"]
    open_loop = sweep["open loop, kalman estimator watching"]["tip_rms_mm"]
    best = sweep[f"dynamic feed-forward + feedback (kalman, gain {GAIN})"]["tip_rms_mm"]
    ratio = open_loop / best
    print(f"\ngoal: tip RMS over the sweep >= {GOAL:g}x smaller than the open-loop stream's: {open_loop:.2f} mm / "
          f"{best:.2f} mm = {ratio:.1f}x -- {'met' if ratio >= GOAL else 'NOT met'}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
