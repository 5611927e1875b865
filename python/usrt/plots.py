"""Figures of a solved trajectory (matplotlib, drawn off-screen): joint angles, cable
tensions and displacements per segment, and a 3-D view of the tail."""

import importlib.util

import numpy as np

from usrt.errors import InputError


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


def _segments(n_links, tie_off):
    ends = [0] + list(tie_off)
    return [list(range(ends[s] + 1, ends[s + 1] + 1)) for s in range(len(tie_off))]


def time_histories(path_prefix, t, q, T, delta, params, title):
    """Writes <prefix>joint_angles.png, <prefix>tensions.png, <prefix>displacements.png."""
    plt = _pyplot()
    n, segs = params.n_links, _segments(params.n_links, params.tie_off)
    written = []

    fig, axes = plt.subplots(2, len(segs), figsize=(5 * len(segs), 6), squeeze=False, sharex=True)
    for s, joints in enumerate(segs):
        for row, (name, offset) in enumerate((("pitch phi", 0), ("yaw theta", n))):
            ax = axes[row, s]
            for j in joints:
                ax.plot(t, np.degrees(q[:, offset + j - 1]), label=f"joint {j}")
            ax.set_title(f"segment {s + 1}: {name}", fontsize=10)
            ax.set_ylabel("deg")
            ax.legend(fontsize=7)
        axes[1, s].set_xlabel("t, s")
    fig.suptitle(title)
    fig.tight_layout()
    written.append(path_prefix + "joint_angles.png")
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    for name, data, unit, scale in (("tensions", T, "N", 1.0), ("displacements", delta, "mm", 1e3)):
        fig, axes = plt.subplots(1, len(segs), figsize=(5 * len(segs), 3.4), squeeze=False)
        for s in range(len(segs)):
            ax = axes[0, s]
            for j in range(3):
                ax.plot(t, scale * data[:, j, s], label=f"cable {j + 1}")
            ax.set_title(f"segment {s + 1}: cable {name}", fontsize=10)
            ax.set_xlabel("t, s")
            ax.set_ylabel(unit)
            ax.legend(fontsize=7)
        fig.suptitle(title)
        fig.tight_layout()
        written.append(path_prefix + f"{name}.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written


def _draw_tail(ax, tail, q, params):
    k = tail.kinematics(q)
    # plot axes: z (along the tail) to the right, y into the page, x (up) up
    def xyz(p):
        p = np.atleast_2d(p)
        return p[:, 2], p[:, 1], p[:, 0]

    chain = np.vstack([k["disks"][0], k["joints"], k["disks"][-1]])
    ax.plot(*xyz(chain), color="0.2", lw=2.5)
    ring = np.linspace(0, 2 * np.pi, 40)
    radius = 1.3 * params.r_hl
    for i, (c, R) in enumerate(zip(k["disks"], k["rotations"])):
        circle = c + radius * (np.outer(np.cos(ring), R[:, 0]) + np.outer(np.sin(ring), R[:, 1]))
        ax.plot(*xyz(circle), color="C0" if i else "0.4", lw=1)
    for a, b in zip(k["spring_lower"], k["spring_upper"]):
        ax.plot(*xyz(np.vstack([a, b])), color="C2", lw=1.5)
    colours = ["C3", "C1", "C4"]
    for s, end in enumerate(params.tie_off):
        for j in range(3):
            path = k["holes"][: end + 1, j]
            ax.plot(*xyz(path), color=colours[j], lw=0.8 if s == 0 else 1.4, ls="-" if s else ":")


def snapshots(path, tail, t, q, instants, title):
    """3-D views of the tail at the samples nearest to ``instants`` (s)."""
    plt = _pyplot()
    params = tail.params
    idx = [int(np.argmin(np.abs(t - x))) for x in instants]
    fig = plt.figure(figsize=(4.2 * len(idx), 4.4))
    reach = params.l_j2j * params.n_links
    for p, s in enumerate(idx):
        ax = fig.add_subplot(1, len(idx), p + 1, projection="3d")
        _draw_tail(ax, tail, q[s], params)
        ax.set_xlim(0, reach)
        ax.set_ylim(-reach / 2, reach / 2)
        ax.set_zlim(-reach / 2, reach / 2)
        ax.set_xlabel("z, m")
        ax.set_ylabel("y, m")
        ax.set_zlabel("x (up), m")
        ax.set_title(f"t = {t[s]:.3f} s", fontsize=10)
        ax.view_init(elev=20, azim=-60)
    fig.suptitle(title + " (links grey, disks blue, springs green, cables 1 red, 2 orange, 3 purple)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animation(path, tail, t, q, title, frames=60):
    """A GIF of the tail along the trajectory."""
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    params = tail.params
    reach = params.l_j2j * params.n_links
    idx = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).astype(int))
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")

    def draw(f):
        ax.cla()
        _draw_tail(ax, tail, q[idx[f]], params)
        ax.set_xlim(0, reach)
        ax.set_ylim(-reach / 2, reach / 2)
        ax.set_zlim(-reach / 2, reach / 2)
        ax.set_title(f"{title}: t = {t[idx[f]]:.3f} s", fontsize=9)
        ax.view_init(elev=20, azim=-60)

    anim = FuncAnimation(fig, draw, frames=len(idx))
    anim.save(path, writer=PillowWriter(fps=15))
    plt.close(fig)
    return path


def plan_and_plant(path, t, q, T, t_plant, q_plant, T_plant, params, title):
    """Planned (dashed) and achieved (solid) pitch and yaw angles per joint and tensions
    per cable, on the trajectory's time axis."""
    plt = _pyplot()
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
            ax.plot(t, T[:, j, s], "--", color=f"C{j}", lw=1)
            ax.plot(t_plant[inside], T_plant[inside, j, s], color=f"C{j}", lw=1.2, label=f"cable {j + 1}")
        ax.set_title(f"segment {s + 1}: tensions (dashed: planned)", fontsize=10)
        ax.set_ylabel("N")
        ax.set_xlabel("t, s")
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
