"""``usrt-can-replay``: play a CAN trace recorded by ``usrt-run --can --can-trace`` (or any
trace of this protocol python-can reads: .blf, .asc, .log candump, .csv, .trc) back into
the controller, with the setpoints of the same run -- the trajectory, model, module file
and parameters given as to ``usrt-run`` -- and write its ``can_log.csv``::

    usrt-run --trajectory sweep.csv --can -i socketcan -c can0 --can-trace run.blf
    usrt-can-replay run.blf --trajectory sweep.csv --out replay/

Exit status: 0 when the controller sent every master frame of the trace, as the trace
has it; 1 when they part ways (the first frame that differs is named) or the replayed
run failed; 2 for malformed input.
"""

import argparse
import os
import sys

from usrt.errors import ControlError, InputError

PROG = "usrt-can-replay"


def build_parser():
    from usrt.cli import version_text
    from usrt.run_trajectory import SPRING_CHOICES
    from usrt.solution import MODELS

    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0].replace("``", ""),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=version_text(PROG))
    p.add_argument("trace", metavar="TRACE", help="the CAN trace (its extension says its format)")
    p.add_argument("--trajectory", required=True, metavar="FILE", help="the trajectory the run streamed")
    p.add_argument("--model", choices=MODELS, default="static", help="the model the run solved it with")
    p.add_argument("--module", metavar="FILE.toml", help="the run's actuation module file")
    p.add_argument("--params", metavar="FILE.toml", help="the run's parameter file")
    p.add_argument("--springs", choices=SPRING_CHOICES, help="the run's extension springs")
    p.add_argument("--rtol", type=float, help="dynamic model: the run's relative tolerance")
    p.add_argument("--atol", type=float, help="dynamic model: the run's absolute tolerance")
    p.add_argument("--rate", type=float, metavar="HZ", help="the run's cycle rate (default the module file's or 250)")
    p.add_argument("-b", "--bitrate", type=int, help="the run's bitrate, for its bus-load check (default 1 Mbit/s)")
    p.add_argument("--out", metavar="DIR", help="where can_log.csv goes (default ./usrt-out/<trace name>-replay/)")
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = args.out or os.path.join("usrt-out", os.path.splitext(os.path.basename(args.trace))[0] + "-replay")
    try:
        import can

        from usrt.control.controller import Controller
        from usrt.control.heartbeat import heartbeat_cob
        from usrt.control.replay import ReplayBus, is_lockstep
        from usrt.run_trajectory import run
        from usrt.solution_stream import cycle_setpoints

        if not os.path.isfile(args.trace):
            raise InputError(f"{args.trace}: no such trace file")
        try:
            frames = list(can.LogReader(args.trace))
        except (ValueError, OSError) as e:
            raise InputError(f"{args.trace}: cannot read it as a CAN trace: {e}") from None
        if not frames:
            raise InputError(f"{args.trace}: holds no frame")
        solution = run(args.trajectory, model=args.model, params=args.params, springs=args.springs,
                       module=args.module, rtol=args.rtol, atol=args.atol)
        setpoints = cycle_setpoints(solution, args.rate)
        module = solution.module
        bus = ReplayBus(frames, sync_read=not is_lockstep(frames, 1.0 / module.can.rate_hz),
                        heartbeat=heartbeat_cob(module.can.host_node_id))
        controller = Controller(module, bus, setpoints, bitrate=args.bitrate)
        os.makedirs(out, exist_ok=True)
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    from usrt.control.replay import replay
    from usrt.csv_table import run_comments

    try:
        report, unsent, unread = replay(controller, os.path.join(out, "can_log.csv"),
                                        run_comments(solution.summary, f"replay of {os.path.basename(args.trace)}"))
    except ControlError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    mode = "real time: the SYNC read off the trace" if bus.sync_read else "lockstep"
    print(f"{PROG}: {len(frames)} frames ({mode}), {report.cycles} cycles; the controller sent the trace's "
          f"{len(bus.master) - unsent} master frames" + (f", {unsent} more in the trace" if unsent else "") +
          (f"; {unread} drive frames were not read" if unread else "") +
          (f"; the run stopped: {report.fault}" if report.fault else "") +
          f". Wrote {os.path.join(out, 'can_log.csv')}")
    return 1 if report.fault is not None or unsent else 0


if __name__ == "__main__":
    sys.exit(main())
