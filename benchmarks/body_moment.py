"""Benchmark of body-moment tracking (`make bench`): a yaw-turn moment (Mx, about the up
axis) and a roll-rejection moment (Mz, about the long axis), each 0.3 N m at 1 Hz and at
2 Hz for two periods after 0.25 s at rest, eased in over the first (quintic smoothstep):
well inside the capability envelope (1.68-2.37 N m of oscillating moment feasible at 1 Hz,
2.79-3.01 N m at 2 Hz; README); and two larger ones, 1.0 N m of yaw at 1 Hz and 1.5 N m of
roll at 2 Hz, which end with the tail swinging at full speed. Each is planned on the
dynamic model (usrt.control.moment_plan.plan_moment, its defaults: knots 0.1 s apart, the
tail brought to rest over the 1 s settle window after the target), turned into the
elastic-cable setpoints with the dynamic feed-forward, and streamed lockstep at 250 Hz
through firmware_sim's default drives and the tail on 2e4 N/m cables. Reported: the RMS
error of the named component against the target over the target's RMS, over the target's
span, of the plan (the DAE), of the elastic model under the setpoints, and of the closed
loop (the plant's true state; the goal is 10 %); the plant's fastest joint when the drives
are disabled; the limits the plan reaches and the largest fraction of each motor limit the
setpoints use and of the stops the plan's shape reaches.

The plant is the engine's own ElasticPlant, the model the setpoints are made on: a real
tail's mismatch to its model is not in these figures."""

import argparse
import json
import time

import numpy as np

import usrt
from usrt.capability import motor_limits
from usrt.control import ActuationModule
from usrt.control.body_moment import body_moment_setpoints, closed_loop

STIFFNESS, DAMPING = 2.0e4, 50.0
GOAL = 0.10
AMPLITUDE = 0.3
#: (name, component, Hz, N m)
CASES = [("yaw turn, Mx", 0, 1.0, AMPLITUDE), ("yaw turn, Mx", 0, 2.0, AMPLITUDE),
         ("roll rejection, Mz", 2, 1.0, AMPLITUDE), ("roll rejection, Mz", 2, 2.0, AMPLITUDE),
         ("yaw turn, Mx", 0, 1.0, 1.0), ("roll rejection, Mz", 2, 2.0, 1.5)]


def profile(component, f, rest_s=0.25, periods=2, amplitude=None):
    amplitude = AMPLITUDE if amplitude is None else amplitude
    t = np.arange(0.0, rest_s + periods / f + 1e-9, 0.004)
    s = np.clip((t - rest_s) * f, 0, 1)
    target = np.full((len(t), 3), np.nan)
    target[:, component] = amplitude * s ** 3 * (10 - 15 * s + 6 * s * s) * np.sin(2 * np.pi * f * np.maximum(t - rest_s, 0))
    return t, target


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    p.add_argument("--plot", metavar="OUT.png", help="draw each target, the plan's and the plant's moment")
    args = p.parse_args(argv)
    tail, module = usrt.Tail(usrt.Parameters()), ActuationModule().validate()
    results, traces = {}, {}
    for name, component, f, amplitude in CASES:
        t, target = profile(component, f, amplitude=amplitude)
        started = time.perf_counter()
        tracking = body_moment_setpoints(tail, module, t, target, STIFFNESS, components=(component,),
                                         damping=DAMPING)
        planning = time.perf_counter() - started
        loop = closed_loop(tail, module, tracking, STIFFNESS, DAMPING,
                           channel=f"bench-moment-{component}-{f:g}-{amplitude:g}")
        if loop.fault is not None:
            raise SystemExit(f"{name} {amplitude:g} N m at {f:g} Hz: the run stopped: {loop.fault_text()}")
        results[f"{name} {amplitude:g} N m at {f:g} Hz"] = dict(
            plan=tracking.plan.relative_error, model=tracking.model_error, closed_loop=loop.relative_error,
            closed_loop_rms_Nm=loop.rms_error, final_joint_speed_rad_s=float(np.abs(loop.v[-1]).max()),
            plan_status=tracking.plan.status, limits_reached=[str(b) for b in tracking.limits_reached],
            limit_use=limit_use(tail, module, tracking), planning_s=planning, simulations=tracking.plan.simulations)
        traces[f"{name}, {amplitude:g} N m, {f:g} Hz"] = (tracking.plan, component, loop, amplitude)
    print(f"body moment (RMS error over the target's RMS, over its span; closed loop lockstep at 250 Hz, "
          f"{STIFFNESS:g} N/m cables; the plant's fastest joint when the drives are disabled)")
    print(f"  {'':36s} {'plan':>7s} {'model':>7s} {'closed loop':>12s} {'at the end':>11s}")
    for name, r in results.items():
        use = ", ".join(f"{kind} {100 * fraction:.0f} %" for kind, fraction in r["limit_use"].items())
        print(f"  {name:36s} {100 * r['plan']:6.2f}% {100 * r['model']:6.2f}% {100 * r['closed_loop']:10.2f}%  "
              f"{r['final_joint_speed_rad_s']:.1e} rad/s  "
              f"{'within' if r['closed_loop'] <= GOAL else 'NOT within'} {100 * GOAL:g} %; planned in "
              f"{r['planning_s']:.1f} s ({r['simulations']} runs), {r['plan_status']}; "
              f"limits reached: {', '.join(r['limits_reached']) or 'none'}; the largest use: {use}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(results, out, indent=1)
    if args.plot:
        plot(args.plot, traces)


def limit_use(tail, module, tracking):
    """The largest fraction of each motor limit the setpoints use (speed, acceleration,
    torque, over every motor and sample) and of the stops the plan's shape reaches."""
    sp, m = tracking.setpoints, module.motors
    acceleration = np.gradient(sp.velocity, sp.t, axis=0)
    bend = motor_limits.bend_angles(tracking.plan.q, tail.params.n_links)
    return {"speed": float((np.abs(sp.velocity) / [x.velocity_limit for x in m]).max()),
            "acceleration": float((np.abs(acceleration) / [x.acceleration_limit for x in m]).max()),
            "torque": float((np.abs(sp.torque) / [x.torque_limit for x in m]).max()),
            "stops": float(bend.max() / tail.params.beta_lim)}


def plot(path, traces):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5))
    for ax, (name, (plan, component, loop, amplitude)) in zip(axes.ravel(), traces.items()):
        ax.axvspan(plan.target_end, plan.t[-1], color="0.9", label="settle window (not tracked)")
        ax.plot(plan.t, plan.target[:, component], "k", lw=2.5, alpha=0.35, label="target")
        ax.plot(plan.t, plan.moment[:, component], "C0--", label="plan (DAE)")
        ax.plot(loop.t, loop.moment[:, component], "C3", lw=1, label="closed loop (plant)")
        ax.set_title(f"{name}: plan {100 * plan.relative_error:.1f} %, closed loop {100 * loop.relative_error:.1f} %",
                     fontsize=9)
        ax.set_xlim(plan.t[0], plan.t[-1])
        ax.set_ylim(-2.5 * amplitude, 2.5 * amplitude)  # the stop in the settle window takes more than the target
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s, the target's)")
    for ax in axes[:, 0]:
        ax.set_ylabel("body moment (N m)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
