"""``usrt-run``: solve a trajectory file with the kinematic, static or dynamic model
(:func:`usrt.run`) and write the run -- ``solution.csv``, ``setpoints.csv`` when every
sample solved, ``summary.json``, figures on request -- into the output folder, which
then holds that run alone; with ``--can``, stream the setpoints to the actuation module
and write ``can_log.csv`` there too.

Exit status: 0 on success, 2 for malformed input or options (nothing is written), 1 when
the solver failed on some sample (the files are written, failed rows marked in
``status``) or the CAN run failed (a drive did not come up, the controller
quick-stopped, or the ``--can-trace`` could not be written: the rest is written), 128 + the
signal's number when a signal stopped a CAN run -- SIGINT 130, SIGTERM 143, SIGHUP 129,
SIGQUIT 131 (one the process ignores, as ``nohup`` has SIGHUP, stays ignored): every drive
was stopped and disabled, ``can_log.csv`` and ``summary.json`` are written, one line says
so; 130 or 143 when SIGINT or SIGTERM stopped any other run (nothing is written: the output
folder is as it was; SIGHUP and SIGQUIT keep their default there, ending the process at
once); 141 when standard output was closed (``| head``).
"""

import argparse
import contextlib
import os
import shlex
import signal
import sys
import tempfile
import time

import numpy as np

from usrt import __version__
from usrt.atomic_files import check_output_folder, staged_folder
from usrt.closed_pipe import EXIT_BROKEN_PIPE
from usrt.control.can_bus import add_bus_arguments, bus_config
from usrt.control.interrupts import StopOnSignals
from usrt.csv_table import DEFAULT_DIGITS
from usrt.errors import InputError, Interrupted
from usrt.run_trajectory import ANGLE_ERROR_WARNING, SPRING_CHOICES, actuation_module, parameters, run
from usrt.solution import MODELS
from usrt.stop_signals import run_stoppable
from usrt.trajectory_file import read_trajectory

PROG = "usrt-run"
DEFAULT_STIFFNESS, DEFAULT_DAMPING = 2.0e4, 50.0  # --plant's cables: N/m, N s/m
DEFAULT_FPS, MAX_FPS = 20.0, 50.0  # GIF delays are hundredths of a second; viewers slow those under 20 ms


class Progress:
    """A bar on stderr once a run has taken a second, over reading, solving and writing;
    silent when stderr is not a terminal."""

    PHASES = {"read": "reading", "solve": "solving", "write": "writing"}

    def __init__(self, enabled):
        self.enabled, self.start, self.shown = enabled and sys.stderr.isatty(), time.time(), False

    def update(self, phase, done, total):
        if not self.enabled or time.time() - self.start < 1.0:
            return
        self.shown = True
        width = 40
        filled = int(width * done / max(total, 1))
        sys.stderr.write(f"\r{self.PHASES.get(phase, phase):>8} [{'#' * filled}{'.' * (width - filled)}] "
                         f"{done}/{total}   ")
        sys.stderr.flush()

    def close(self):
        if self.shown:
            sys.stderr.write("\n")
            self.shown = False


def version_text(prog):
    return f"{prog} (usrt) {__version__}"


def build_parser():
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Solve a USRT trajectory: joint angles, cable displacements or task-space targets in, shapes, "
        "cable tensions and displacements out.",
    )
    p.add_argument("--version", action="version", version=version_text(PROG))
    p.add_argument("--trajectory", required=True, metavar="FILE",
                   help="CSV with t (s) and phi1..phi6, theta1..theta6 (rad; *_deg in degrees), "
                   "d1_1..d3_2 (m), the tip target tip_x, tip_y, tip_z (m) or the segment-end directions "
                   "dir3_x..dir6_z (unit vectors); - reads standard input")
    p.add_argument("--model", choices=MODELS, default="static",
                   help="kinematic: map q_des to cable displacements; static: solve shape and tensions "
                   "(default); dynamic: integrate the dynamic model (IDA) from the static start")
    p.add_argument("--base", metavar="FILE",
                   help="CSV of the base's motion: t (s), base_x, base_y, base_z (m, world: the base frame at rest, x "
                   "up) and base_qw..base_qz (unit quaternion of R_b, world <- base) or base_roll, base_pitch, "
                   "base_yaw (rad: about the tail axis z, the lateral y, the up x; R_b = Rx(yaw) Ry(pitch) Rz(roll)); "
                   "covering the trajectory's times. The static model takes a still (tilted) base only")
    p.add_argument("--body", metavar="FILE.toml",
                   help="dynamic model: the tail on a floating body in flight (no ground): its mass (kg), inertia "
                   "(kg m^2 about its COM, base axes), com (m from o_1) and [initial] pose and twist; solution.csv "
                   "gains its pose and twist (body_x.., body_qw.., body_vx.., body_wx..)")
    p.add_argument("--rtol", type=float, help="dynamic model: relative tolerance (default 1e-6)")
    p.add_argument("--atol", type=float, help="dynamic model: absolute tolerance (default 1e-8)")
    p.add_argument("--out", metavar="DIR",
                   help="output folder (default ./usrt-out/<trajectory name>/), replaced whole by each run")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--springs", choices=SPRING_CHOICES,
                   help="extension springs k_ex: zero actuation, the vertical or horizontal actuation-minimising "
                   "design (k >= 0, or -unconstrained), or paper (the spec's defaults); overrides --params")
    p.add_argument("--module", metavar="FILE.toml",
                   help="actuation module: motor-to-cable map, spool radius (m), gear ratio, encoder counts per "
                   "revolution, torque constant (N m/A), position (counts), speed (rad/s) and torque (N m) limits, "
                   "slack_margin (m); default: six motors m1..m6 on cables 1..3 of segments 1, 2")
    p.add_argument("--digits", type=int, default=DEFAULT_DIGITS,
                   help=f"significant digits of the numbers in the CSV files (default {DEFAULT_DIGITS}; 17 "
                   "round-trips exactly)")
    p.add_argument("--plot", action="store_true",
                   help="write joint_angles.png, tensions.png, displacements.png, body_wrench.png (with --body "
                   "body.png) and snapshots.png")
    p.add_argument("--snapshots", metavar="T1,T2,...",
                   help="with --plot: times (s) of the views in snapshots.png (default: start, middle, end)")
    p.add_argument("--animate", metavar="OUT.gif", help="write an animation of the tail (GIF)")
    p.add_argument("--fps", type=float,
                   help=f"with --animate: frames per second of trajectory time, played in real time "
                   f"(default {DEFAULT_FPS:g}, at most {MAX_FPS:g})")
    p.add_argument("--quiet", action="store_true", help="no summary on stdout, no progress bar")
    p.add_argument("--export-mjcf", action="store_true",
                   help="write tail.xml: the tail as a MuJoCo model (usrt-export's) with a keyframe per --snapshots "
                   "time (default: start, middle, end) holding the solved shape")
    g = p.add_argument_group("CAN (CANopen CiA 402, cyclic synchronous position)")
    g.add_argument("--can", action="store_true",
                   help="stream the setpoints, resampled to the cycle rate, to the actuation module and write "
                   "can_log.csv (per cycle and motor: commanded, actual, following error, state)")
    g.add_argument("--sim", action="store_true",
                   help="with --can: run the simulated module (the usrt.simulated_modules entry point: firmware_sim) "
                   "in-process on the same bus, each cable loading its motor with the planned tension")
    g.add_argument("--rate", type=float, metavar="HZ", help="cycle (SYNC) rate, default the module file's or 250")
    g.add_argument("--realtime", action="store_true",
                   help="with --sim: pace the cycles by the wall clock (always so without --sim; with --sim the "
                   "default is lockstep: as fast as possible and deterministic)")
    g.add_argument("--sim-fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault into the simulated module (repeatable): drop=FRACTION, silent=NODE@T, "
                   "silent-heartbeat=NODE@T, emcy=NODE@T[:overcurrent|following-error], refuse=NODE:STATE, "
                   "sync-deaf=NODE@T, interpolation=NODE:SECONDS, boot=NODE:SECONDS, "
                   "send-errors=T[:COUNT] (the master's bus); T in s of module time")
    g.add_argument("--seed", type=int, help="seed of the simulated frame drops (default 0)")
    g.add_argument("--plant", action="store_true",
                   help="with --sim: the tail itself behind the drives, on elastic cables (closed loop); writes "
                   "plant.csv (achieved joint angles and tensions) and, with --plot, plant_vs_plan.png")
    g.add_argument("--cable-stiffness", type=float, metavar="N/m",
                   help=f"--plant: axial stiffness of each cable (default {DEFAULT_STIFFNESS:g})")
    g.add_argument("--cable-damping", type=float, metavar="N s/m",
                   help=f"--plant: axial damping of each cable (default {DEFAULT_DAMPING:g})")
    g.add_argument("--rt-priority", type=int, metavar="N",
                   help="real-time runs: the cycles at SCHED_FIFO priority N (refused, exit 2, when this process may "
                   "not have it)")
    g.add_argument("--rt-cpus", metavar="LIST",
                   help="real-time runs: the cycles (and the SYNC producer's thread) on these CPUs, e.g. 1 or 0,1")
    g.add_argument("--can-trace", metavar="FILE",
                   help="record every CAN frame into FILE with python-can's Logger, the format by its extension "
                   "(.blf, .asc, .log candump, .csv); a bare name goes into the output folder; usrt-can-replay "
                   "plays it back")
    g.add_argument("--refuse-saturation", action="store_true",
                   help="refuse a torque feed-forward at a motor's torque limit, and quick-stop when a drive reports "
                   "its torque at the limit while streaming (the module file's [can] refuse_torque_saturation)")
    g = p.add_argument_group("tracking (with --can; the module file's [control] table)")
    g.add_argument("--feedback-gain", type=float, metavar="G",
                   help="feedback on the estimated shape: the fraction, a cycle, of the cable correction the tip's "
                   "error asks for, in [0, 1] (default the module file's [control] feedback_gain, 0: open loop; "
                   "0.02 takes a hold's stretch out in about 0.3 s)")
    g.add_argument("--estimator", choices=("static", "kalman"),
                   help="the shape estimator the feedback uses: the statics on the drives' readings, or the Kalman "
                   "filter over the dynamic model (default the module file's [control] estimator, static)")
    g.add_argument("--dynamic-feed-forward", action="store_true",
                   help="stream the cable commands learnt on the dynamic model (the tail on elastic cables: [control] "
                   "cable_stiffness, or with --plant the plant's) so that its tip follows the plan, their tensions "
                   "as the torque feed-forward, instead of the static plan's")
    add_bus_arguments(p)
    return p


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


# --- the options ------------------------------------------------------------------------

BUS_OPTIONS = {"interface": "-i/--interface", "channel": "-c/--channel", "bitrate": "-b/--bitrate", "fd": "--fd",
               "data_bitrate": "--data-bitrate", "timing": "--timing", "bus_kwargs": "--bus-kwargs"}


def check_options(args):
    """Refuse options that would be silently ignored, and values out of range.

    :raises InputError: naming the option."""
    if args.plot or args.animate:
        from usrt import plots

        plots.require_matplotlib("--plot" if args.plot else "--animate")

    def given(*names):  # (0.0 == False: compare by identity)
        return [n for n in names if not any(getattr(args, n, None) is v for v in (None, False)) and
                getattr(args, n) != []]

    needs = [
        (given("sim", "rate", "refuse_saturation", "rt_priority", "rt_cpus", "can_trace", "feedback_gain", "estimator",
               "dynamic_feed_forward") +
         [n for n in BUS_OPTIONS if n in args], "--can", args.can),
        (given("realtime", "sim_fault", "seed", "plant"), "--can --sim", args.can and args.sim),
        (given("cable_stiffness", "cable_damping"), "--can --sim --plant", args.can and args.sim and args.plant),
        (given("snapshots"), "--plot or --export-mjcf", args.plot or args.export_mjcf),
        (given("fps"), "--animate", args.animate),
    ]
    for names, what, present in needs:
        if names and not present:
            shown = ", ".join(BUS_OPTIONS.get(n, "--" + n.replace("_", "-")) for n in names)
            raise InputError(f"{shown}: only with {what}, and it is missing")
    if args.body is not None and args.model != "dynamic":
        raise InputError(f"--body: the floating body needs --model dynamic (the {args.model} model does not move it)")
    if args.body is not None and args.base is not None:
        raise InputError("--body and --base: the tail rides a prescribed base or a floating body, not both")
    if args.body is not None and args.plant:
        raise InputError("--plant with --body: the plant is the tail on a fixed base; it has no floating body")
    if args.model != "dynamic" and given("rtol", "atol"):
        shown = " and ".join("--" + n for n in given("rtol", "atol"))
        raise InputError(f"{shown}: tolerances of the dynamic model; the {args.model} model has none")
    for name, low in (("rtol", 0.0), ("atol", 0.0), ("cable_stiffness", 0.0), ("rate", 0.0), ("fps", 0.0)):
        v = getattr(args, name)
        if v is not None and not (np.isfinite(v) and v > low):
            raise InputError(f"--{name.replace('_', '-')} {v}: must be a finite number > 0")
    if args.feedback_gain is not None and not (np.isfinite(args.feedback_gain) and 0 <= args.feedback_gain <= 1):
        raise InputError(f"--feedback-gain {args.feedback_gain}: must be a number in [0, 1]")
    if args.cable_damping is not None and not (np.isfinite(args.cable_damping) and args.cable_damping >= 0):
        raise InputError(f"--cable-damping {args.cable_damping}: must be a finite number >= 0")
    if args.fps is not None and args.fps > MAX_FPS:
        raise InputError(f"--fps {args.fps:g}: at most {MAX_FPS:g} (a GIF's frame delays are hundredths of a "
                         "second, and viewers slow frames shorter than 20 ms)")
    if not 1 <= args.digits <= 17:
        raise InputError(f"--digits {args.digits}: expected 1..17")
    if given("rt_priority", "rt_cpus") and args.sim and not args.realtime:
        raise InputError("--rt-priority and --rt-cpus act on the real-time cycles: with --sim, add --realtime")


def check_trace_path(path):
    """--can-trace: an extension python-can writes, a folder that exists (a bare name is
    the output folder's). :raises InputError: before anything is computed."""
    if path is None:
        return None
    from usrt.control.can_trace import TRACE_FORMATS

    ext = os.path.splitext(path)[1].lower()
    if ext not in TRACE_FORMATS:
        raise InputError(f"--can-trace {path}: the extension says the format: one of {', '.join(TRACE_FORMATS)}")
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.dirname(path) and not os.path.isdir(folder):
        raise InputError(f"--can-trace {path}: the folder {folder} does not exist")
    return path


def rt_cpus(text):
    """--rt-cpus as a list of CPU numbers (None without it)."""
    if text is None:
        return None
    try:
        return [int(c) for c in text.split(",")]
    except ValueError:
        raise InputError(f"--rt-cpus {text!r}: expected CPU numbers, like 1 or 0,1") from None


def check_animation_path(path, out):
    """Where the GIF goes (None without --animate): inside the output folder it is staged
    with the run. :raises InputError: before anything is computed."""
    if path is None:
        return None
    full = os.path.abspath(path)
    if os.path.isdir(full):
        raise InputError(f"--animate {path}: is a folder; name a .gif file")
    if not full.lower().endswith(".gif"):
        raise InputError(f"--animate {path}: only GIF animations are written (name it .gif)")
    folder = os.path.dirname(full)
    if folder == os.path.abspath(out):
        return full
    if not os.path.isdir(folder):
        raise InputError(f"--animate {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"--animate {path}: cannot write in {folder}")
    return full


def snapshot_times(text, t):
    if text is None:
        return None
    try:
        instants = [float(x) for x in text.split(",")]
    except ValueError:
        raise InputError(f"--snapshots {text!r}: expected times in s, like 0,0.25,0.5") from None
    outside = [x for x in instants if not t[0] <= x <= t[-1]]
    if outside:
        raise InputError(f"--snapshots: {outside[0]} s is outside the trajectory [{t[0]}, {t[-1]}] s")
    return instants


def prepare_stream(args, solution):
    """The prepared CAN run (every refusal happens here, before anything is written)."""
    from usrt.solution_stream import SolutionStream

    config = bus_config(solution.module.can, args)  # its bitrate: the bus's, the bus-load check's and the summary's
    plant = None
    if args.plant:
        plant = {"stiffness": args.cable_stiffness if args.cable_stiffness is not None else DEFAULT_STIFFNESS,
                 "damping": args.cable_damping if args.cable_damping is not None else DEFAULT_DAMPING}
    return SolutionStream(solution, config, sim=args.sim, faults=args.sim_fault, seed=args.seed or 0, plant=plant,
                          rate=args.rate, refuse_saturation=args.refuse_saturation, rt_priority=args.rt_priority,
                          rt_cpus=rt_cpus(args.rt_cpus), can_trace=check_trace_path(args.can_trace),
                          feedback_gain=args.feedback_gain, estimator=args.estimator,
                          dynamic_feed_forward=args.dynamic_feed_forward)


# --- the run ----------------------------------------------------------------------------

def solve(args, progress):
    """(solution, output folder, GIF path, snapshot times, prepared stream or None).

    :raises InputError: for anything refused; nothing has been written."""
    check_options(args)
    params = parameters(args.params, args.springs)
    module = actuation_module(args.module, params.n_segments)
    out = args.out or os.path.join("usrt-out", "stdin" if args.trajectory == "-" else
                                   os.path.splitext(os.path.basename(args.trajectory))[0])
    check_output_folder(out)
    gif = check_animation_path(args.animate, out)
    traj = read_trajectory(args.trajectory, params.n_links, params.n_segments,
                           progress=lambda done, total: progress.update("read", done, total), tie_off=params.tie_off)
    instants = snapshot_times(args.snapshots, traj.t)
    solution = run(traj, model=args.model, params=params, module=module, rtol=args.rtol, atol=args.atol,
                   progress=progress.update, base=args.base, body=args.body)
    solution.summary.update(springs=args.springs,
                            params_file=os.path.abspath(args.params) if args.params else None)
    solution.summary["module"]["file"] = os.path.abspath(args.module) if args.module else None
    try:
        solution.setpoints()  # a sample beyond a motor limit stops the run before anything is written
    except InputError as e:
        raise InputError(f"{traj.label}: {e}") from None
    stream = prepare_stream(args, solution) if args.can else None
    return solution, out, gif, instants, stream


def write_run(args, solution, out, gif, instants, stream, progress):
    """Write the run into ``out`` (staged, then in place); with a stream, stream it first.
    Returns (figures written, the CAN failure, the signals received)."""
    figures, can_failure = [], None
    # from the CAN run's first frame to the folder in place, the stop signals quick-stop the module
    signals = StopOnSignals(stream.controller, redeliver=False) if stream is not None else contextlib.nullcontext()
    with signals:
        with staged_folder(out) as stage:
            solution.write_into(stage, args.digits, progress=lambda done, total: progress.update("write", done, total))
            if args.export_mjcf:
                from usrt.export.solution_model import write_solution_model

                write_solution_model(os.path.join(stage, "tail.xml"), solution.params, solution.module, solution.t,
                                     solution.q, solution.delta, solution.T, solution.taut_sets, instants)
            extra = {}
            if stream is not None:
                extra["can"], can_failure = stream.run(stage, realtime=args.realtime or not args.sim)
                if stream.plant is not None:
                    extra["can"]["plant"] = stream.plant_summary()
            interrupted = stream is not None and signals.received
            if not interrupted:
                figures = write_figures(args, solution, stage, out, gif, instants, stream)
            solution.write_summary(stage, extra)
    return figures, can_failure, signals.received if stream is not None else []


def write_figures(args, solution, stage, out, gif, instants, stream):
    from usrt import plots

    figures = []
    title = f"{solution.summary['name']} ({solution.model} model)"
    if args.plot:
        figures += solution.write_figures(stage, instants)
        window = stream.plant_window() if stream is not None and stream.plant is not None else None
        if window is not None:
            figures.append(plots.plan_and_plant(os.path.join(stage, "plant_vs_plan.png"), solution, *window,
                                                f"{solution.summary['name']}: planned ({solution.model} model) "
                                                f"and achieved (plant)"))
        timing = stream.timing_series() if stream is not None else None
        if timing is not None:
            figures.append(plots.can_timing(os.path.join(stage, "can_timing.png"), timing,
                                            f"{solution.summary['name']}: CAN timing"))
    if gif is not None:
        inside = os.path.dirname(gif) == os.path.abspath(out)
        target = os.path.join(stage, os.path.basename(gif)) if inside else gif
        # rendered under a temporary name (ending .gif, as the writer wants) and renamed when whole
        fd, rendering = tempfile.mkstemp(prefix="." + os.path.basename(target) + ".", suffix=".gif",
                                         dir=os.path.dirname(target))
        os.close(fd)
        try:
            plots.animation(rendering, solution, title, fps=args.fps or DEFAULT_FPS)
            os.chmod(rendering, 0o666 & ~_umask())
            os.replace(rendering, target)
        finally:
            if os.path.exists(rendering):
                os.unlink(rendering)
        figures.append(gif)
    return figures


# --- reporting --------------------------------------------------------------------------

def _umask():
    umask = os.umask(0)
    os.umask(umask)
    return umask


def summary_text(solution, out, can, files, figures):
    s = solution.summary
    t = solution.t
    text = (f"{s['name']}: {len(t)} sample{'s' if len(t) != 1 else ''} over {t[-1] - t[0]:.3f} s, "
            f"{solution.model} model, "
            f"solved in {s['runtime_s']:.3f} s.")
    if solution.model != "kinematic":
        peaks = [v for v in s["peak_tension_N"].values() if v is not None]
        switches = s["pair_switches"]
        if peaks:
            text += f" Peak cable tension {max(peaks):.2f} N;"
        else:
            text += " No sample solved, so no tensions;"
        text += (f" {len(switches)} tensioned-pair switch{'es' if len(switches) != 1 else ''}"
                 + (": " + ", ".join(f"segment {w['segment']} {w['from']}->{w['to']} at t = {w['t']:.3f} s"
                                     for w in switches) if switches else "") + ".")
    wrench = s.get("body_wrench", {})
    if wrench.get("peak_force_N") is not None:
        text += (f" Peak force on the body {wrench['peak_force_N']:.2f} N at t = {wrench['peak_force_t']:.3f} s, "
                 f"moment {wrench['peak_moment_Nm']:.3f} N m at t = {wrench['peak_moment_t']:.3f} s.")
    body = s.get("body")
    if body is not None and body["start"] is not None:
        a, b = body["start"], body["end"]
        text += (f" Floating body: roll {np.degrees(a['rpy_rad'][0]):.1f} -> {np.degrees(b['rpy_rad'][0]):.1f} deg, "
                 f"tilt {np.degrees(a['tilt_rad']):.1f} -> {np.degrees(b['tilt_rad']):.1f} deg by t = {b['t']:.3f} s.")
    if can is not None:
        text += (f" CAN: {can['cycles']} cycles at {can['rate_hz']:g} Hz ({can['mode']}, bus load "
                 f"{can['bus_load_percent']:.1f} % of {can['bitrate'] / 1e3:g} kbit/s)"
                 + (f", max following error {can['max_following_error_counts']} counts"
                    if can["max_following_error_counts"] is not None else "")
                 + saturation_text(can["torque_saturation"])
                 + (f"; stopped: {can['fault']['message']}" if can.get("fault") else "") + ".")
    order = ["solution.csv", "setpoints.csv", "can_log.csv", "plant.csv"]
    shown = sorted((f for f in files if f != "summary.json" and not f.endswith((".png", ".gif"))),
                   key=lambda f: (order.index(f) if f in order else len(order), f))
    text += f" Wrote {os.path.join(out, shown[0]) if shown else out}" + "".join(f", {f}" for f in shown[1:]) + \
        " and summary.json" + (f" and {len(figures)} figure{'s' if len(figures) != 1 else ''}" if figures else "") + "."
    return text


def saturation_text(saturation):
    """The stdout clause on torque saturation; empty when no sample saturated."""
    parts = []
    for key, what in (("feed_forward", "torque feed-forward"), ("torque_actual", "drive torque")):
        counts = {name: n for name, n in saturation[key].items() if n}
        if counts:
            total = saturation["streamed_samples"] * len(saturation[key])
            parts.append(f"{what} at its limit in {sum(counts.values())} of {total} streamed motor samples ("
                         + ", ".join(f"{name} {n}" for name, n in counts.items()) + ")")
    return "".join(f"; {p}" for p in parts)


def notes(solution):
    """stderr lines on what the run did not do as asked."""
    lines = []
    s = solution.summary
    failed = solution.failed
    label = os.path.basename(s["trajectory"]) if s["trajectory"] != "-" else "<stdin>"
    if len(failed):
        lines.append(f"{PROG}: {len(failed)} of {len(solution)} samples did not solve; first at "
                     f"{label}:{solution.lines[failed[0]]} ({solution.status[failed[0]]})")
        failure = s["solver"].get("failure")
        if failure:
            lines.append(f"{PROG}: the dynamic model stopped: {failure['message']}")
        lines.append(f"{PROG}: setpoints.csv not written: the motors are only sent a trajectory solved throughout")
    error = s.get("angle_error_rad")
    if error and error["max"] > ANGLE_ERROR_WARNING:
        why = ("the cables' displacements for those angles hold another shape against the tail's loads"
               if solution.model == "static" else "the dynamic model's tracking error")
        lines.append(f"{PROG}: warning: the solved shape is up to {error['max']:.4g} rad "
                     f"({np.degrees(error['max']):.3g} deg) from the commanded joint angles ({label}:{error['line']}, "
                     f"t = {error['t']:.4g} s): {why}; angle_error in solution.csv has it per sample")
    lines += [f"{PROG}: warning: {w}" for w in s.get("input_warnings", [])]
    task = s.get("task")
    if task and task["unreachable_spans"]:
        spans = task["unreachable_spans"]
        first = spans[0]
        lines.append(f"{PROG}: warning: the {task['kind']} target is out of reach at "
                     f"{sum(x['samples'] for x in spans)} samples in {len(spans)} span(s), first {label}:"
                     f"{first['first_line']}..{first['last_line']} (t = {first['t_begin']:.4g}..{first['t_end']:.4g} s, "
                     f"up to {first['max_task_error']:.4g} {task['unit']} away): solved as the nearest reachable "
                     f"shape; task_error in solution.csv has it per sample")
    for what, why in s.get("can", {}).get("faults_not_reached", {}).items():
        lines.append(f"{PROG}: warning: --sim-fault: {what} never happened: {why}")
    lines += host_loss_warnings(s.get("can", {}))
    return lines


def host_loss_warnings(can_section):
    """The drives a master that hangs or dies would leave enabled: those that took no
    heartbeat consumer and abort connection option (0x1016, 0x6007); of them, those with
    the SYNC loss timeout (0x2100) stop when the process dies, not when it hangs (the
    kernel's broadcast manager goes on sending its SYNC)."""
    sync_watch = can_section.get("sync_loss_monitored", {})
    lines = []
    for with_sync, when in ((False, "hang or die (SIGKILL, power loss)"),
                            (True, "hang (on SocketCAN the kernel goes on sending its SYNC: the SYNC loss timeout "
                                   "0x2100 acts only when it dies)")):
        nodes = [node for node, on in can_section.get("host_loss_monitored", {}).items()
                 if not on and sync_watch.get(node, False) == with_sync]
        if nodes:
            many = len(nodes) > 1
            lines.append(f"{PROG}: warning: drive{'s' if many else ''} {', '.join(nodes)} took no heartbeat consumer "
                         f"and abort connection option (0x1016, 0x6007): should this process {when}, "
                         f"{'they stay' if many else 'it stays'} enabled, holding the last target, until powered "
                         f"down; give {'them' if many else 'it'} a watchdog of {'their' if many else 'its'} own")
    return lines


def interrupted_line(received, failure, out, files):
    """The one line of a CAN run stopped by a signal."""
    first = received[0]
    if isinstance(failure, Interrupted):
        what = str(failure)
    else:
        what = f"{signal.Signals(first).name} after the run had " + \
            (f"stopped ({failure})" if failure is not None else "ended (the drives disabled)")
    more = f" ({len(received)} signals)" if len(received) > 1 else ""
    shown = [f for f in ("can_log.csv", "plant.csv") if f in files] + ["summary.json"]
    return (f"{PROG}: CAN: {what}{more}; wrote " + ", ".join(shown[:-1]) + (" and " if len(shown) > 1 else "")
            + shown[-1] + f" in {out}")


def main(argv=None):
    args = build_parser().parse_args(argv)
    return run_stoppable(PROG, lambda: _main(args, argv), "the output folder is as it was")


def _main(args, argv):
    progress = Progress(not args.quiet)
    try:
        try:
            solution, out, gif, instants, stream = solve(args, progress)
        except InputError as e:
            progress.close()
            return fail(str(e))
        try:
            solution.summary["command_line"] = shlex.join([PROG] + list(sys.argv[1:] if argv is None else argv))
            figures, can_failure, received = write_run(args, solution, out, gif, instants, stream, progress)
        except InputError as e:
            progress.close()
            return fail(str(e))
        finally:
            if stream is not None:  # (however the run ended: the buses and the simulated module shut)
                stream.close()
        progress.close()
        files = solution.summary["files"]
        if received:
            print(interrupted_line(received, can_failure, out, files), file=sys.stderr)
            return 128 + received[0]
        if not args.quiet:
            print(summary_text(solution, out, solution.summary.get("can"), files, figures))
        for line in notes(solution):
            print(line, file=sys.stderr)
        if can_failure is not None:
            print(f"{PROG}: CAN: {can_failure}", file=sys.stderr)
        trace = (solution.summary.get("can") or {}).get("trace") or {}
        if "error" in trace and str(can_failure) != trace["error"]:  # behind another failure: said too
            print(f"{PROG}: CAN: {trace['error']}", file=sys.stderr)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return 1 if len(solution.failed) or can_failure is not None else 0
    except BrokenPipeError:
        # stdout closed by the reader (| head): nothing more to say, and nobody to say it to
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
