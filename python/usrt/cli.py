"""``usrt-run``: solve a trajectory file with the kinematic, static or dynamic model and
write ``solution.csv``, ``setpoints.csv`` and ``summary.json`` into the output directory;
with ``--can``, stream the setpoints to the actuation module and write ``can_log.csv``.

Exit status: 0 on success, 2 for malformed input (nothing is written), 1 when the
solver failed on some step (the files are written, failed rows marked in ``status``) or
the CAN run failed (a drive did not come up, or the controller quick-stopped), 128 + the
signal's number (130, 143) when SIGINT or SIGTERM stopped a CAN run: every drive was
quick-stopped, ``can_log.csv`` and ``summary.json`` are written, one line says so.
"""

import argparse
import contextlib
import os
import signal
import sys
import time

import numpy as np

from usrt import _core, plots, springs
from usrt.atomic_files import write_csv, write_json
from usrt.control import ActuationModule
from usrt.control.can_bus import add_bus_arguments, bus_config
from usrt.control.interrupts import StopOnSignals
from usrt.errors import ControlError, InputError, Interrupted, SimulationError
from usrt.parameter_file import load_parameters
from usrt.trajectory_file import cable_columns, first_row_beyond_stops, joint_columns, read_trajectory

MODELS = ("kinematic", "static", "dynamic")
SPRING_CHOICES = ("zero", "vertical", "horizontal", "vertical-unconstrained", "horizontal-unconstrained", "paper")


class Progress:
    """A bar on stderr once a run has taken a second; silent when stderr is not a terminal."""

    def __init__(self, total, enabled):
        self.total, self.enabled, self.start, self.shown = total, enabled and sys.stderr.isatty(), time.time(), False

    def update(self, done):
        if not self.enabled or time.time() - self.start < 1.0:
            return
        self.shown = True
        width = 40
        filled = int(width * done / max(self.total, 1))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{self.total}")
        sys.stderr.flush()

    def close(self):
        if self.shown:
            sys.stderr.write("\n")


def build_parser():
    p = argparse.ArgumentParser(
        prog="usrt-run",
        description="Solve a USRT trajectory: joint angles or cable displacements in, shapes, "
        "cable tensions and displacements out.",
    )
    p.add_argument("--trajectory", required=True, metavar="FILE",
                   help="CSV with t (s) and phi1..phi6, theta1..theta6 (rad; *_deg in degrees) "
                   "or d1_1..d3_2 (m)")
    p.add_argument("--model", choices=MODELS, default="static",
                   help="kinematic: map q_des to cable displacements; static: solve shape and tensions "
                   "(default); dynamic: integrate the dynamic model (IDA) from the static start")
    p.add_argument("--rtol", type=float, default=1e-6, help="dynamic model: relative tolerance (default 1e-6)")
    p.add_argument("--atol", type=float, default=1e-8, help="dynamic model: absolute tolerance (default 1e-8)")
    p.add_argument("--out", metavar="DIR",
                   help="output directory (default ./usrt-out/<trajectory name>/)")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--springs", choices=SPRING_CHOICES,
                   help="extension springs k_ex: zero actuation, the vertical or horizontal actuation-minimising "
                   "design (k >= 0, or -unconstrained), or paper (the spec's defaults); overrides --params")
    p.add_argument("--module", metavar="FILE.toml",
                   help="actuation module: motor-to-cable map, spool radius (m), gear ratio, encoder counts per "
                   "revolution, torque constant (N m/A), position (counts), speed (rad/s) and torque (N m) limits, "
                   "slack_margin (m); default: six motors m1..m6 on cables 1..3 of segments 1, 2")
    p.add_argument("--plot", action="store_true",
                   help="write joint_angles.png, tensions.png, displacements.png and snapshots.png")
    p.add_argument("--snapshots", metavar="T1,T2,...",
                   help="times (s) of the 3-D views in snapshots.png (default: start, middle, end)")
    p.add_argument("--animate", metavar="OUT.gif", help="write an animation of the tail")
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
                   help="pace the cycles by the wall clock (always so without --sim; with --sim the default is "
                   "lockstep: as fast as possible and deterministic)")
    g.add_argument("--sim-fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault into the simulated module (repeatable): drop=FRACTION, silent=NODE@T, "
                   "silent-heartbeat=NODE@T, emcy=NODE@T[:overcurrent|following-error], refuse=NODE:STATE, "
                   "send-errors=T[:COUNT] (the master's bus); T in s")
    g.add_argument("--seed", type=int, default=0, help="seed of the simulated frame drops (default 0)")
    g.add_argument("--plant", action="store_true",
                   help="with --sim: the tail itself behind the drives, on elastic cables (closed loop); writes "
                   "plant.csv (achieved joint angles and tensions) and, with --plot, plant_vs_plan.png")
    g.add_argument("--cable-stiffness", type=float, default=2.0e4, metavar="N/m",
                   help="--plant: axial stiffness of each cable (default 2e4)")
    g.add_argument("--cable-damping", type=float, default=50.0, metavar="N s/m",
                   help="--plant: axial damping of each cable (default 50)")
    g.add_argument("--refuse-saturation", action="store_true",
                   help="refuse a torque feed-forward at a motor's torque limit, and quick-stop when a drive reports "
                   "its torque at the limit while streaming (the module file's [can] refuse_torque_saturation)")
    add_bus_arguments(p)
    return p


def fail(message):
    print(f"usrt-run: error: {message}", file=sys.stderr)
    return 2


def _kinematic(tail, traj):
    delta = np.array([tail.cable_displacements(q) for q in traj.q_des])
    steps = len(traj.t)
    nan_T = np.full((steps, 3, tail.n_segments), np.nan)
    return traj.q_des, nan_T, delta, [None] * steps, ["kinematic"] * steps, {}


def _static(tail, traj, progress):
    delta_des = traj.delta_des if traj.kind == "delta" else np.array([tail.cable_displacements(q) for q in traj.q_des])
    fixed = traj.taut()
    if fixed is None:
        # in chunks, each continuing from the last converged step, for the progress bar
        parts, warm = [], {}
        for start in range(0, len(traj.t), 250):
            sol = tail.static_trajectory(delta_des[start:start + 250], **warm)
            parts.append(sol)
            ok = np.nonzero(sol.converged)[0]
            if ok.size:
                s = ok[-1]
                warm = {"q0": sol.q[s], "T0": sol.T[s], "taut": sol.taut[s]}
            progress.update(start + len(sol))
        q = np.concatenate([p.q for p in parts])
        T = np.concatenate([p.T for p in parts])
        taut = [x for p in parts for x in p.taut]
        status = [x for p in parts for x in p.status]
        iterations = np.concatenate([p.iterations for p in parts])
    else:
        # two cables per segment prescribed: those are tensioned throughout
        steps = len(traj.t)
        q = np.full((steps, tail.nq), np.nan)
        T = np.full((steps, 3, tail.n_segments), np.nan)
        taut = [None] * steps
        status, iterations = [], np.zeros(steps, int)
        q0 = T0 = None
        for s in range(steps):
            r = tail.solve_static(delta_des[s], q0=q0, T0=T0, taut=fixed)
            iterations[s] = r.iterations
            if r.converged and not r.physical:
                status.append("negative_tension")
            else:
                status.append(r.status)
            if r.converged:
                q[s], T[s], taut[s] = r.q, r.T, r.taut
                q0, T0 = r.q, r.T
    delta = np.array([tail.cable_displacements(x) if np.isfinite(x).all() else np.full((3, tail.n_segments), np.nan)
                      for x in q])
    stats = {"newton_iterations_total": int(np.sum(iterations)),
             "newton_iterations_max": int(np.max(iterations))}
    return q, T, delta, taut, list(status), stats


def _dynamic(tail, traj, rtol, atol, progress):
    if traj.kind == "delta" and not traj.prescribed.all():
        raise InputError(f"{os.path.basename(traj.path)}: the dynamic model needs joint angles or all six cable columns")
    trajectory = _core.Trajectory(traj.t, q_des=traj.q_des) if traj.kind == "q" else \
        _core.Trajectory(traj.t, delta_des=traj.delta_des)
    options = _core.SimulationOptions(rtol=rtol, atol=atol)
    steps = len(traj.t)
    try:
        res, failure = tail.simulate(trajectory, traj.t, options=options,
                                     progress=lambda done, total: progress.update(done)), None
    except SimulationError as e:
        res, failure = e.partial, e
    n = len(res)
    q = np.full((steps, tail.nq), np.nan)
    T = np.full((steps, 3, tail.n_segments), np.nan)
    delta = np.full_like(T, np.nan)
    taut = list(res.taut) + [None] * (steps - n)
    q[:n], T[:n], delta[:n] = res.q, res.T, res.delta
    status = ["dynamic"] * n + ["not_reached"] * (steps - n)
    stats = dict(res.stats, switch_events=res.events)
    if failure is not None:
        stats["failure"] = {"t": failure.t, "flag": failure.flag, "message": str(failure)}
    return q, T, delta, taut, status, stats


def _fmt(v):
    return "" if not np.isfinite(v) else repr(float(v))


def _taut_text(cables):
    """A segment's taut cables as their digits: "12", "3", "0" for none (the CSV's pair columns)."""
    return "".join(str(c) for c in cables) or "0"


def main(argv=None):
    args = build_parser().parse_args(argv)
    started = time.perf_counter()
    try:
        params = load_parameters(args.params) if args.params else _core.Parameters()
        if args.springs and args.springs != "paper":
            method, _, free = args.springs.partition("-")
            params.k_ex = springs.design(params, method, constrained=not free).k
        elif args.springs == "paper":
            params.k_ex = _core.Parameters().k_ex
        tail = _core.Tail(params)
        module = ActuationModule.from_toml(args.module, params.n_segments) if args.module else \
            ActuationModule().validate(params.n_segments)
        traj = read_trajectory(args.trajectory, params.n_links, params.n_segments)
        instants = None
        if args.snapshots:
            try:
                instants = [float(x) for x in args.snapshots.split(",")]
            except ValueError:
                raise InputError(f"--snapshots {args.snapshots!r}: expected times in s, like 0,0.25,0.5") from None
            outside = [x for x in instants if not traj.t[0] <= x <= traj.t[-1]]
            if outside:
                raise InputError(f"--snapshots: {outside[0]} s is outside the trajectory "
                                 f"[{traj.t[0]}, {traj.t[-1]}] s")
        if args.plot or args.animate:
            plots.require_matplotlib("--plot" if args.plot else "--animate")
    except (InputError, ValueError) as e:
        return fail(str(e))
    if traj.kind == "q":
        over = first_row_beyond_stops(traj, params.beta_lim)
        if over is not None:
            s, joint, beta = over
            return fail(f"{os.path.basename(traj.path)}:{traj.lines[s]}: joint {joint} bends "
                        f"{np.degrees(beta):.3f} deg, beyond the stop at {np.degrees(params.beta_lim):.3f} deg")
    if args.model == "kinematic" and traj.kind != "q":
        return fail("--model kinematic needs joint-angle columns (phi1.., theta1..)")

    try:
        if args.model == "kinematic":
            q, T, delta, taut, status, stats = _kinematic(tail, traj)
        elif args.model == "static":
            progress = Progress(len(traj.t), not args.quiet)
            q, T, delta, taut, status, stats = _static(tail, traj, progress)
            progress.close()
        else:
            progress = Progress(len(traj.t), not args.quiet)
            q, T, delta, taut, status, stats = _dynamic(tail, traj, args.rtol, args.atol, progress)
            progress.close()
    except (InputError, ValueError) as e:
        return fail(str(e))
    # setpoints for the motors; a sample beyond a limit stops the run before anything is written
    solved = [s for s, st in enumerate(status) if st in ("converged", "kinematic", "dynamic")]
    setpoints = None
    try:
        ok = np.array(solved, int)
        if len(ok):
            tension = np.where(np.isfinite(T[ok]), T[ok], 0.0)  # the kinematic model has none
            setpoints = module.setpoints(traj.t[ok], delta[ok], tension, [taut[s] for s in ok],
                                         lines=[traj.lines[s] for s in ok])
    except InputError as e:
        return fail(f"{os.path.basename(traj.path)}: {e}")
    stream = None
    if args.can:
        try:
            stream = _prepare_can(args, module, tail, traj, ok, delta, T, taut)
        except InputError as e:
            return fail(str(e))
    runtime = time.perf_counter() - started

    out = args.out or os.path.join("usrt-out", traj.name)
    os.makedirs(out, exist_ok=True)
    if setpoints is not None:
        write_csv(os.path.join(out, "setpoints.csv"), setpoints.header(), list(setpoints.rows()))
    S = tail.n_segments
    tension_cols = [f"T{j}_{k}" for k in range(1, S + 1) for j in range(1, 4)]
    header = ["t"] + joint_columns(params.n_links) + tension_cols + cable_columns(S) + \
        [f"pair_{k}" for k in range(1, S + 1)] + ["status"]
    rows = []
    for s in range(len(traj.t)):
        flat_T = T[s].T.ravel()  # [segment][cable]
        flat_d = delta[s].T.ravel()
        rows.append([_fmt(traj.t[s])] + [_fmt(v) for v in q[s]] + [_fmt(v) for v in flat_T] +
                    [_fmt(v) for v in flat_d] + ([""] * S if taut[s] is None else [_taut_text(c) for c in taut[s]]) +
                    [status[s]])
    write_csv(os.path.join(out, "solution.csv"), header, rows)
    if args.export_mjcf:
        from usrt.export.solution_model import write_solution_model

        write_solution_model(os.path.join(out, "tail.xml"), params, module, traj.t, q, delta, T, taut, instants)

    failed = [s for s, st in enumerate(status) if st not in ("converged", "kinematic", "dynamic")]
    switches = []
    if "switch_events" in stats:  # the dynamic model's own event times
        switches = [{"t": e["t"], "segment": e["segment"], "from": e["from"], "to": e["to"]}
                    for e in stats.pop("switch_events")]
    else:
        for k in range(S):
            for s in range(1, len(traj.t)):
                if taut[s - 1] is not None and taut[s] is not None and taut[s - 1][k] != taut[s][k]:
                    switches.append({"t": float(traj.t[s]), "segment": k + 1, "from": taut[s - 1][k],
                                     "to": taut[s][k]})
        switches.sort(key=lambda w: w["t"])
    with np.errstate(all="ignore"):
        peak = {f"T{j + 1}_{k + 1}": (float(np.nanmax(T[:, j, k])) if np.isfinite(T[:, j, k]).any() else None)
                for k in range(S) for j in range(3)}
    summary = {
        "trajectory": os.path.abspath(traj.path),
        "model": args.model,
        "samples": len(traj.t),
        "failed_samples": len(failed),
        "first_failed_line": traj.lines[failed[0]] if failed else None,
        "solver": stats,
        "peak_tension_N": peak,
        "pair_switches": switches,
        "runtime_s": runtime,
    }
    can_failure = plant = None
    # from the CAN run's first frame to the summary, SIGINT and SIGTERM quick-stop the module
    signals = StopOnSignals(stream[0].controller, redeliver=False) if stream is not None else contextlib.nullcontext()
    with signals:
        if stream is not None:
            summary["can"], can_failure = _run_can(args, stream, out)
            plant = stream[0].plant
            if plant is not None:
                summary["can"]["plant"] = _plant_summary(stream[0], plant, tail, traj, q, T)
        write_json(os.path.join(out, "summary.json"), summary)
    if stream is not None and signals.received:
        return _interrupted(signals.received, can_failure, out, len(stream[0].controller.log) > 0, plant is not None)
    figures = []
    if args.plot or args.animate:
        title = f"{traj.name} ({args.model} model)"
        if args.plot:
            figures += plots.time_histories(os.path.join(out, ""), traj.t, q, T, delta, params, title)
            mid = traj.t[0] + 0.5 * (traj.t[-1] - traj.t[0])
            figures.append(plots.snapshots(os.path.join(out, "snapshots.png"), tail, traj.t, np.nan_to_num(q),
                                           instants or [traj.t[0], mid, traj.t[-1]], title))
        if args.animate:
            figures.append(plots.animation(args.animate, tail, traj.t, np.nan_to_num(q), title))
        if args.plot and plant is not None and stream[0].stream_reached() is not None:
            achieved_t = np.array(plant.t) - stream[0].stream_reached() + traj.t[0]
            figures.append(plots.plan_and_plant(os.path.join(out, "plant_vs_plan.png"), traj.t, q, T, achieved_t,
                                                np.array(plant.q), np.array(plant.T), params,
                                                f"{traj.name}: planned ({args.model} model) and achieved (plant)"))

    if not args.quiet:
        text = (f"{traj.name}: {len(traj.t)} samples over {traj.t[-1] - traj.t[0]:.3f} s, {args.model} model, "
                f"solved in {runtime:.3f} s.")
        if args.model != "kinematic":
            tmax = max((v for v in peak.values() if v is not None), default=float("nan"))
            text += (f" Peak cable tension {tmax:.2f} N; {len(switches)} tensioned-pair switch"
                     f"{'es' if len(switches) != 1 else ''}"
                     + (": " + ", ".join(f"segment {w['segment']} {_taut_text(w['from'])}->{_taut_text(w['to'])} "
                                         f"at t = {w['t']:.3f} s"
                                         for w in switches) if switches else "") + ".")
        if stream is not None:
            c = summary["can"]
            text += (f" CAN: {c['cycles']} cycles at {c['rate_hz']:g} Hz ({c['mode']}, bus load "
                     f"{c['bus_load_percent']:.1f} % of {c['bitrate'] / 1e3:g} kbit/s)"
                     + (f", max following error {c['max_following_error_counts']} counts"
                        if c["max_following_error_counts"] is not None else "")
                     + _saturation_text(c["torque_saturation"])
                     + (f"; stopped: {c['fault']['message']}" if c.get("fault") else "") + ".")
        text += f" Wrote {os.path.join(out, 'solution.csv')}, setpoints.csv" + \
            (", can_log.csv" if stream is not None else "") + (", plant.csv" if plant is not None else "") + \
            " and summary.json" + \
            (f" and {len(figures)} figure{'s' if len(figures) != 1 else ''}" if figures else "") + "."
        print(text)
    if failed:
        print(f"usrt-run: {len(failed)} of {len(traj.t)} samples did not solve; first at "
              f"{os.path.basename(traj.path)}:{traj.lines[failed[0]]} ({status[failed[0]]})", file=sys.stderr)
    if can_failure is not None:
        print(f"usrt-run: CAN: {can_failure}", file=sys.stderr)
    return 1 if failed or can_failure is not None else 0


def _prepare_can(args, module, tail, traj, ok, delta, T, taut):
    """The cycle-rate setpoints, the bus and the Controller: every check that can refuse
    the run (limits, bus load, the bus itself, the simulator's options) happens here,
    before anything is written."""
    from usrt.control.streaming import StreamRun

    if not args.sim and (args.sim_fault or args.seed or args.plant):
        raise InputError("--sim-fault, --seed and --plant act on the simulated module: add --sim")
    for name in ("cable_stiffness", "cable_damping"):
        v = getattr(args, name)
        if not (np.isfinite(v) and (v > 0 if name == "cable_stiffness" else v >= 0)):
            raise InputError(f"--{name.replace('_', '-')} {v}: must be a finite number "
                             f"{'> 0' if name == 'cable_stiffness' else '>= 0'}")
    if len(ok) != len(traj.t):
        raise InputError("--can needs every sample solved; fix the failing samples first")
    if args.rate is not None:
        module.can.rate_hz = args.rate
        module.can.validate()
    module.can.refuse_torque_saturation |= args.refuse_saturation
    tension = np.where(np.isfinite(T), T, 0.0)
    t, d, tt, pp = module.resample(traj.t, delta, tension, taut)
    setpoints = module.setpoints(t, d, tt, pp)
    config = bus_config(module.can, args)  # its bitrate: the bus's, the bus-load check's and the summary's
    if not args.sim:
        return StreamRun(module, setpoints, config), config
    plant = dict(tail=tail, stiffness=args.cable_stiffness, damping=args.cable_damping) if args.plant else None
    return StreamRun(module, setpoints, config, sim=True, faults=args.sim_fault, seed=args.seed, plant=plant), config


def _plant_summary(stream, plant, tail, traj, q, T):
    """Achieved against planned over the streamed window: joint angles, tensions, tail tip."""
    section = {"cable_stiffness_N_per_m": plant.plant.stiffness, "cable_damping_N_s_per_m": plant.plant.damping,
               "ida": plant.plant.stats}
    reached = stream.stream_reached()
    if reached is None:
        return section
    t = np.array(plant.t) - reached + traj.t[0]
    inside = (t >= traj.t[0] - 1e-9) & (t <= traj.t[-1] + 1e-9)
    if not inside.any():
        return section
    achieved_q = np.array(plant.q)[inside]
    planned_q = np.array([np.interp(t[inside], traj.t, q[:, i]) for i in range(q.shape[1])]).T
    achieved_T = np.array(plant.T)[inside].reshape(len(achieved_q), -1)
    planned_T = np.array([np.interp(t[inside], traj.t, col) for col in np.nan_to_num(T).reshape(len(T), -1).T]).T
    tip = lambda x: tail.kinematics(x)["disks"][-1]
    tip_error = [np.linalg.norm(tip(a) - tip(b)) for a, b in zip(achieved_q, planned_q)]
    section.update(max_joint_angle_error_rad=float(np.abs(achieved_q - planned_q).max()),
                   max_tension_error_N=float(np.abs(achieved_T - planned_T).max()),
                   max_tip_error_m=float(max(tip_error)), rms_tip_error_m=float(np.sqrt(np.mean(np.square(tip_error)))))
    return section


def _run_can(args, prepared, out):
    """Stream; returns the summary's ``can`` section and the failure (None if none)."""
    stream, config = prepared
    realtime = args.realtime or not args.sim
    c = stream.controller
    section = {"interface": config.get("interface"), "channel": config.get("channel"), "bitrate": c.load.bitrate,
               "rate_hz": 1 / c.period, "mode": "real time" if realtime else "lockstep",
               "bus_load_percent": 100 * c.load.fraction, "simulated_module": bool(args.sim)}
    failure = None
    try:
        report = stream.run(realtime=realtime, log_path=os.path.join(out, "can_log.csv"),
                            plant_path=os.path.join(out, "plant.csv"))
        failure = report.fault
        errors = [d.max_following_error for d in c.drives if d.max_following_error is not None]
        section.update(cycles=report.cycles, wall_s=report.wall_s, max_following_error_counts=max(errors, default=0))
        if realtime:
            section.update(late_cycles=report.late_cycles, skipped_slots=report.skipped_slots,
                           jitter_ms={f"p{k}": 1e3 * v for k, v in report.jitter_percentiles().items()})
    except ControlError as e:
        failure = e
        section.update(cycles=c.cycle, max_following_error_counts=None)
    finally:
        stream.close()
    section["torque_saturation"] = dict(c.saturation(), streamed_samples=len(c.positions),
                                        refused=c.settings.refuse_torque_saturation)
    section["drive_states"] = {d.motor.name: d.state_name for d in c.drives}
    if failure is not None:
        section["fault"] = {"message": str(failure), "node": getattr(failure, "node", None),
                            "reason": getattr(failure, "reason", str(failure)), "cycle": getattr(failure, "cycle", None)}
        if getattr(failure, "signal", None) is not None:
            section["fault"]["signal"] = signal.Signals(failure.signal).name
    return section, failure


def _saturation_text(saturation):
    """The stdout clause on torque saturation; empty when no sample saturated."""
    parts = []
    for key, what in (("feed_forward", "torque feed-forward"), ("torque_actual", "drive torque")):
        counts = {name: n for name, n in saturation[key].items() if n}
        if counts:
            total = saturation["streamed_samples"] * len(saturation[key])
            parts.append(f"{what} at its limit in {sum(counts.values())} of {total} streamed motor samples ("
                         + ", ".join(f"{name} {n}" for name, n in counts.items()) + ")")
    return "".join(f"; {p}" for p in parts)


def _interrupted(received, failure, out, logged, plant):
    """The one line of a CAN run stopped by a signal; the exit status 128 + its number."""
    first = received[0]
    if isinstance(failure, Interrupted):
        what = str(failure)
    else:
        what = f"{signal.Signals(first).name} after the run had " + \
            (f"stopped ({failure})" if failure is not None else "ended (the drives disabled)")
    more = f" ({len(received)} signals)" if len(received) > 1 else ""
    files = (["can_log.csv"] if logged else []) + (["plant.csv"] if plant else []) + ["summary.json"]
    print(f"usrt-run: CAN: {what}{more}; wrote " + ", ".join(files[:-1]) + (" and " if len(files) > 1 else "")
          + files[-1] + f" in {out}", file=sys.stderr)
    return 128 + first


if __name__ == "__main__":
    sys.exit(main())
