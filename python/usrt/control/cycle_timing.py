"""Where a run's cycles spend their time, and how well they kept the SYNC's: the figures
of ``summary.json``'s ``can.timing`` and of ``can_timing.png``.

Per cycle the runner records how late it woke against its deadline and how long its
work took -- the controller's ``step()``, the simulated module's poll and advance, the
callbacks -- into arrays allocated up front (grown by doubling, which the cycles
almost never reach), so that recording allocates nothing a cycle. The SYNC side comes
from the controller: when each SYNC went out, and per drive the windows its RPDO
missed (:meth:`usrt.control.controller.Controller._on_sync`).
"""

import numpy as np

PARTS = ("controller", "module", "callbacks")
HISTOGRAM_BINS = 40


def _percentiles_us(values):
    if len(values) == 0:
        return {"p50": None, "p99": None, "max": None}
    v = 1e6 * np.asarray(values)
    return {"p50": float(np.percentile(v, 50)), "p99": float(np.percentile(v, 99)), "max": float(v.max())}


def _histogram_us(values, top=None):
    if len(values) == 0:
        return {"edges_us": [], "counts": []}
    v = 1e6 * np.asarray(values)
    counts, edges = np.histogram(v, bins=HISTOGRAM_BINS, range=(0.0, max(top or 0.0, float(v.max())) or 1.0))
    return {"edges_us": [float(e) for e in edges], "counts": [int(c) for c in counts]}


class CycleTiming:
    """``source``: what produced the SYNC (:data:`usrt.control.sync.KERNEL`, ``THREAD``,
    or the controller itself in lockstep); ``offset``: how long after each SYNC a
    real-time cycle is due (0 in lockstep)."""

    def __init__(self, period, source, offset=0.0, capacity=4096):
        self.period, self.source, self.offset = period, source, offset
        self.sync_caught_up = 0       # SYNCs the producer's thread would have sent in a burst after a stall
        self.count = 0
        self.skipped_slots = 0        # SYNC periods in which no cycle ran at all (the loop was that late)
        self.late = np.empty(capacity)                    # s, woke after the deadline
        self.work = np.empty((len(PARTS), capacity))      # s, per part
        self.priority = self.cpus = None

    def record(self, late, controller, module, callbacks):
        k = self.count
        if k == self.late.shape[0]:
            self.late = np.concatenate([self.late, np.empty(k)])
            self.work = np.concatenate([self.work, np.empty_like(self.work)], axis=1)
        self.late[k] = late
        w = self.work
        w[0, k], w[1, k], w[2, k] = controller, module, callbacks
        self.count = k + 1

    def work_s(self):
        """The whole work of each cycle, s."""
        return self.work[:, :self.count].sum(axis=0)

    def sync_intervals_s(self, controller):
        return np.diff(np.frombuffer(controller.sync_times, dtype=float)) if len(controller.sync_times) else \
            np.zeros(0)

    def series(self, controller):
        """The raw figures :func:`usrt.plots.can_timing` draws."""
        return {"period": self.period, "source": self.source, "offset": self.offset,
                "sync_intervals": self.sync_intervals_s(controller), "work": self.work_s(),
                "late": self.late[:self.count].copy(), "syncs": controller.syncs,
                "missed": {d.motor.name: d.missed_windows for d in controller.drives}}

    def summary(self, controller):
        """The ``can.timing`` section: SYNC period (the median interval) and jitter
        (|interval - period|), the
        windows missed per motor (and their share of the SYNCs after the first RPDO),
        slots skipped, the loop's wake-up latency and its work per cycle (p50/p99/max),
        the median of each part, and histograms of the SYNC intervals and the work."""
        n = self.count
        intervals = self.sync_intervals_s(controller)
        jitter = np.abs(intervals - self.period)
        work = self.work_s()
        syncs = controller.syncs
        windows = max(1, syncs - 1)  # the first SYNC has no window before it
        missed = {d.motor.name: d.missed_windows for d in controller.drives}
        return {
            "sync_source": self.source,
            "rt_priority": self.priority, "cpus": self.cpus,
            "cycles": n, "syncs": syncs,
            # the median: a stall of the producer is one long interval, not a longer period
            "sync_period_us": float(1e6 * np.median(intervals)) if len(intervals) else None,
            "sync_jitter_us": _percentiles_us(jitter),
            "missed_windows": missed,
            "missed_windows_percent": {name: 100.0 * k / windows for name, k in missed.items()},
            "skipped_slots": self.skipped_slots,
            "sync_bursts_left_out": self.sync_caught_up,
            "cycle_offset_us": 1e6 * self.offset,
            "wake_latency_us": _percentiles_us(self.late[:n]),
            "work_us": _percentiles_us(work),
            "work_p50_us": {part: float(1e6 * np.median(self.work[i, :n])) if n else None
                            for i, part in enumerate(PARTS)},
            "histogram": {"sync_interval": _histogram_us(intervals, 2 * self.period),
                          "work": _histogram_us(work, self.period)},
        }
