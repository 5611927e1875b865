"""``usrt-view DIR``: a ``usrt-run`` output folder in 3-D in the browser, or with
``--export FILE.html`` as one page that replays it offline.

The server listens on 127.0.0.1 unless ``--host`` says otherwise and prints its URL;
Ctrl-C or SIGTERM stops it. Exit status: 0 (served, then stopped; or exported), 2 for
bad input or options -- a folder without solution.csv, a malformed file, an address
that cannot be listened on -- with a message naming it; no server is started then.
"""

import argparse
import errno
import signal
import socket
import sys
import threading

from usrt import __version__
from usrt.errors import InputError
from usrt.viewer import DEFAULT_HOST, DEFAULT_PORT

PROG = "usrt-view"


def build_parser():
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Show a usrt-run output folder in 3-D in the browser: the tail, its cables coloured by "
        "tension, springs, tip trace and body wrench, on a timeline; plant.csv beside the plan, can_log.csv's "
        "commanded against actual motor positions.")
    p.add_argument("--version", action="version", version=f"{PROG} (usrt) {__version__}")
    p.add_argument("folder", metavar="DIR", help="a usrt-run output folder (solution.csv, summary.json, ...)")
    p.add_argument("--host", default=DEFAULT_HOST, help=f"address to listen on (default {DEFAULT_HOST}: this "
                   "machine only; 0.0.0.0 lets other machines connect)")
    p.add_argument("--port", type=int, default=None,
                   help=f"port to listen on (default {DEFAULT_PORT}, or the next free one; 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser; print the URL only")
    p.add_argument("--speed", type=float, default=1.0,
                   help="playback speed, trajectory seconds per second (default 1; 0.1 shows a 0.5 s sweep in 5 s)")
    p.add_argument("--play", action="store_true", help="start playing at once")
    p.add_argument("--time", type=float, default=None, metavar="T", help="start at time T (s)")
    p.add_argument("--export", metavar="FILE.html",
                   help="write the run as one HTML page that replays offline (at --speed) and exit; no server")
    p.add_argument("--fps", type=float, default=None,
                   help="with --export: frames per second of playback (default 30; fewer for long runs)")
    return p


def fail(message):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def check_address(host, port):
    """Refuse, before anything starts, an address this machine cannot listen on, and an
    explicit port that is taken (without --port, viser moves on to the next free one)."""
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except socket.gaierror as e:
        raise InputError(f"--host {host}: {e.strerror}") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((address[0], port or 0))
        except OSError as e:
            if e.errno == errno.EADDRINUSE:
                raise InputError(f"--port {port}: in use on {host}") from None
            where = f"--host {host}" + (f" --port {port}" if port else "")
            raise InputError(f"{where}: cannot listen there ({e.strerror})") from None


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.speed > 0:
        return fail(f"--speed {args.speed:g}: expected a positive number")
    if args.fps is not None and args.export is None:
        return fail("--fps goes with --export")
    if args.fps is not None and not args.fps > 0:
        return fail(f"--fps {args.fps:g}: expected a positive number")
    if args.port is not None and not 0 <= args.port <= 65535:
        return fail(f"--port {args.port}: expected 0..65535")
    try:
        import viser  # noqa: F401
    except ImportError:
        return fail("the viewer needs viser: pip install 'usrt[viewer]'")
    from usrt.viewer.viewed_run import read_folder

    try:
        run = read_folder(args.folder)
        if args.time is not None and not run.t[0] <= args.time <= run.t[-1]:
            raise InputError(f"--time {args.time:g}: outside the run, {run.t[0]:g}..{run.t[-1]:g} s")
        if args.export is None:
            check_address(args.host, args.port)
    except (InputError, ValueError) as e:
        return fail(str(e))
    if args.export is not None:
        return _export(run, args)
    return _serve(run, args)


def _export(run, args):
    from usrt.viewer.export import DEFAULT_FPS, export_html

    try:
        frames, fps = export_html(run, args.export, speed=args.speed, fps=args.fps or DEFAULT_FPS)
    except InputError as e:
        return fail(str(e))
    except OSError as e:
        return fail(f"{args.export}: cannot be written ({e.strerror})")
    print(f"{PROG}: wrote {args.export}: {run.name}, {frames} frames at {fps:.3g} frames/s, "
          f"{args.speed:g}x; it replays offline in a browser")
    return 0


class _Stop(Exception):
    pass


def _serve(run, args):
    from usrt.viewer.app import Viewer

    def stop(_signum, _frame):
        raise _Stop

    # SIGTERM stops the server as Ctrl-C does (signals can be set in the main thread only)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, stop) if main_thread else None
    viewer = None
    try:
        viewer = Viewer(run, host=args.host, port=DEFAULT_PORT if args.port is None else args.port,
                        speed=args.speed, play=args.play)
        if args.time is not None:
            viewer.show(args.time)
        print(f"{PROG}: {run.name} at {viewer.url} (Ctrl-C stops)", flush=True)
        if not args.no_browser:
            import webbrowser

            webbrowser.open(viewer.url)
        viewer.wait()
    except (KeyboardInterrupt, _Stop):
        pass
    finally:
        if viewer is not None:
            viewer.close()
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    print(f"{PROG}: stopped", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
