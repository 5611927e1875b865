"""usrt._core.SyncWindow, how a simulated drive judges the SYNC's period, against the rule
worked out here interval by interval."""

import pytest

from usrt._core import SyncWindow

P = 0.004


def feed(window, intervals, synchronised):
    states = []
    for x in intervals:
        synchronised = window.take(x * P, P, synchronised)
        states.append(synchronised)
    return states


def test_locks_on_with_most_of_the_window_on_time():
    """On time within 10 %: the fifth on-time interval of eight is the majority."""
    w = SyncWindow()
    assert SyncWindow.SIZE == 8 and SyncWindow.TOLERANCE == pytest.approx(0.10)
    assert feed(w, [1.0, 1.09, 0.91, 1.0], False) == [False] * 4
    assert feed(w, [1.0], False) == [True]
    w.clear()
    assert len(w) == 0 and w.median() is None
    assert feed(w, [1.2, 1.0, 1.0, 1.0, 1.0], False) == [False] * 5  # the late one does not count


def test_a_full_window_whose_median_is_the_period_locks_on():
    """Half of the window on time is no majority; but the full window's upper median is
    the period (a jittery producer: 0.8 and 1.2 periods between), and locks it on."""
    w = SyncWindow()
    assert feed(w, [0.8, 1.2] * 4, False) == [False] * 8  # none on time, the median 1.2 periods
    w.clear()
    assert feed(w, [0.8, 1.2, 0.8, 1.2, 1.0, 1.0, 1.0], False) == [False] * 7  # not full
    assert feed(w, [1.0], False) == [True]  # 4 of 8 on time; sorted [.8 .8 1 1 1 1 1.2 1.2][4] = 1
    assert w.full and w.median() == pytest.approx(P)


def test_lets_go_only_when_none_is_on_time_and_the_mean_is_off():
    w = SyncWindow()
    feed(w, [1.0] * 8, False)
    assert feed(w, [0.7, 1.3] * 4, True) == [True] * 8  # none on time, the mean is the period
    w.clear()
    feed(w, [1.0] * 8, False)
    assert feed(w, [1.3] * 8, True) == [True] * 7 + [False]  # the last on-time interval leaves at the eighth


def test_the_median_is_the_upper_one_of_what_is_held():
    w = SyncWindow()
    for x in (3.0, 1.0, 2.0):
        w.take(x * P, P, False)
    assert w.median() == pytest.approx(2.0 * P)
    w.take(4.0 * P, P, False)
    assert w.median() == pytest.approx(3.0 * P)
    for x in (5.0, 6.0, 7.0, 8.0, 9.0):  # the ninth: 3.0, the oldest, leaves
        w.take(x * P, P, False)
    assert len(w) == 8 and w.median() == pytest.approx(6.0 * P)  # 1, 2, 4..9 held: sorted[4] = 6


def test_the_oldest_leaves_a_full_window():
    """Which one a ninth interval pushes out, told by the medians that follow: the oldest
    gives 5, 9, 1; the smallest would give 5, 9, 9, the largest 5, 5, 1, the newest 5, 9, 5."""
    w = SyncWindow()
    for x in (5.0, 9.0, 9.0, 9.0, 1.0, 1.0, 1.0, 1.0):
        w.take(x * P, P, False)
    assert w.full and w.median() == pytest.approx(5.0 * P)  # sorted 1 1 1 1 5 9 9 9
    w.take(9.0 * P, P, False)  # 5 leaves: 9 9 9 1 1 1 1 9
    assert len(w) == 8 and w.median() == pytest.approx(9.0 * P)
    w.take(1.0 * P, P, False)  # a 9 leaves: 9 9 1 1 1 1 9 1
    assert len(w) == 8 and w.median() == pytest.approx(1.0 * P)
