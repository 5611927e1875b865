"""SIGINT and SIGTERM ending a command's work: SIGTERM unwinds like Ctrl-C (staged files
are removed on the way out), and either one ends the command with one line saying what is
kept, and 128 + the signal's number. (A CAN run handles both itself: usrt.control.interrupts.)"""

import signal
import sys
import threading


class Terminated(BaseException):
    """SIGTERM in the main thread: a BaseException, as KeyboardInterrupt is, so that no
    ``except Exception`` (a run recorded as failed, say) takes it for an error of the work."""


def _terminate(signum, frame):
    raise Terminated()


def run_stoppable(prog, body, kept):
    """body(); stopped by SIGINT or SIGTERM, one line "PROG: SIGINT: stopped; ``kept``" on
    stderr and 128 + the signal's number."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main else None
    try:
        return body()
    except (KeyboardInterrupt, Terminated) as e:
        signum = signal.SIGINT if isinstance(e, KeyboardInterrupt) else signal.SIGTERM
        print(f"{prog}: {signal.Signals(signum).name}: stopped; {kept}", file=sys.stderr)
        return 128 + signum
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
