"""The envelope's figure: the peak oscillating body moment against frequency, one line
per bending direction (Bode-style, marked by the constraint that limits each point, with
the small-signal prediction at the same amplitude dashed), and the same in polar form
against direction, one curve per frequency. A cell without a feasible amplitude is left
out and said so."""

import math

import numpy as np

from usrt.atomic_files import atomic_open
from usrt.capability.motor_limits import CONSTRAINTS
from usrt.plots import _pyplot

MARKERS = dict(zip(CONSTRAINTS + ("none", "simulation"), "o s ^ D v * x".split()))


def envelope_figure(path, envelope, linear=None):
    """``linear``: per direction (degrees) the small-signal |M_b| per radian of bend at each
    of the envelope's frequencies, or None."""
    plt = _pyplot()
    freqs = np.array(envelope.settings["frequencies_hz"])
    dirs = np.array(envelope.settings["directions_deg"])
    peak, amp = envelope.grid("peak_moment_Nm"), envelope.grid("amplitude_deg")
    limiting = np.array(envelope.column("limiting"), dtype=object).reshape(len(freqs), len(dirs))
    fig = plt.figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 2, 1)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, d in enumerate(dirs):
        c = colours[j % len(colours)]
        ax.plot(freqs, peak[:, j], "-", color=c, label=f"{d:g} deg")
        for i in range(len(freqs)):
            if np.isfinite(peak[i, j]):
                ax.plot(freqs[i], peak[i, j], MARKERS.get(limiting[i, j], "o"), color=c, mfc="none")
        if linear is not None and f"{d:g}" in linear:
            ax.plot(freqs, np.asarray(linear[f"{d:g}"]) * np.radians(amp[:, j]), "--", color=c, lw=0.8)
    for name, m in MARKERS.items():
        ax.plot([], [], m, color="k", mfc="none", label=f"limited by {name}")
    if linear is not None:
        ax.plot([], [], "--", color="k", lw=0.8, label="small-signal model")
    ax.set_xscale("log")
    ax.set_xticks(freqs)
    ax.set_xticklabels([f"{f:g}" for f in freqs])
    ax.minorticks_off()
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("peak oscillating |M_b| (N m)")
    ax.set_title("largest body moment the motors can make")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    missing = int((~np.isfinite(peak)).sum())
    if missing:
        ax.text(0.02, 0.02, f"{missing} cell(s) without a feasible amplitude (not drawn)", transform=ax.transAxes,
                fontsize=8, color="#d62728")
    pax = fig.add_subplot(1, 2, 2, projection="polar")
    pax.set_theta_zero_location("N")   # up at the top, positive theta (towards -y) clockwise
    pax.set_theta_direction(-1)
    if len(dirs) > 1:
        closed = np.append(np.radians(dirs), math.radians(dirs[0]) + 2 * math.pi) if dirs[-1] - dirs[0] >= 180 \
            else np.radians(dirs)
        for i, f in enumerate(freqs):
            r = peak[i] if len(closed) == len(dirs) else np.append(peak[i], peak[i, 0])
            pax.plot(closed, r, "-o", ms=3, label=f"{f:g} Hz")
        pax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(1.0, 0.0))
    else:
        pax.text(0.5, 0.5, "one direction: no polar view", transform=pax.transAxes, ha="center")
    pax.set_title("peak |M_b| (N m) against bending direction\n(0: up, 90: towards -y)", fontsize=9)
    fig.tight_layout()
    with atomic_open(path, "wb", newline=None) as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)
