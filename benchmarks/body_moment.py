"""Benchmark of body-moment tracking (`make bench`): a yaw-turn moment (Mx, about the up
axis) and a roll-rejection moment (Mz, about the long axis), each 0.3 N m at 1 Hz and at
2 Hz for two periods after 0.25 s at rest, eased in over the first (quintic smoothstep):
well inside the capability envelope (1.68-2.37 N m of oscillating moment feasible at 1 Hz,
2.79-3.01 N m at 2 Hz; README). Each is planned on the dynamic model
(usrt.control.moment_plan.plan_moment, its defaults: knots 0.1 s apart), turned
into the elastic-cable setpoints with the dynamic feed-forward, and streamed lockstep at
250 Hz through firmware_sim's default drives and the tail on 2e4 N/m cables. Reported:
the RMS error of the named component against the target over the target's RMS, of the
plan (the DAE), of the elastic model under the setpoints, and of the closed loop (the
plant's true state); the goal is 10 %.

The plant is the engine's own ElasticPlant, the model the setpoints are made on: a real
tail's mismatch to its model is not in these figures."""

import argparse
import json
import time

import numpy as np

import usrt
from usrt.control import ActuationModule
from usrt.control.body_moment import body_moment_setpoints, closed_loop

STIFFNESS, DAMPING = 2.0e4, 50.0
GOAL = 0.10
AMPLITUDE = 0.3


def profile(component, f, rest_s=0.25, periods=2):
    t = np.arange(0.0, rest_s + periods / f + 1e-9, 0.004)
    s = np.clip((t - rest_s) * f, 0, 1)
    target = np.full((len(t), 3), np.nan)
    target[:, component] = AMPLITUDE * s ** 3 * (10 - 15 * s + 6 * s * s) * np.sin(2 * np.pi * f * np.maximum(t - rest_s, 0))
    return t, target


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    p.add_argument("--plot", metavar="OUT.png", help="draw each target, the plan's and the plant's moment")
    args = p.parse_args(argv)
    tail, module = usrt.Tail(usrt.Parameters()), ActuationModule().validate()
    results, traces = {}, {}
    for name, component in (("yaw turn, Mx", 0), ("roll rejection, Mz", 2)):
        for f in (1.0, 2.0):
            t, target = profile(component, f)
            started = time.perf_counter()
            tracking = body_moment_setpoints(tail, module, t, target, STIFFNESS, components=(component,),
                                             damping=DAMPING)
            planning = time.perf_counter() - started
            loop = closed_loop(tail, module, tracking, STIFFNESS, DAMPING, channel=f"bench-moment-{component}-{f:g}")
            if loop.fault is not None:
                raise SystemExit(f"{name} at {f:g} Hz: the run stopped: {loop.fault}")
            results[f"{name} {AMPLITUDE:g} N m at {f:g} Hz"] = dict(
                plan=tracking.plan.relative_error, model=tracking.model_error, closed_loop=loop.relative_error,
                closed_loop_rms_Nm=loop.rms_error, plan_status=tracking.plan.status,
                limits_reached=[str(b) for b in tracking.plan.binding], planning_s=planning,
                simulations=tracking.plan.simulations)
            traces[f"{name}, {f:g} Hz"] = (tracking.plan, component, loop)
    print(f"body moment (RMS error over the target's RMS; closed loop lockstep at 250 Hz, {STIFFNESS:g} N/m cables)")
    print(f"  {'':36s} {'plan':>7s} {'model':>7s} {'closed loop':>12s}")
    for name, r in results.items():
        print(f"  {name:36s} {100 * r['plan']:6.2f}% {100 * r['model']:6.2f}% {100 * r['closed_loop']:10.2f}%  "
              f"{'within' if r['closed_loop'] <= GOAL else 'NOT within'} {100 * GOAL:g} %; planned in "
              f"{r['planning_s']:.1f} s ({r['simulations']} runs), {r['plan_status']}"
              + (f"; limits: {', '.join(r['limits_reached'])}" if r["limits_reached"] else ""))
    if args.json:
        with open(args.json, "w") as out:
            json.dump(results, out, indent=1)
    if args.plot:
        plot(args.plot, traces)


def plot(path, traces):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6))
    for ax, (name, (plan, component, loop)) in zip(axes.ravel(), traces.items()):
        ax.plot(plan.t, plan.target[:, component], "k", lw=2.5, alpha=0.35, label="target")
        ax.plot(plan.t, plan.moment[:, component], "C0--", label="plan (DAE)")
        ax.plot(loop.t, loop.moment[:, component], "C3", lw=1, label="closed loop (plant)")
        ax.set_title(f"{name}: plan {100 * plan.relative_error:.1f} %, closed loop {100 * loop.relative_error:.1f} %",
                     fontsize=9)
        ax.set_xlim(plan.t[0], plan.t[-1])
        ax.set_ylim(-1.5 * AMPLITUDE, 1.5 * AMPLITUDE)  # (the stream's last cycle, where the drives stop, runs off)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("body moment (N m)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
