"""SIGINT, SIGTERM, SIGHUP and SIGQUIT while the drives are driven: a request to stop,
never an exception.

Python turns SIGINT into a KeyboardInterrupt raised between any two bytecodes -- in the
middle of a cycle's frames -- and the default of the others ends the process on the spot
(SIGHUP: the terminal or the ssh session that ran the command closed; SIGQUIT: Ctrl-\\):
either way every drive is left enabled. Inside ``with StopOnSignals(controller)`` these
signals, however often they come, only ask the controller to quick-stop at its next cycle
(``controller.request_stop``). When the block ends the previous handlers are back and
each signal received is handed to them in turn: Ctrl-C then raises KeyboardInterrupt,
the others' default ends the process. Nested blocks pass the signals outwards one layer at
a time, so each layer finishes (the quick stop, the log, the summary) before the signal
takes its usual effect; ``redeliver=False`` keeps them for the caller to act on
(``received``). A signal the process ignores (``SIG_IGN``: ``nohup`` sets it for SIGHUP)
is left ignored: whoever started the process chose that it should not stop it. Outside
the main thread, where Python cannot set handlers, the block does nothing.
"""

import signal
import threading

# (SIGHUP and SIGQUIT where the platform has them)
SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT") if hasattr(signal, name))


class StopOnSignals:
    def __init__(self, controller, signals=SIGNALS, redeliver=True):
        self.controller, self.signals, self.redeliver = controller, signals, redeliver
        self.received = []   # signal numbers, in the order they came
        self._previous = {}

    def _handle(self, signum, frame):
        self.received.append(signum)
        self.controller.request_stop(signal.Signals(signum).name, signum)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in self.signals:
                previous = signal.getsignal(s)
                # None: a handler set outside Python, which cannot be put back
                if previous is not None and previous != signal.SIG_IGN:
                    self._previous[s] = previous
                    signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc):
        for s, previous in self._previous.items():
            signal.signal(s, previous)
        if self.redeliver:
            for signum in self.received:
                previous = self._previous.get(signum)
                if callable(previous):
                    previous(signum, None)
                elif previous == signal.SIG_DFL:
                    signal.raise_signal(signum)
        return False
