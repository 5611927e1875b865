"""A command whose reader stops early (``usrt-springs | head``): the rest of its output is
dropped without a traceback and the exit code says why."""

import os
import signal
import sys

EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE


def run_to_closed_pipe(run, *args):
    """``run(*args)``'s exit code, or EXIT_BROKEN_PIPE where stdout's reader has gone."""
    try:
        code = run(*args)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return code
    except BrokenPipeError:
        # nothing more to say, and nobody to say it to
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
