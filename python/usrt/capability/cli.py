"""``usrt-envelope``: the capability envelope (:func:`usrt.envelope`) into a folder --
``envelope.csv`` (a row per frequency x direction, written as cells complete: an
interrupted run keeps them and the next one with the same settings skips them),
``envelope.json`` (the settings, the rows, the small-signal modes and response) and, with
``--plot``, ``envelope.png``. ``--out NAME.csv`` or ``NAME.parquet`` names the table
itself; ``NAME.json`` and ``NAME.png`` go beside it.

Exit status: 0 when every cell ran, 1 when some cell failed (its row says why), 2 for
bad input or options, 130/143 when SIGINT/SIGTERM stopped it (the finished rows kept).
"""

import argparse
import math
import os
import shlex
import sys

import numpy as np

from usrt.atomic_files import write_json
from usrt.batch_cli import add_fan_out_arguments, check_fan_out, checked_table, fail
from usrt.blas_threads import small_solves
from usrt.capability import envelope_search, sinusoid
from usrt.errors import InputError, SolverError
from usrt.result_table import ResultTable, table_file
from usrt.stop_signals import run_stoppable

PROG = "usrt-envelope"
CSV = "envelope.csv"   # with envelope.json and envelope.png beside it


def number_list(text):
    """ "a,b,c" or "start:stop:step" (stop included when on the step)."""
    try:
        if ":" in text:
            start, stop, step = (float(x) for x in text.split(":"))
            if not step > 0 or stop < start:
                raise ValueError
            return list(np.arange(start, stop + step * 1e-9, step))
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a,b,c or start:stop:step") from None


def cycles_arg(text):
    try:
        ramp, settle, measure = (float(x) for x in text.split(","))
        return sinusoid.Cycles(ramp=ramp, settle=settle, measure=measure)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected RAMP,SETTLE,MEASURE (periods)") from None


def build_parser():
    from usrt.cli import version_text
    from usrt.run_trajectory import SPRING_CHOICES

    p = argparse.ArgumentParser(prog=PROG, description="The largest sinusoidal cable-space motion the motors can "
                                "follow at each frequency and bending direction, and the body moment it makes.")
    p.add_argument("--version", action="version", version=version_text(PROG))
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--springs", choices=SPRING_CHOICES, help="extension springs k_ex (as usrt-run --springs)")
    p.add_argument("--module", metavar="FILE.toml", help="actuation module: the motors' limits (as usrt-run)")
    p.add_argument("--frequencies", type=number_list, default=[0.5, 1.0, 2.0, 4.0], metavar="HZ,...",
                   help="frequencies, Hz (default 0.5,1,2,4)")
    p.add_argument("--directions-deg", type=number_list, default=[0.0, 90.0], metavar="DEG,...",
                   help="bending directions, degrees from up (positive phi) towards -y (positive theta); default 0,90")
    p.add_argument("--amplitudes-deg", type=number_list, default=list(np.arange(1.0, 35.0, 2.0)), metavar="DEG,...",
                   help="amplitudes a to search, degrees, increasing (default 1:33:2): every cable moves "
                        "a sin(2 pi f t) times its rate along a uniform bend, to first order a bend of a per joint")
    p.add_argument("--motion", choices=sinusoid.MOTIONS, default="cable",
                   help="cable: every cable a sinusoid (default); joint: the uniform bend itself, mapped into the "
                        "cables by the kinematics")
    p.add_argument("--cycles", type=cycles_arg, default=sinusoid.Cycles(), metavar="RAMP,SETTLE,MEASURE",
                   help="periods eased in, left to settle and measured (default 1,1,2)")
    p.add_argument("--rtol", type=float, default=1e-8, help="dynamic model's relative tolerance (default 1e-8)")
    p.add_argument("--atol", type=float, default=1e-10, help="dynamic model's absolute tolerance (default 1e-10)")
    p.add_argument("--out", metavar="DIR|TABLE", default=os.path.join("usrt-out", "envelope"),
                   help="output folder (default usrt-out/envelope) for envelope.csv, .json and .png, or the table "
                        "itself: NAME.csv or NAME.parquet (pyarrow), NAME.json and NAME.png beside it; the table is "
                        "resumed")
    p.add_argument("--plot", action="store_true", help="write envelope.png")
    add_fan_out_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no summary on stdout, no progress bar")
    return p


def linear_summary(tail, frequencies, directions_deg):
    """The small-signal modes and the |M_b| per radian of the envelope's motion
    (:func:`usrt.capability.sinusoid.pattern`) at each frequency and direction, about the
    straight command's equilibrium; or why there is none."""
    from usrt.capability.small_signal import linearize

    try:
        lin = linearize(tail)
    except (SolverError, InputError) as e:  # InputError: a tail with cable friction
        return {"error": str(e)}
    modes = lin.modes()
    response = {}
    for d in directions_deg:
        H = lin.response(frequencies, lin.taut_inputs(sinusoid.pattern(tail, math.radians(d))))
        response[f"{d:g}"] = np.linalg.norm(H[:, 3:], axis=1).tolist()
    return {"taut": [list(c) for c in lin.taut], "T0_N": lin.T0.tolist(),
            "modes": [{"frequency_hz": float(f), "damping_ratio": float(z)} for f, z in
                      zip(modes.natural_frequency_hz, modes.damping_ratio)],
            "moment_per_rad_Nm": response}


def main(argv=None):
    args = build_parser().parse_args(argv)
    with small_solves(args.blas_threads):
        return run_stoppable(PROG, lambda: _main(args, argv), f"the finished rows are in {table_file(args.out, CSV)}")


def _main(args, argv):
    from usrt.cli import Progress
    from usrt.run_trajectory import actuation_module, parameters
    from usrt.plots import require_matplotlib
    from usrt.tail import Tail

    try:
        check_fan_out(args)
        for name in ("rtol", "atol"):
            v = getattr(args, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"--{name} {v!r}: must be a finite number > 0")
        path = checked_table(args.out, CSV)
        if args.plot:
            require_matplotlib("--plot")
        p = parameters(args.params, args.springs)
        module = actuation_module(args.module, p.n_segments)
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        table = ResultTable(path, envelope_search.COLUMNS, index="cell", types=envelope_search.TYPES)
        progress = Progress(not args.quiet)
        try:
            env = envelope_search.envelope(p, module, args.frequencies, np.radians(args.directions_deg),
                                           np.radians(args.amplitudes_deg), cycles=args.cycles, rtol=args.rtol,
                                           atol=args.atol, motion=args.motion, workers=args.workers,
                                           scheduler=args.scheduler,
                                           progress=lambda done, total: progress.update("solve", done, total),
                                           table=table, blas_threads=args.blas_threads)
        finally:
            progress.close()
    except InputError as e:
        return fail(PROG, str(e))
    linear = linear_summary(Tail(p), args.frequencies, args.directions_deg)
    stem = os.path.splitext(path)[0]
    write_json(stem + ".json", {
        "command_line": shlex.join([PROG] + list(sys.argv[1:] if argv is None else argv)),
        "settings": env.settings, "parameters": {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                                                 for k, v in p.to_dict().items()},
        "springs": args.springs, "module": os.path.abspath(args.module) if args.module else None,
        "cells": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
                  for r in env.rows],
        "small_signal": linear})
    if args.plot:
        from usrt.capability.figures import envelope_figure

        envelope_figure(stem + ".png", env, linear.get("moment_per_rad_Nm"))
    failed = [r for r in env.rows if r["status"] != "ok"]
    if not args.quiet:
        print(summary_text(env, path))
    for r in failed:
        print(f"{PROG}: cell {r['frequency_hz']:g} Hz, {r['direction_deg']:g} deg failed: {r['error']}",
              file=sys.stderr)
    for r in env.rows:
        if r["status"] == "ok" and r["feasible_above_deg"]:
            print(f"{PROG}: cell {r['frequency_hz']:g} Hz, {r['direction_deg']:g} deg: feasible again at "
                  f"{r['feasible_above_deg'].replace(' ', ', ')} deg, above the limit found "
                  f"({r['amplitude_deg']:g} deg): feasibility is not monotone in amplitude there", file=sys.stderr)
    return 1 if failed else 0


def summary_text(env, out):
    lines = [f"envelope: {len(env.rows)} cells ({len(env.settings['frequencies_hz'])} frequencies x "
             f"{len(env.settings['directions_deg'])} directions) in {out}"]
    for r in env.rows:
        if r["status"] != "ok":
            continue
        a = r["amplitude_deg"]
        what = (f"{a:g} deg ({1e3 * r['cable_amplitude_m']:.3g} mm of cable), peak |M_b| "
                f"{r['peak_moment_Nm']:.3g} N m" if np.isfinite(a)
                else "no amplitude feasible")
        lines.append(f"  {r['frequency_hz']:g} Hz, {r['direction_deg']:g} deg: {what}; limited by {r['limiting']}")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
