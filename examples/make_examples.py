"""Writes the bundled example trajectories (run from the repository root):

* sweep.csv -- the reference horizontal sweep of docs/model.md section 7: phi_i = 0,
  theta_i = 15 deg cos(pi t / 0.5 s), 0 <= t <= 0.5 s, 1 kHz.
* pitch_nod.csv -- the whole tail nodding up and down: phi_i = 10 deg sin(2 pi t / 1 s).
* s_curve.csv -- a spatial S: both segments pitch up by 8 deg per joint while segment 1
  yaws towards -y and segment 2 towards +y, 12 deg per joint at the peak.
* tip_circle.csv -- a task-space target (docs/model.md section 9): the tip drawing a
  circle of radius 0.1 m about the tail's axis, 0.42 m out, once in 2 s (501 samples).
* hysteresis.csv -- a bend and return: theta_i = 5 deg + 15 deg sin^2(pi t / 1 s), the
  cables pulled in and then paid out through the same shapes; with cable friction
  (mu_cable > 0) the motor tensions loop against the displacements (README, cable friction).
* yaw_turn_moment.csv -- a body-moment target for usrt-body-moment: a yaw-turn moment Mx
  (about the up axis) of 0.3 N m at 1 Hz, two periods after 0.25 s at rest, eased in over
  the first by a quintic smoothstep (the envelope: 1.68-2.37 N m of oscillating moment is
  feasible at 1 Hz).
"""

import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
N = 6


def write(name, t, phi, theta, comment):
    cols = ["t"] + [f"phi{i}" for i in range(1, N + 1)] + [f"theta{i}" for i in range(1, N + 1)]
    with open(os.path.join(HERE, name), "w") as f:
        f.write(f"# {comment}\n")
        f.write(",".join(cols) + "\n")
        for s in range(len(t)):
            f.write(",".join(f"{v:.12g}" for v in [t[s], *phi[s], *theta[s]]) + "\n")


def main():
    write_yaw_turn_moment()
    t = np.linspace(0.0, 0.5, 501)
    theta = np.repeat((np.radians(15.0) * np.cos(np.pi * t / 0.5))[:, None], N, axis=1)
    write("sweep.csv", t, np.zeros_like(theta), theta,
          "reference sweep (docs/model.md section 7): theta_i = 15 deg cos(pi t / 0.5 s), 1 kHz")

    t = np.linspace(0.0, 1.0, 1001)
    phi = np.repeat((np.radians(10.0) * np.sin(2 * np.pi * t))[:, None], N, axis=1)
    write("pitch_nod.csv", t, phi, np.zeros_like(phi), "pitch nod: phi_i = 10 deg sin(2 pi t / 1 s), 1 kHz")

    t = np.linspace(0.0, 1.0, 1001)
    ramp = np.sin(np.pi * t) ** 2
    phi = np.repeat((np.radians(8.0) * ramp)[:, None], N, axis=1)
    theta = np.radians(12.0) * ramp[:, None] * np.array([1, 1, 1, -1, -1, -1])[None, :]
    write("s_curve.csv", t, phi, theta,
          "spatial S: phi_i = 8 deg, theta = +12 deg (segment 1) / -12 deg (segment 2) at the peak, sin^2 ramp")

    t = np.linspace(0.0, 2.0, 501)
    a = np.pi * t
    with open(os.path.join(HERE, "tip_circle.csv"), "w") as f:
        f.write("# tip circle: tip = (0.1 cos(pi t), 0.1 sin(pi t), 0.42) m, 0 <= t <= 2 s\n")
        f.write("t,tip_x,tip_y,tip_z\n")
        for s in range(len(t)):
            f.write(",".join(f"{v:.12g}" for v in (t[s], 0.1 * np.cos(a[s]), 0.1 * np.sin(a[s]), 0.42)) + "\n")

    t = np.linspace(0.0, 1.0, 1001)
    theta = np.repeat((np.radians(5.0) + np.radians(15.0) * np.sin(np.pi * t) ** 2)[:, None], N, axis=1)
    write("hysteresis.csv", t, np.zeros_like(theta), theta,
          "bend and return: theta_i = 5 deg + 15 deg sin^2(pi t / 1 s), 1 kHz (cable friction's hysteresis)")


def write_yaw_turn_moment():
    f, amplitude = 1.0, 0.3
    t = np.round(np.arange(0.0, 2.5 + 1e-9, 0.01), 3)
    s = np.clip((t - 0.25) * f, 0, 1)
    m = amplitude * s ** 3 * (10 - 15 * s + 6 * s * s) * np.sin(2 * np.pi * f * np.maximum(t - 0.25, 0))
    with open(os.path.join(HERE, "yaw_turn_moment.csv"), "w") as out:
        out.write("# a yaw-turn moment on the body: Mx (about the up axis), 0.3 N m at 1 Hz, eased in over its "
                  "first period\n# units: s,N m\nt,Mx\n")
        out.writelines(f"{a:g},{b:.6f}\n" for a, b in zip(t, m))


if __name__ == "__main__":
    main()
