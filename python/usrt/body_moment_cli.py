"""``usrt-body-moment``: plan the tail motion that exerts a body-moment profile on the body
(a yaw turn, a roll rejection), on the dynamic model within the motors' limits and the
stops, and optionally track it in the closed loop through the simulated drives and the
plant (``--sim``).

Writes into ``--out`` (replaced whole, never half-written): ``trajectory.csv``, the
planned joint angles as a trajectory file (``usrt-run --trajectory`` reads it);
``moment.csv``, the target, the dynamic model's moment (the plan), the moment of the tail
on elastic cables under the setpoints (the model) and with ``--sim`` the plant's, from the
target's first sample to the end of the settle window after it (``--settle-s``: the tail
brought to rest, no target there);
``setpoints.csv``, the setpoints streamed (positions, velocity offsets, torque
feed-forward); ``summary.json``, the errors (over the target's span), the plan's status and
the limits it reaches. Every time is on the target's axis, except a fault's own (module
time, from the stream's bring-up), which the summary gives on both.

Exit status: 0 when the target is tracked within ``--tolerance`` (the plan, and with
``--sim`` the closed loop) with no limit reached; 1 when it is not (the files written, the
reasons on stderr; an error that is NaN is not within it), the run stopped on a fault, the
dynamic model failed at the plan's start or the closed loop failed on the bus (nothing
written; one line on stderr); 2 for bad input (nothing written).
"""

import argparse
import math
import os
import shlex
import signal
import sys

import numpy as np

from usrt import __version__
from usrt.atomic_files import atomic_open, staged_folder, write_json
from usrt.blas_threads import add_argument as add_blas_threads, small_solves
from usrt.control.body_moment import SHORT_COLUMNS as COMPONENTS
from usrt.control.moment_plan import SETTLE_S, within
from usrt.csv_table import write_table
from usrt.errors import ControlError, InputError, Interrupted, SolverError
from usrt.stop_signals import run_stoppable

PROG = "usrt-body-moment"


def build_parser():
    p = argparse.ArgumentParser(prog=PROG, description="Plan (and track) a body-moment profile: columns t, and any "
                                "of Mx, My, Mz (N m, about o_1 in base axes, the tail's weight included).")
    p.add_argument("moments", metavar="MOMENTS.csv", help="the target profile")
    p.add_argument("--version", action="version", version=f"{PROG} (usrt) {__version__}")
    p.add_argument("--out", metavar="DIR", help="output folder (default usrt-out/<the file's name>)")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--module", metavar="FILE.toml", help="actuation module file (motor limits, the cycle rate)")
    p.add_argument("--knot-s", type=float, default=0.1, metavar="S", help="the plan's spline knot spacing (default 0.1)")
    p.add_argument("--settle-s", type=float, default=None, metavar="S",
                   help="after the target, the window in which the tail is brought to rest "
                        f"(default {SETTLE_S:g}, or two knots if longer)")
    p.add_argument("--iterations", type=int, default=20, metavar="N", help="the plan's Gauss-Newton steps (default 20)")
    p.add_argument("--tolerance", type=float, default=0.10, metavar="F",
                   help="relative RMS error within which the target counts as tracked (default 0.10)")
    p.add_argument("--cable-stiffness", type=float, default=2.0e4, metavar="N/m",
                   help="the cables' stiffness for the stretch, the feed-forward's model and the plant (default 2e4)")
    p.add_argument("--cable-damping", type=float, default=50.0, metavar="N s/m", help="(default 50)")
    p.add_argument("--sim", action="store_true",
                   help="stream the setpoints through the simulated drives and the plant (virtual bus, lockstep)")
    p.add_argument("--quiet", action="store_true", help="no summary on stdout")
    add_blas_threads(p)
    return p


def _check(args):
    for name in ("knot_s", "settle_s", "tolerance", "cable_stiffness", "cable_damping"):
        v = getattr(args, name)
        if v is None:
            continue
        least = 0 if name == "cable_damping" else None  # no damping is a model; no stiffness is not
        if not (math.isfinite(v) and (v > 0 or v == least)):
            bound = ">= 0" if least == 0 else "> 0"
            raise InputError(f"--{name.replace('_', '-')} {v!r}: must be a finite number {bound}")
    if args.iterations < 1:
        raise InputError(f"--iterations {args.iterations}: must be at least 1")
    if args.settle_s is not None and args.settle_s < 2 * args.knot_s:
        raise InputError(f"--settle-s {args.settle_s!r}: the settle window must span at least two knots "
                         f"(2 x --knot-s = {2 * args.knot_s:g} s)")


def main(argv=None):
    args = build_parser().parse_args(argv)
    with small_solves(args.blas_threads):
        return run_stoppable(PROG, lambda: _main(args, argv), "nothing written")


def _main(args, argv):
    from usrt.control.actuation_module import SetpointLimitError
    from usrt.control.body_moment import closed_loop, cycle_samples, elastic_setpoints, read_body_moment
    from usrt.control.moment_plan import plan_moment
    from usrt.run_trajectory import actuation_module, parameters
    from usrt.tail import Tail

    out = args.out or os.path.join("usrt-out", os.path.splitext(os.path.basename(args.moments))[0])
    try:
        _check(args)
        if not os.path.isfile(args.moments):
            raise InputError(f"{args.moments}: no such file")
        t, target, components = read_body_moment(args.moments)
        p = parameters(args.params)
        module = actuation_module(args.module, p.n_segments)
        tail = Tail(p)
        cycles, wanted = cycle_samples(module, t, target)
        if len(cycles) < 4:
            raise InputError(f"{args.moments}: {t[-1] - t[0]:g} s is under four cycles of {module.can.rate_hz:g} Hz")
        with staged_folder(out) as folder:
            plan = plan_moment(tail, cycles, wanted, components, module=module, knot_s=args.knot_s,
                               settle_s=args.settle_s, max_iterations=args.iterations)
            summary = {"command_line": shlex.join([PROG] + list(sys.argv[1:] if argv is None else argv)),
                       "usrt_version": __version__, "target": os.path.abspath(args.moments),
                       "components": [COMPONENTS[k] for k in components], "tolerance": args.tolerance,
                       "target_span_s": [float(plan.t[0]), plan.target_end],
                       "settle_window_s": [plan.target_end, float(plan.t[-1])],
                       "plan": {"status": plan.status, "converged": plan.converged, "simulations": plan.simulations,
                                "rms_error_Nm": plan.rms_error, "relative_error": plan.relative_error,
                                "target_rms_Nm": plan.target_rms,
                                "limits_reached": [vars(b) for b in plan.binding]}}
            reasons = [f"the plan's error is {100 * plan.relative_error:.1f} % of the target's RMS, above "
                       f"{100 * args.tolerance:g} %"] if not within(plan.relative_error, args.tolerance) else []
            reasons += [f"the plan reaches a limit: {b}" for b in plan.binding]
            tracking = loop = None
            if not any(b.kind in ("torque", "speed", "acceleration", "position") for b in plan.binding):
                # the slack margins and the stretch add to the plan's cables: the streamed commands' own limits
                try:
                    tracking = elastic_setpoints(tail, module, plan, args.cable_stiffness, args.cable_damping)
                except SetpointLimitError as e:  # the setpoints' own checks: a command not finite, or past a limit
                    reasons.append(f"no setpoints written: {e}")
                else:
                    summary["plan"]["limits_reached"] += [vars(b) for b in tracking.binding]
                    reasons += [f"the elastic-cable commands reach a limit: {b}" for b in tracking.binding]
                    summary["model"] = {"relative_error": tracking.model_error}
                    if tracking.setpoints is None:
                        reasons.append("no setpoints written: the elastic-cable commands are beyond a motor's limits")
            else:
                reasons.append("no setpoints written: the plan is beyond a motor's limits")
            if tracking is not None and tracking.setpoints is not None:
                write_setpoints(os.path.join(folder, "setpoints.csv"), tracking.setpoints)
                if args.sim:
                    loop = closed_loop(tail, module, tracking, args.cable_stiffness, args.cable_damping,
                                       channel=f"usrt-body-moment-{os.getpid()}",
                                       plant_path=os.path.join(folder, "plant.csv"))
                    summary["closed_loop"] = {"rms_error_Nm": loop.rms_error, "relative_error": loop.relative_error,
                                              "final_joint_speed_rad_s": float(np.abs(loop.v[-1]).max()),
                                              "stream_start_module_s": loop.stream_start_s,
                                              "fault": loop.fault_text(), "fault_t_s": loop.fault_t}
                    if loop.fault is not None:
                        reasons.append(f"the closed loop stopped: {loop.fault_text()}")
                    elif not within(loop.relative_error, args.tolerance):
                        reasons.append(f"the closed loop's error is {100 * loop.relative_error:.1f} % of the "
                                       f"target's RMS, above {100 * args.tolerance:g} %")
            summary["tracked"] = not reasons
            summary["reasons"] = reasons
            write_trajectory(os.path.join(folder, "trajectory.csv"), tail, plan)
            write_moments(os.path.join(folder, "moment.csv"), plan, tracking, loop)
            write_json(os.path.join(folder, "summary.json"), summary)
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except SolverError as e:  # the dynamic model failed where the plan starts: nothing written
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    except Interrupted as e:
        if e.signal is None:
            print(f"{PROG}: the closed loop failed, nothing written: {e}", file=sys.stderr)
            return 1
        # a signal ends the command as a signal (128 + its number), after the stream stopped the drives
        print(f"{PROG}: {signal.Signals(e.signal).name}: {e}; nothing written", file=sys.stderr)
        return 128 + int(e.signal)
    except ControlError as e:  # the closed loop failed on the bus (its stream quick-stopped the drives)
        print(f"{PROG}: the closed loop failed, nothing written: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        print(summary_text(summary, out))
    for r in reasons:
        print(f"{PROG}: not tracked: {r}", file=sys.stderr)
    return 0 if not reasons else 1


def write_trajectory(path, tail, plan):
    n = tail.params.n_links
    header = ["t"] + [f"phi{i}" for i in range(1, n + 1)] + [f"theta{i}" for i in range(1, n + 1)]
    with atomic_open(path) as f:
        write_table(f, header, ["s"] + ["rad"] * 2 * n, [plan.t] + list(plan.q_des.T))


def write_moments(path, plan, tracking, loop):
    header, units, cols = ["t"], ["s"], [plan.t]
    for k in plan.components:
        header.append(f"{COMPONENTS[k]}_target")
        cols.append(plan.target[:, k])
    for what, moment, t in (("plan", plan.moment, plan.t),
                            ("model", None if tracking is None else tracking.model_moment, plan.t),
                            ("plant", None if loop is None else loop.moment, None if loop is None else loop.t)):
        if moment is None:
            continue
        for k in range(3):
            header.append(f"{COMPONENTS[k]}_{what}")
            if t is plan.t:
                cols.append(moment[:, k])
            elif np.isfinite(t).all():
                cols.append(np.interp(plan.t, t, moment[:, k], left=np.nan, right=np.nan))
            else:  # a run stopped before its stream: no time on the target's axis
                cols.append(np.full(len(plan.t), np.nan))
    units += ["N m"] * (len(header) - 1)
    with atomic_open(path) as f:
        write_table(f, header, units, cols)


def write_setpoints(path, sp):
    header, units, cols = ["t"], ["s"], [sp.t]
    for i, m in enumerate(sp.motors):
        header += [f"{m.name}_counts", f"{m.name}_velocity", f"{m.name}_torque"]
        units += ["counts", "rad/s", "N m"]
        cols += [sp.position[:, i].astype(float), sp.velocity[:, i], sp.torque[:, i]]
    with atomic_open(path) as f:
        write_table(f, header, units, cols, integer=[h for h in header if h.endswith("_counts")])


def summary_text(summary, out):
    lines = [f"body moment ({', '.join(summary['components'])}) in {out}:",
             f"  over the target's span, t = {summary['target_span_s'][0]:g}..{summary['target_span_s'][1]:g} s "
             f"(then brought to rest until {summary['settle_window_s'][1]:g} s):",
             f"  plan (the dynamic model): {100 * summary['plan']['relative_error']:.2f} % RMS error "
             f"({summary['plan']['rms_error_Nm']:.4g} N m of {summary['plan']['target_rms_Nm']:.4g}); "
             f"{summary['plan']['status']}"]
    if "model" in summary:
        lines.append(f"  the tail on elastic cables under the setpoints: {100 * summary['model']['relative_error']:.2f} %")
    if "closed_loop" in summary:
        lines.append(f"  closed loop through the drives and the plant: "
                     f"{100 * summary['closed_loop']['relative_error']:.2f} %; the joints at "
                     f"{summary['closed_loop']['final_joint_speed_rad_s']:.2g} rad/s at its end")
    for b in summary["plan"]["limits_reached"]:
        by = "" if b["source"] == "plan" else f" in the {b['source']}"
        lines.append(f"  limit reached: {b['kind']} at {b['where']}{by}, t = {b['t_from']:.3f}..{b['t_to']:.3f} s "
                     f"({100 * b['fraction']:.0f} % of its limit)")
    lines.append("  tracked" if summary["tracked"] else "  NOT tracked")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
