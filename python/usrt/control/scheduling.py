"""What a real-time run asks of the operating system while its cycles run: sleeps to
absolute deadlines on the monotonic clock, the garbage collector held off (its pauses
are milliseconds, at cycles nobody chooses), a fine timer slack and GIL switch interval
(the SYNC producer's thread must get in on time), and on request ``SCHED_FIFO`` and a
CPU affinity -- refused up front with a clear reason when the process may not have
them, never silently ignored.

:func:`sleep_until` sleeps with ``clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)``
where libc has it (Linux): the deadline does not drift by the time the sleep call itself
takes; elsewhere it falls back to ``time.sleep`` of what is left.
"""

import ctypes
import ctypes.util
import gc
import os
import sys
import time

from usrt.errors import InputError

_CLOCK_MONOTONIC, _TIMER_ABSTIME, _PR_SET_TIMERSLACK, _PR_GET_TIMERSLACK = 1, 1, 29, 30
TIMER_SLACK_NS = 1000   # the kernel's default is 50 us: a cycle's wake-up would be that late
SWITCH_INTERVAL_S = 1e-4


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _libc():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.clock_nanosleep.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.POINTER(_Timespec), ctypes.c_void_p]
        libc.prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
        return libc
    except (OSError, AttributeError):
        return None


_LIBC = _libc()


def sleep_until(deadline, clock=time.monotonic):
    """Sleep until ``clock()`` (time.monotonic: CLOCK_MONOTONIC) reaches ``deadline``.
    A signal ends the sleep early so that its Python handler runs; the loop goes back to
    sleep until the deadline."""
    if _LIBC is None or clock is not time.monotonic:
        left = deadline - clock()
        if left > 0:
            time.sleep(left)
        return
    ts = _Timespec(int(deadline), int((deadline % 1.0) * 1e9))
    while clock() < deadline:
        _LIBC.clock_nanosleep(_CLOCK_MONOTONIC, _TIMER_ABSTIME, ctypes.byref(ts), None)  # ctypes drops the GIL


def check_realtime(priority=None, cpus=None):
    """:raises InputError: naming the option and why, when ``priority`` (SCHED_FIFO) or
    ``cpus`` (affinity) cannot be had by this process; it tries each and puts it back."""
    if priority is not None:
        if not hasattr(os, "sched_setscheduler"):
            raise InputError(f"--rt-priority {priority}: this platform has no SCHED_FIFO (os.sched_setscheduler)")
        low, high = os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(os.SCHED_FIFO)
        if not (isinstance(priority, int) and low <= priority <= high):
            raise InputError(f"--rt-priority {priority}: SCHED_FIFO priorities are {low}..{high}")
        policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except PermissionError:
            raise InputError(f"--rt-priority {priority}: this process may not use SCHED_FIFO (it needs CAP_SYS_NICE, "
                             f"or an RLIMIT_RTPRIO of at least {priority}: ulimit -r {priority})") from None
        os.sched_setscheduler(0, policy, param)
    if cpus is not None:
        if not hasattr(os, "sched_setaffinity"):
            raise InputError("--rt-cpus: this platform has no CPU affinity (os.sched_setaffinity)")
        allowed = os.sched_getaffinity(0)
        outside = sorted(set(cpus) - allowed)
        if not cpus or outside:
            raise InputError(f"--rt-cpus {','.join(map(str, cpus))}: "
                             + (f"CPU {outside[0]} is not one this process may run on ({', '.join(map(str, sorted(allowed)))})"
                                if outside else "no CPU given"))


class RealtimeScheduling:
    """While it lasts: the garbage collector frozen and off, the timer slack and the GIL
    switch interval fine, and with ``priority`` SCHED_FIFO at it, with ``cpus`` the
    calling thread (and threads it starts, such as the SYNC producer's) on those CPUs.
    Everything is put back on exit. Call :func:`check_realtime` first for a clear
    refusal; here a refusal raises the OS's error."""

    def __init__(self, priority=None, cpus=None):
        self.priority, self.cpus = priority, None if cpus is None else set(cpus)
        self._undo = []

    def __enter__(self):
        try:
            self._hold_gc()
            if _LIBC is not None:
                slack = _LIBC.prctl(_PR_GET_TIMERSLACK, 0, 0, 0, 0)
                if slack >= 0 and _LIBC.prctl(_PR_SET_TIMERSLACK, TIMER_SLACK_NS, 0, 0, 0) == 0:
                    self._undo.append(lambda: _LIBC.prctl(_PR_SET_TIMERSLACK, slack, 0, 0, 0))
            interval = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, SWITCH_INTERVAL_S))
            self._undo.append(lambda: sys.setswitchinterval(interval))
            if self.cpus is not None:
                allowed = os.sched_getaffinity(0)
                os.sched_setaffinity(0, self.cpus)
                self._undo.append(lambda: os.sched_setaffinity(0, allowed))
            if self.priority is not None:
                policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.priority))
                self._undo.append(lambda: os.sched_setscheduler(0, policy, param))
        except BaseException:
            self.__exit__()
            raise
        return self

    def _hold_gc(self):
        collecting = gc.isenabled()
        gc.collect()
        gc.freeze()   # what exists now is never scanned again while the cycles run
        gc.disable()

        def undo():
            gc.unfreeze()
            if collecting:
                gc.enable()
        self._undo.append(undo)

    def __exit__(self, *exc):
        while self._undo:
            self._undo.pop()()
        return False
