"""Figures of a solved trajectory (matplotlib, drawn off-screen): joint angles (solved and
commanded), cable tensions and displacements per segment, the body wrench, the tail in 3-D
with top and side views, an animation, and the closed loop's planned against achieved.

A sample that did not solve is drawn as nothing (a gap, never a line to zero) and the
span of every failed sample is shaded red in the time plots; a pose that did not solve
says so in place of the tail. A plot with nothing to show says why.
"""

import importlib.util

import numpy as np

from usrt.errors import InputError

FAILED_COLOUR = "#d62728"


def require_matplotlib(option):
    """:raises InputError: naming the command-line ``option`` unless matplotlib (the ``plot``
    extra) is installed."""
    if importlib.util.find_spec("matplotlib") is None:
        raise InputError(f"{option} draws with matplotlib, which is not installed: pip install 'usrt[plot]'")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    """The figure written to path and closed: path."""
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _segments(n_links, tie_off):
    ends = [0] + list(tie_off)
    return [list(range(ends[s] + 1, ends[s + 1] + 1)) for s in range(len(tie_off))]


def _failed_spans(t, solved):
    """(start, end) time spans of runs of unsolved samples, each widened to the
    neighbouring samples so that a single failure is visible."""
    spans, s, n = [], 0, len(t)
    while s < n:
        if solved[s]:
            s += 1
            continue
        e = s
        while e < n and not solved[e]:
            e += 1
        spans.append((t[max(s - 1, 0)], t[min(e, n - 1)]))
        s = e
    return spans


def _mark_failures(ax, solution, label=True):
    spans = _failed_spans(solution.t, solution.solved)
    for i, (a, b) in enumerate(spans):
        ax.axvspan(a, b, color=FAILED_COLOUR, alpha=0.15, lw=0, label="not solved" if label and i == 0 else None)
    return bool(spans)


def _empty(ax, why):
    ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.3", wrap=True)


def _draw_series(ax, t, y, **kw):
    # one sample: a marker, since a line needs two
    ax.plot(t, y, marker="o" if len(t) == 1 else None, **kw)


def _titled(fig, solution, title, rect=(0, 0.03, 1, 1), **title_style):
    """The figure's title, the note of the samples that did not solve, and its layout."""
    fig.suptitle(title, **title_style)
    failed = len(solution.failed)
    if failed:
        fig.text(0.01, 0.005, f"{failed} of {len(solution)} samples did not solve (shaded; first at "
                 f"t = {solution.t[solution.failed[0]]:.4g} s, {solution.status[solution.failed[0]]})",
                 fontsize=8, color=FAILED_COLOUR, ha="left", va="bottom")
    fig.tight_layout(rect=rect)


def time_histories(path_prefix, solution, title):
    """Writes <prefix>joint_angles.png (commanded angles dashed, when the input was joint
    angles), <prefix>tensions.png (with cable friction the motor tensions dashed beside the
    tie-off ones), <prefix>displacements.png, <prefix>body_wrench.png; returns their paths."""
    plt = _pyplot()
    params = solution.params
    n, segs = params.n_links, _segments(params.n_links, params.tie_off)
    t, q = solution.t, solution.q
    written = []

    fig, axes = plt.subplots(2, len(segs), figsize=(5 * len(segs), 6), squeeze=False, sharex=True)
    for s, joints in enumerate(segs):
        for row, (name, offset) in enumerate((("pitch phi", 0), ("yaw theta", n))):
            ax = axes[row, s]
            for c, j in enumerate(joints):
                _draw_series(ax, t, np.degrees(q[:, offset + j - 1]), color=f"C{c}", label=f"joint {j}")
                if solution.q_des is not None and solution.model != "kinematic":
                    ax.plot(t, np.degrees(solution.q_des[:, offset + j - 1]), "--", color=f"C{c}", lw=0.9)
            _mark_failures(ax, solution)
            commanded = " (dashed: commanded)" if solution.q_des is not None and solution.model != "kinematic" else ""
            ax.set_title(f"segment {s + 1}: {name}{commanded}", fontsize=10)
            ax.set_ylabel("deg")
            ax.legend(fontsize=7)
        axes[1, s].set_xlabel("t, s")
    _titled(fig, solution, title, rect=(0, 0.02, 1, 1))
    written.append(path_prefix + "joint_angles.png")
    _save(fig, written[-1])

    for name, data, unit, scale in (("tensions", solution.T, "N", 1.0), ("displacements", solution.delta, "mm", 1e3)):
        # with the holes' friction the motors pull more or less than the tie-off holds
        motor = name == "tensions" and solution.params.mu_cable > 0
        fig, axes = plt.subplots(1, len(segs), figsize=(5 * len(segs), 3.4), squeeze=False)
        for s in range(len(segs)):
            ax = axes[0, s]
            if name == "tensions" and solution.model == "kinematic":
                _empty(ax, "kinematic model: geometry only, no tensions\n(solve with --model static or dynamic)")
            elif not np.isfinite(data[:, :, s]).any():
                _empty(ax, "no sample solved")
            else:
                for j in range(3):
                    _draw_series(ax, t, scale * data[:, j, s], color=f"C{j}", label=f"cable {j + 1}")
                    if motor:
                        _draw_series(ax, t, solution.motor_tensions[:, j, s], color=f"C{j}", ls="--", lw=0.9)
                ax.legend(fontsize=7)
            _mark_failures(ax, solution, label=False)
            ax.set_title(f"segment {s + 1}: cable {name}" + (" (solid: tie-off, dashed: motor)" if motor else ""),
                         fontsize=10)
            ax.set_xlabel("t, s")
            ax.set_ylabel(unit)
        _titled(fig, solution, title)
        written.append(path_prefix + f"{name}.png")
        _save(fig, written[-1])
    written.append(body_wrench(path_prefix + "body_wrench.png", solution, title))
    if solution.body is not None:
        written.append(floating_body(path_prefix + "body.png", solution, title))
    return written


def body_wrench(path, solution, title):
    """The tail's force and moment on the body (about o_1, base axes), components and size."""
    plt = _pyplot()
    t, w = solution.t, solution.body_wrench
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), squeeze=False)
    for ax, part, name, unit in ((axes[0, 0], slice(0, 3), "force F_b", "N"), (axes[0, 1], slice(3, 6), "moment M_b about o_1", "N m")):
        if not np.isfinite(w[:, part]).any():
            _empty(ax, "no sample solved")
        else:
            for c, axis in enumerate("xyz"):
                _draw_series(ax, t, w[:, part][:, c], color=f"C{c}", label=axis)
            _draw_series(ax, t, np.linalg.norm(w[:, part], axis=1), color="k", lw=0.9, ls="--", label="|.|")
            ax.legend(fontsize=7, ncol=4)
        _mark_failures(ax, solution, label=False)
        ax.set_title(f"the tail's {name} on the body, base axes", fontsize=10)
        ax.set_xlabel("t, s")
        ax.set_ylabel(unit)
    _titled(fig, solution, title)
    return _save(fig, path)


def floating_body(path, solution, title):
    """A floating body's roll, pitch, yaw and tilt (its up axis from the world's), and its
    angular velocity in base axes, over time."""
    from usrt import _core
    from usrt.solution import body_tilt

    plt = _pyplot()
    t, q = solution.t, solution.body["orientation"]
    ok = np.isfinite(q).all(axis=1)
    rpy = np.full((len(t), 3), np.nan)
    rpy[ok] = [_core.BasePose(orientation=x).rpy for x in q[ok]]
    tilt = body_tilt(q)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), squeeze=False)
    angles, rates = axes[0]
    if not ok.any():
        _empty(angles, "no sample solved")
        _empty(rates, "no sample solved")
    else:
        for c, name in enumerate(("roll (about z)", "pitch (about y)", "yaw (about x, up)")):
            _draw_series(angles, t, np.degrees(rpy[:, c]), color=f"C{c}", label=name)
        _draw_series(angles, t, np.degrees(tilt), color="k", lw=0.9, ls="--", label="tilt")
        angles.legend(fontsize=7)
        for c, axis in enumerate("xyz"):
            _draw_series(rates, t, solution.body["angular_velocity"][:, c], color=f"C{c}", label=axis)
        rates.legend(fontsize=7, ncol=3)
    for ax, name, unit in ((angles, "the body's orientation", "deg"), (rates, "its angular velocity, base axes",
                                                                       "rad/s")):
        _mark_failures(ax, solution, label=False)
        ax.set_title(f"floating body: {name}" if ax is angles else name, fontsize=10)
        ax.set_xlabel("t, s")
        ax.set_ylabel(unit)
    _titled(fig, solution, title)
    return _save(fig, path)


# plot axes: the tail's z (along it) to the right, y into the page, x (up) up
def _xyz(p):
    p = np.atleast_2d(p)
    return p[:, 2], p[:, 1], p[:, 0]


def _tail_lines(tail, q):
    """The polylines of one pose: (points (m, 3), colour, width, style)."""
    params = tail.params
    k = tail.kinematics(q)
    lines = [(np.vstack([k["disks"][0], k["joints"], k["disks"][-1]]), "0.2", 2.5, "-")]
    ring = np.linspace(0, 2 * np.pi, 40)
    radius = 1.3 * params.r_hl
    for i, (c, R) in enumerate(zip(k["disks"], k["rotations"])):
        circle = c + radius * (np.outer(np.cos(ring), R[:, 0]) + np.outer(np.sin(ring), R[:, 1]))
        lines.append((circle, "C0" if i else "0.4", 1.0, "-"))
    for a, b in zip(k["spring_lower"], k["spring_upper"]):
        lines.append((np.vstack([a, b]), "C2", 1.5, "-"))
    colours = ["C3", "C1", "C4"]
    for s, end in enumerate(params.tie_off):
        for j in range(3):
            lines.append((k["holes"][: end + 1, j], colours[j], 0.8 if s == 0 else 1.4, "-" if s else ":"))
    return lines


def _extent(tail, qs):
    """A cube (centre, half width) holding every pose of qs, in plot coordinates."""
    pts = [np.vstack([p for p, *_ in _tail_lines(tail, q)]) for q in qs]
    if not pts:
        reach = tail.params.l_j2j * tail.params.n_links
        return np.array([reach / 2, 0.0, 0.0]), reach / 2
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = np.array(_xyz((lo + hi) / 2)).ravel()
    return centre, 0.55 * float(np.max(hi - lo))


def _draw_3d(ax, lines, centre, half):
    for pts, colour, width, style in lines:
        ax.plot(*_xyz(pts), color=colour, lw=width, ls=style)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("z, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("x (up), m")
    ax.view_init(elev=20, azim=-60)


def _draw_view(ax, lines, centre, half, view):
    """Orthographic: "top" looks down -x (z right, y up), "side" along y (z right, x up)."""
    a, b = (0, 1) if view == "top" else (0, 2)
    for pts, colour, width, style in lines:
        xyz = _xyz(pts)
        ax.plot(xyz[a], xyz[b], color=colour, lw=width, ls=style)
    ax.set_xlim(centre[a] - half, centre[a] + half)
    ax.set_ylim(centre[b] - half, centre[b] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("z, m", fontsize=8)
    ax.set_ylabel("y, m" if view == "top" else "x (up), m", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(view + " view", fontsize=8)


LEGEND = "links grey, disks blue, springs green, cables 1 red, 2 orange, 3 purple"


def snapshots(path, solution, instants, title):
    """The tail at the samples nearest to ``instants`` (s): per instant a 3-D view, and
    under it the top and side views, all on one scale that holds every pose drawn."""
    from usrt import _core

    plt = _pyplot()
    tail = _core.Tail(solution.params)
    t, q = solution.t, solution.q
    idx = [int(np.argmin(np.abs(t - x))) for x in instants]
    ok = [s for s in idx if np.isfinite(q[s]).all()]
    centre, half = _extent(tail, [q[s] for s in ok])
    fig = plt.figure(figsize=(4.2 * len(idx), 7.6))
    grid = fig.add_gridspec(2, 2 * len(idx), height_ratios=(1.5, 1))
    for p, s in enumerate(idx):
        ax = fig.add_subplot(grid[0, 2 * p:2 * p + 2], projection="3d")
        tops = [fig.add_subplot(grid[1, 2 * p + c]) for c in (0, 1)]
        ax.set_title(f"t = {t[s]:.3f} s", fontsize=10)
        if s in ok:
            lines = _tail_lines(tail, q[s])
            _draw_3d(ax, lines, centre, half)
            for view, a in zip(("top", "side"), tops):
                _draw_view(a, lines, centre, half, view)
        else:
            ax.text2D(0.5, 0.5, f"not solved at t = {t[s]:.4g} s\n({solution.status[s]})", transform=ax.transAxes,
                      ha="center", color=FAILED_COLOUR)
            for a in tops:
                a.axis("off")
    _titled(fig, solution, title + f" ({LEGEND})", rect=(0, 0.02, 1, 0.97), fontsize=9)
    return _save(fig, path)


def frame_samples(t, fps):
    """The sample shown in each frame of a real-time animation at ``fps``: the last
    sample at or before each frame's time (the first frame at t[0], one past the end)."""
    frames = max(1, int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1)
    times = t[0] + np.arange(frames) / fps
    return np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, len(t) - 1)


def animation(path, solution, title, fps=20.0):
    """A GIF of the tail along the trajectory in real time (``fps`` frames per second of
    trajectory time), 3-D beside the top and side views."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from usrt import _core

    plt = _pyplot()
    tail = _core.Tail(solution.params)
    t, q = solution.t, solution.q
    idx = frame_samples(t, fps)
    ok = [s for s in np.unique(idx) if np.isfinite(q[s]).all()]
    centre, half = _extent(tail, [q[s] for s in ok[:: max(1, len(ok) // 50)]] + [q[s] for s in ok[-1:]])
    fig = plt.figure(figsize=(9, 4.6))
    ax = fig.add_subplot(1, 3, (1, 2), projection="3d")
    top, side = fig.add_subplot(2, 3, 3), fig.add_subplot(2, 3, 6)

    def draw(f):
        s = idx[f]
        for a in (ax, top, side):
            a.cla()
        if np.isfinite(q[s]).all():
            lines = _tail_lines(tail, q[s])
            _draw_3d(ax, lines, centre, half)
            _draw_view(top, lines, centre, half, "top")
            _draw_view(side, lines, centre, half, "side")
        else:
            ax.text2D(0.5, 0.5, f"not solved ({solution.status[s]})", transform=ax.transAxes, ha="center",
                      color=FAILED_COLOUR)
        ax.set_title(f"t = {t[s]:.3f} s", fontsize=9)
        fig.suptitle(f"{title}: {LEGEND}", fontsize=8)

    anim = FuncAnimation(fig, draw, frames=len(idx))
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def plan_and_plant(path, solution, t_plant, q_plant, T_plant, title):
    """Planned (dashed) and achieved (solid) pitch and yaw angles per joint and tensions
    per cable, on the trajectory's time axis."""
    plt = _pyplot()
    params = solution.params
    t, q, T = solution.t, solution.q, solution.T
    n, S = params.n_links, len(params.tie_off)
    fig, axes = plt.subplots(3, S, figsize=(5.5 * S, 8.5), squeeze=False, sharex=True)
    segs = _segments(n, params.tie_off)
    inside = (t_plant >= t[0] - 0.05 * (t[-1] - t[0])) & (t_plant <= t[-1] + 0.05 * (t[-1] - t[0]))
    for s, joints in enumerate(segs):
        for row, (name, offset) in enumerate((("pitch phi", 0), ("yaw theta", n))):
            ax = axes[row, s]
            for c, j in enumerate(joints):
                color = f"C{c}"
                ax.plot(t, np.degrees(q[:, offset + j - 1]), "--", color=color, lw=1)
                ax.plot(t_plant[inside], np.degrees(q_plant[inside, offset + j - 1]), color=color, lw=1.2,
                        label=f"joint {j}")
            ax.set_title(f"segment {s + 1}: {name} (dashed: planned)", fontsize=10)
            ax.set_ylabel("deg")
            ax.legend(fontsize=7)
        ax = axes[2, s]
        for j in range(3):
            if solution.model != "kinematic":
                ax.plot(t, T[:, j, s], "--", color=f"C{j}", lw=1)
            ax.plot(t_plant[inside], T_plant[inside, j, s], color=f"C{j}", lw=1.2, label=f"cable {j + 1}")
        planned = "dashed: planned" if solution.model != "kinematic" else "the kinematic plan has no tensions"
        ax.set_title(f"segment {s + 1}: tensions ({planned})", fontsize=10)
        ax.set_ylabel("N")
        ax.set_xlabel("t, s")
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def can_timing(path, series, title):
    """A CAN run's timing (:meth:`usrt.control.cycle_timing.CycleTiming.series`): the
    SYNC intervals over the run, the cycles' work and wake-up latency against the time
    a cycle has, and the RPDO windows each motor missed."""
    plt = _pyplot()
    period_us = 1e6 * series["period"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    intervals = 1e6 * np.asarray(series["sync_intervals"])
    ax.plot(np.arange(1, len(intervals) + 1), intervals, lw=0.8)
    ax.axhline(period_us, color="k", lw=0.8, ls="--", label=f"period {period_us:g} us")
    ax.set_title(f"SYNC intervals ({series['source']})", fontsize=9)
    ax.set_xlabel("SYNC")
    ax.set_ylabel("us")
    ax.legend(fontsize=8)
    ax = axes[1]
    work, late = 1e6 * np.asarray(series["work"]), 1e6 * np.asarray(series["late"])
    budget = period_us - 1e6 * series["offset"]
    top = max(budget, float(work.max()) if len(work) else 0.0, float(late.max()) if len(late) else 0.0)
    bins = np.linspace(0.0, top * 1.02 or 1.0, 60)
    ax.hist(work, bins=bins, alpha=0.7, label="work per cycle")
    if series["offset"] > 0:
        ax.hist(late, bins=bins, alpha=0.6, label="wake-up latency")
        ax.axvline(budget, color="k", lw=0.8, ls="--", label=f"time a cycle has ({budget:.0f} us)")
    ax.set_yscale("log")
    ax.set_title("cycles", fontsize=9)
    ax.set_xlabel("us")
    ax.legend(fontsize=8)
    ax = axes[2]
    names = list(series["missed"])
    ax.bar(names, [series["missed"][m] for m in names])
    ax.set_title(f"missed RPDO windows of {series['syncs']} SYNCs", fontsize=9)
    ax.set_ylabel("windows")
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def workspace(path, ws, title, shapes=4):
    """The workspace's tip points in three orthographic views (side: z right, x up; top:
    z right, y up; front: y right, x up, looking along the tail), inside points light,
    boundary points (a joint at its stop) dark, with the straight tail, the unloaded
    shape and ``shapes`` boundary shapes drawn in."""
    from usrt import _core

    plt = _pyplot()
    tail = _core.Tail(ws.params)

    def spine(q):
        k = tail.kinematics(q)
        return np.vstack([k["disks"][0], k["joints"], k["disks"][-1]])

    drawn = [(np.zeros(tail.nq), "k", "--", "straight tail")]
    if len(ws) and ws.ray[0] == -1:
        drawn.append((ws.q[0], "C2", "-", "unloaded"))
    edge = np.nonzero(ws.boundary)[0]
    for n, s in enumerate(edge[np.linspace(0, len(edge) - 1, min(shapes, len(edge))).astype(int)] if len(edge) else []):
        drawn.append((ws.q[s], f"C{3 + n}", "-", "at a stop" if n == 0 else None))
    views = (("side", 2, 0, "z, m", "x (up), m"), ("top", 2, 1, "z, m", "y, m"), ("front", 1, 0, "y, m", "x (up), m"))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.8))
    inside = ~ws.boundary
    for ax, (name, a, b, xl, yl) in zip(axes, views):
        ax.scatter(ws.tip[inside, a], ws.tip[inside, b], s=3, color="0.7", label="reachable tip", lw=0)
        ax.scatter(ws.tip[ws.boundary, a], ws.tip[ws.boundary, b], s=5, color="C0", label="boundary (a joint at "
                   "its stop)", lw=0)
        for q, colour, style, label in drawn:
            p = spine(q)
            ax.plot(p[:, a], p[:, b], color=colour, ls=style, lw=1.5, marker="o", ms=2.5, label=label)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(xl, fontsize=8)
        ax.set_ylabel(yl, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(name + " view", fontsize=9)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return _save(fig, path)


def motor_tension_loops(path, solutions, title):
    """Motor tension against cable displacement, one panel per segment, for each
    (label, Solution) of ``solutions``: with cable friction a motion pulled in and paid
    back out through the same shapes loops, without it the curve retraces itself. Only the
    cables taut somewhere in the run are drawn."""
    plt = _pyplot()
    S = solutions[0][1].params.n_segments
    fig, axes = plt.subplots(1, S, figsize=(5 * S, 3.8), squeeze=False)
    for s in range(S):
        ax = axes[0, s]
        for c, (label, sol) in enumerate(solutions):
            for j in range(3):
                Tm = sol.motor_tensions[:, j, s]
                if not (np.isfinite(Tm).any() and np.nanmax(Tm) > 1e-9):
                    continue
                style = ("-", "--", ":")[j]
                ax.plot(1e3 * sol.delta[:, j, s], Tm, style, color=f"C{c}", lw=1.1, label=f"{label}, cable {j + 1}")
        ax.set_title(f"segment {s + 1}: motor tension against displacement", fontsize=10)
        ax.set_xlabel("cable displacement, mm (negative: pulled in)")
        ax.set_ylabel("motor tension, N")
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)
