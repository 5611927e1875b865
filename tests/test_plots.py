"""The figures show what the run did: no line through a failed sample, failures marked,
every pose inside its axes, and a word where there is nothing to plot."""

import os

import matplotlib
import numpy as np
import pytest

import usrt
from helpers import EXAMPLES
from usrt import plots

matplotlib.use("Agg")
SWEEP = os.path.join(EXAMPLES, "sweep.csv")


@pytest.fixture
def figures(monkeypatch):
    """Every figure saved, kept open for inspection."""
    from matplotlib.figure import Figure

    saved = []
    real = Figure.savefig

    def keep(self, path, *a, **k):
        saved.append((os.path.basename(str(path)), self))
        return real(self, path, *a, **k)

    monkeypatch.setattr(Figure, "savefig", keep)
    monkeypatch.setattr(plots._pyplot(), "close", lambda fig=None: None)
    yield saved
    import matplotlib.pyplot as plt

    plt.close("all")


def with_failures(sol, samples):
    """The solution with ``samples`` marked failed, as the solver leaves them (NaN)."""
    sol.status[samples] = "max_iterations"
    for name in ("q", "T", "delta", "tip", "body_wrench"):
        getattr(sol, name)[samples] = np.nan
    return sol


def test_failed_samples_are_gaps_and_shaded_in_every_time_plot(tmp_path, figures):
    sol = with_failures(usrt.run(SWEEP), slice(300, 501))
    plots.time_histories(str(tmp_path) + "/", sol, "test")
    assert [name for name, _ in figures] == ["joint_angles.png", "tensions.png", "displacements.png",
                                             "body_wrench.png"]
    for name, fig in figures:
        for ax in fig.axes:
            for line in ax.get_lines():
                y = np.asarray(line.get_ydata(), float)
                if len(y) == 501 and line.get_linestyle() == "-":
                    # nothing drawn after the failure: no straight tail to zero or to the last value
                    assert np.isnan(y[300:]).all() and np.isfinite(y[:300]).all(), name
            spans = [p for p in ax.patches if p.get_facecolor()[0] > 0.8]  # the red shading
            assert spans, f"{name}: the failure is not marked"
            x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
            assert x0 == pytest.approx(sol.t[299]) and x1 == pytest.approx(sol.t[-1])
        assert any("201 of 501 samples did not solve" in t.get_text() for t in fig.texts), name


def test_commanded_angles_are_overlaid(tmp_path, figures):
    sol = usrt.run(SWEEP)
    plots.time_histories(str(tmp_path) + "/", sol, "test")
    ax = figures[0][1].axes[2]  # segment 1, yaw theta: the sweep's moving angles
    dashed = [np.asarray(line.get_ydata()) for line in ax.get_lines() if line.get_linestyle() == "--"]
    np.testing.assert_allclose(dashed[0], np.degrees(sol.q_des[:, 6]))


def test_a_kinematic_run_says_why_it_has_no_tensions(tmp_path, figures):
    sol = usrt.run(SWEEP, model="kinematic")
    plots.time_histories(str(tmp_path) + "/", sol, "test")
    fig = dict(figures)["tensions.png"]
    for ax in fig.axes:
        assert not ax.get_lines()
        assert any("kinematic model" in t.get_text() for t in ax.texts)


def test_one_sample_is_drawn_as_a_point(tmp_path, figures):
    path = tmp_path / "one.csv"
    path.write_text("t," + ",".join(f"phi{i}" for i in range(1, 7)) + "," + ",".join(f"theta{i}" for i in range(1, 7))
                    + "\n0," + ",".join(["0"] * 6) + "," + ",".join(["0.1"] * 6) + "\n")
    sol = usrt.run(path)
    plots.time_histories(str(tmp_path) + "/", sol, "test")
    line = dict(figures)["tensions.png"].axes[0].get_lines()[0]
    assert line.get_marker() == "o" and len(line.get_xdata()) == 1


def test_the_views_hold_every_pose_and_add_top_and_side(tmp_path, figures):
    """The sweep's end poses reach |y| = 0.34 m, beyond the old fixed +-0.24 m box."""
    sol = usrt.run(SWEEP)
    instants = [0.0, 0.25, 0.5]
    plots.snapshots(str(tmp_path / "s.png"), sol, instants, "test")
    fig = figures[0][1]
    three_d = [ax for ax in fig.axes if ax.name == "3d"]
    views = [ax for ax in fig.axes if ax.name != "3d"]
    assert len(three_d) == 3 and sorted(ax.get_title() for ax in views) == ["side view"] * 3 + ["top view"] * 3
    tips = sol.tip[[0, 250, 500]]
    assert np.abs(tips[:, 1]).max() > 0.3
    for ax, tip in zip(three_d, tips):
        z, y, x = tip[2], tip[1], tip[0]  # plot axes: z right, y into the page, x up
        (a, b), (c, d), (e, f) = ax.get_xlim(), ax.get_ylim(), ax.get_zlim()
        assert a <= z <= b and c <= y <= d and e <= x <= f
    for ax in views:
        for line in ax.get_lines():
            xs, ys = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
            (a, b), (c, d) = ax.get_xlim(), ax.get_ylim()
            assert (xs >= a).all() and (xs <= b).all() and (ys >= c).all() and (ys <= d).all()


def test_a_failed_pose_is_said_not_drawn(tmp_path, figures):
    sol = with_failures(usrt.run(SWEEP), slice(400, 501))
    plots.snapshots(str(tmp_path / "s.png"), sol, [0.0, 0.5], "test")
    ax = [a for a in figures[0][1].axes if a.name == "3d"][1]
    assert not ax.get_lines() and any("not solved at t = 0.5 s" in t.get_text() for t in ax.texts)


def test_animation_frames_follow_real_time():
    t = np.linspace(0.0, 1.0, 1001)
    idx = plots.frame_samples(t, 20.0)
    assert len(idx) == 21  # 1 s at 20 frames a second, both ends
    np.testing.assert_allclose(t[idx], np.arange(21) / 20.0, atol=1e-9)
