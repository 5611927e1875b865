"""Aerial righting with the tail (docs/model.md section 8, the floating body).

A small legged robot's body -- 4 kg, a 0.40 x 0.20 x 0.12 m box along the tail's axis,
its centre of mass 0.25 m ahead of the tail's base; the tail is 0.45 kg -- is released in
flight, from rest, rolled 45 degrees about its long axis. The tail, bent 25 degrees at
every joint, sweeps its bend through 90 degrees of its cone in 0.3 s (a quintic in time),
then holds still for 0.1 s. Nothing pushes on the system but gravity, so its angular
momentum about its centre of mass stays zero: the tail's swing turns the body the other
way, and the body stops turning when the tail stops.

    python examples/righting.py [--plot righting.png]

prints the body's roll, pitch, yaw and tilt (the angle of its up axis from the vertical)
before and after, and when the tilt first fell below 5 degrees; ``--plot`` draws them
over time with the tail's moment on the body (docs/righting.png is this figure).
"""

import argparse
import sys

import numpy as np

import usrt

ROLL = np.radians(45.0)           # the body's roll when released
BEND = np.radians(25.0)           # each joint's bend, rad
SWEEP = np.radians([60.0, -30.0])  # the bend's direction in the (pitch, yaw) plane, from and to
SWING, HOLD = 0.3, 0.1            # s
RIGHTED = 5.0                     # deg of tilt


def robot_body():
    """The 4 kg box, inertia about its centre of mass in base axes (x up, z the tail's axis)."""
    m, (length, width, height) = 4.0, (0.40, 0.20, 0.12)
    inertia = m / 12 * np.array([width ** 2 + length ** 2, height ** 2 + length ** 2, height ** 2 + width ** 2])
    return usrt.Body(m, inertia, com=[0.0, 0.0, -0.25])


def swing(n_links=6):
    """(t, the commanded joint angles) at 1 kHz: every joint bent BEND towards the
    direction psi, which moves from SWEEP[0] to SWEEP[1] over SWING seconds, then rests."""
    t = np.linspace(0.0, SWING + HOLD, round((SWING + HOLD) * 1000) + 1)
    s = np.clip(t / SWING, 0.0, 1.0)
    psi = SWEEP[0] + (SWEEP[1] - SWEEP[0]) * s ** 3 * (10 - 15 * s + 6 * s ** 2)
    pitch, yaw = BEND * np.cos(psi), BEND * np.sin(psi)
    return t, np.c_[np.tile(pitch[:, None], n_links), np.tile(yaw[:, None], n_links)]


def tilt(rotation):
    """deg: the angle between the body's up axis (base x) and the world's."""
    return np.degrees(np.arccos(np.clip(rotation[0, 0], -1.0, 1.0)))


def righting(tail=None):
    """Simulate the release; returns (result, rpy (n, 3) deg, tilt (n,) deg)."""
    tail = tail or usrt.Tail()
    t, q_des = swing(tail.params.n_links)
    result = tail.simulate(usrt.Trajectory(t, q_des=q_des), t, body=robot_body(),
                           body_state=usrt.BodyState(rpy=(ROLL, 0.0, 0.0)))
    poses = [usrt.BasePose(orientation=q) for q in result.body_orientation]
    rpy = np.degrees([p.rpy for p in poses])
    return result, rpy, np.array([tilt(p.rotation) for p in poses])


def plot(path, result, rpy, tilt_deg):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.t
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        top.plot(t, rpy[:, k], label=name)
    top.plot(t, tilt_deg, "k--", lw=1.5, label="tilt (up axis from vertical)")
    top.axvspan(SWING, t[-1], color="0.92", lw=0)
    top.set_ylabel("body angle (deg)")
    top.legend(loc="upper right")
    top.set_title("Aerial righting: a 4 kg body released at 45 deg roll, the 0.45 kg tail swinging")
    for k, name in enumerate(("M_x", "M_y", "M_z (about the tail's axis)")):
        bottom.plot(t, result.body_wrench[:, 3 + k], label=name)
    bottom.axvspan(SWING, t[-1], color="0.92", lw=0)
    bottom.set_ylabel("tail's moment on the body (N m)")
    bottom.set_xlabel("time (s); shaded: the tail holds still")
    bottom.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plot", metavar="PNG", help="draw the body's angles and the tail's moment over time")
    args = parser.parse_args(argv)
    result, rpy, tilt_deg = righting()
    below = np.nonzero(tilt_deg < RIGHTED)[0]
    print(f"released: roll {rpy[0, 0]:.1f} deg, tilt {tilt_deg[0]:.1f} deg")
    print(f"after the {SWING:.2f} s swing: roll {rpy[-1, 0]:.1f}, pitch {rpy[-1, 1]:.1f}, yaw {rpy[-1, 2]:.1f} deg, "
          f"tilt {tilt_deg[-1]:.1f} deg")
    print(f"tilt below {RIGHTED:g} deg from t = {result.t[below[0]]:.3f} s" if below.size else
          f"tilt never below {RIGHTED:g} deg")
    if args.plot:
        plot(args.plot, result, rpy, tilt_deg)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
