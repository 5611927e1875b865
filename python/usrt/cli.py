"""``usrt-run``: solve a trajectory file with the kinematic, static or dynamic model and
write ``solution.csv`` and ``summary.json`` into the output directory.

Exit status: 0 on success, 2 for malformed input (nothing is written), 1 when the
solver failed on some step (the files are written, failed rows marked in ``status``).
"""

import argparse
import os
import sys
import time

import numpy as np

from usrt import _core
from usrt.atomic_files import write_csv, write_json
from usrt.errors import InputError, SimulationError
from usrt.parameter_file import load_parameters
from usrt.trajectory_file import cable_columns, first_row_beyond_stops, joint_columns, read_trajectory

MODELS = ("kinematic", "static", "dynamic")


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
    p.add_argument("--quiet", action="store_true", help="no summary on stdout")
    return p


def fail(message):
    print(f"usrt-run: error: {message}", file=sys.stderr)
    return 2


def _kinematic(tail, traj):
    delta = np.array([tail.cable_displacements(q) for q in traj.q_des])
    steps = len(traj.t)
    nan_T = np.full((steps, 3, tail.n_segments), np.nan)
    return traj.q_des, nan_T, delta, np.full((steps, tail.n_segments), -1), ["kinematic"] * steps, {}


def _static(tail, traj):
    delta_des = traj.delta_des if traj.kind == "delta" else np.array([tail.cable_displacements(q) for q in traj.q_des])
    pairs = traj.pairs()
    if pairs is None:
        sol = tail.static_trajectory(delta_des)
        q, T, pair_codes, status = sol.q, sol.T, sol.pairs, sol.status
        iterations = sol.iterations
    else:
        # two cables per segment prescribed: those are tensioned throughout
        steps = len(traj.t)
        q = np.full((steps, tail.nq), np.nan)
        T = np.full((steps, 3, tail.n_segments), np.nan)
        pair_codes = np.full((steps, tail.n_segments), -1)
        status, iterations = [], np.zeros(steps, int)
        q0 = T0 = None
        for s in range(steps):
            r = tail.solve_static(delta_des[s], q0=q0, T0=T0, pairs=pairs)
            iterations[s] = r.iterations
            if r.converged and not r.physical:
                status.append("negative_tension")
            else:
                status.append(r.status)
            if r.converged:
                q[s], T[s], pair_codes[s] = r.q, r.T, r.pairs
                q0, T0 = r.q, r.T
    delta = np.array([tail.cable_displacements(x) if np.isfinite(x).all() else np.full((3, tail.n_segments), np.nan)
                      for x in q])
    stats = {"newton_iterations_total": int(np.sum(iterations)),
             "newton_iterations_max": int(np.max(iterations))}
    return q, T, delta, pair_codes, list(status), stats


def _dynamic(tail, traj, rtol, atol):
    if traj.kind == "delta" and not traj.prescribed.all():
        raise InputError(f"{os.path.basename(traj.path)}: the dynamic model needs joint angles or all six cable columns")
    trajectory = _core.Trajectory(traj.t, q_des=traj.q_des) if traj.kind == "q" else \
        _core.Trajectory(traj.t, delta_des=traj.delta_des)
    options = _core.SimulationOptions(rtol=rtol, atol=atol)
    steps = len(traj.t)
    try:
        res, failure = tail.simulate(trajectory, traj.t, options=options), None
    except SimulationError as e:
        res, failure = e.partial, e
    n = len(res)
    q = np.full((steps, tail.nq), np.nan)
    T = np.full((steps, 3, tail.n_segments), np.nan)
    delta = np.full_like(T, np.nan)
    pairs = np.full((steps, tail.n_segments), -1)
    q[:n], T[:n], delta[:n], pairs[:n] = res.q, res.T, res.delta, res.pairs
    status = ["dynamic"] * n + ["not_reached"] * (steps - n)
    stats = dict(res.stats, switch_events=res.events)
    if failure is not None:
        stats["failure"] = {"t": failure.t, "flag": failure.flag, "message": str(failure)}
    return q, T, delta, pairs, status, stats


def _fmt(v):
    return "" if not np.isfinite(v) else repr(float(v))


def main(argv=None):
    args = build_parser().parse_args(argv)
    started = time.perf_counter()
    try:
        params = load_parameters(args.params) if args.params else _core.Parameters()
        tail = _core.Tail(params)
        traj = read_trajectory(args.trajectory, params.n_links, params.n_segments)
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
            q, T, delta, pair_codes, status, stats = _kinematic(tail, traj)
        elif args.model == "static":
            q, T, delta, pair_codes, status, stats = _static(tail, traj)
        else:
            q, T, delta, pair_codes, status, stats = _dynamic(tail, traj, args.rtol, args.atol)
    except (InputError, ValueError) as e:
        return fail(str(e))
    runtime = time.perf_counter() - started

    out = args.out or os.path.join("usrt-out", traj.name)
    os.makedirs(out, exist_ok=True)
    S = tail.n_segments
    tension_cols = [f"T{j}_{k}" for k in range(1, S + 1) for j in range(1, 4)]
    header = ["t"] + joint_columns(params.n_links) + tension_cols + cable_columns(S) + \
        [f"pair_{k}" for k in range(1, S + 1)] + ["status"]
    rows = []
    for s in range(len(traj.t)):
        flat_T = T[s].T.ravel()  # [segment][cable]
        flat_d = delta[s].T.ravel()
        rows.append([_fmt(traj.t[s])] + [_fmt(v) for v in q[s]] + [_fmt(v) for v in flat_T] +
                    [_fmt(v) for v in flat_d] + [str(c) if c >= 0 else "" for c in pair_codes[s]] + [status[s]])
    write_csv(os.path.join(out, "solution.csv"), header, rows)

    failed = [s for s, st in enumerate(status) if st not in ("converged", "kinematic", "dynamic")]
    switches = []
    if "switch_events" in stats:  # the dynamic model's own event times
        switches = [{"t": e["t"], "segment": e["segment"], "from": e["from"], "to": e["to"]}
                    for e in stats.pop("switch_events")]
    else:
        for k in range(S):
            for s in range(1, len(traj.t)):
                a, b = pair_codes[s - 1, k], pair_codes[s, k]
                if a >= 0 and b >= 0 and a != b:
                    switches.append({"t": float(traj.t[s]), "segment": k + 1, "from": int(a), "to": int(b)})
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
    write_json(os.path.join(out, "summary.json"), summary)

    if not args.quiet:
        text = (f"{traj.name}: {len(traj.t)} samples over {traj.t[-1] - traj.t[0]:.3f} s, {args.model} model, "
                f"solved in {runtime:.3f} s.")
        if args.model != "kinematic":
            tmax = max((v for v in peak.values() if v is not None), default=float("nan"))
            text += (f" Peak cable tension {tmax:.2f} N; {len(switches)} tensioned-pair switch"
                     f"{'es' if len(switches) != 1 else ''}"
                     + (": " + ", ".join(f"segment {w['segment']} {w['from']}->{w['to']} at t = {w['t']:.3f} s"
                                         for w in switches) if switches else "") + ".")
        text += f" Wrote {os.path.join(out, 'solution.csv')} and summary.json."
        print(text)
    if failed:
        print(f"usrt-run: {len(failed)} of {len(traj.t)} samples did not solve; first at "
              f"{os.path.basename(traj.path)}:{traj.lines[failed[0]]} ({status[failed[0]]})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
