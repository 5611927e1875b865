"""The tail as an MJCF model (MuJoCo's XML): bodies, hinges, inertias, sites, cable and
spring tendons, cable actuators and sensors, from usrt.Parameters (docs/model.md sections 1-4).

Writing the XML needs no MuJoCo; compiling, attaching and the exact passive forces do
(``pip install usrt[mujoco]``). Numbers are written with repr(), which round-trips, so
the compiled model carries the parameters bit for bit -- all but the cables' friction in
the routing holes (``mu_cable``, docs/model.md section 10): MuJoCo's spatial tendons slide
through their sites without friction, so a tail with ``mu_cable > 0`` is exported
frictionless, with a :class:`~usrt.errors.FrictionIgnoredWarning` and a line in the file's
comment saying so.
"""

import math
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from usrt import _core
from usrt.errors import FrictionIgnoredWarning
from usrt.export.actuators import cable_servos

ACTUATOR_CHOICES = ("position", "none")
TIMESTEP = 0.0005   # s: the stiff cable servos hold and settle with implicitfast at this step

# visual only: docs/model.md gives the disks no outer radius and the spine no size
DISK_RADIUS_PER_HOLE_RADIUS = 1.25
DISK_HALF_THICKNESS = 0.0015
SPINE_RADIUS_PER_HOLE_RADIUS = 0.25
SITE_SIZE = 0.002
CABLE_COLOURS = ("0.85 0.15 0.1 1", "1 0.55 0 1", "0.5 0.2 0.7 1")   # as usrt's plots: red, orange, purple


@dataclass
class Keyframe:
    """A named state: ``q`` in usrt's order (phi_1..phi_n, theta_1..theta_n), rad, and
    ``ctrl`` one tendon length per cable actuator (m), or None."""

    name: str
    time: float
    q: np.ndarray
    ctrl: Optional[Sequence[float]] = None


def _num(x):
    text = repr(float(x))   # the shortest string that reads back as the same double
    return text[:-2] if text.endswith(".0") else text


def _vec(*xs):
    return " ".join(_num(x) for x in xs)


def names(prefix, n_links, tie_off):
    """Every element name the export uses, by role (for the tests and the callbacks)."""
    n = n_links
    return {
        "base": f"{prefix}base",
        "links": [f"{prefix}link{i}" for i in range(1, n + 1)],
        "pitch": [f"{prefix}pitch{i}" for i in range(1, n + 1)],
        "yaw": [f"{prefix}yaw{i}" for i in range(1, n + 1)],
        "disks": [f"{prefix}disk{i}" for i in range(n + 1)],
        "holes": [[f"{prefix}disk{i}_hole{j}" for j in (1, 2, 3)] for i in range(n + 1)],
        "coms": [f"{prefix}link{i}_com" for i in range(1, n + 1)],
        "spring_lower": [f"{prefix}spring{i}_lower" for i in range(1, n + 1)],
        "spring_upper": [f"{prefix}spring{i}_upper" for i in range(1, n + 1)],
        "springs": [f"{prefix}spring{i}" for i in range(1, n + 1)],
        "cables": [[f"{prefix}cable{j}_{k}" for k in range(1, len(tie_off) + 1)] for j in (1, 2, 3)],
        "tip": f"{prefix}tip",
    }


def compression_spring_error(params):
    """Largest relative error of the native compression-spring joint torques (hinge
    stiffness k_cp on pitch and yaw) against the exact k_cp beta / sin(beta) law, over
    the bend directions at the stop angle (where it is largest inside the stops)."""
    psi = np.linspace(0.0, 2 * math.pi, 721)
    b = params.beta_lim
    theta = -np.arcsin(math.sin(b) * np.sin(psi))
    phi = np.arctan2(math.sin(b) * np.cos(psi), math.cos(b))
    exact = (b / math.sin(b)) * np.stack([np.sin(phi) * np.cos(theta), np.cos(phi) * np.sin(theta)])
    native = np.stack([phi, theta])
    return float(np.max(np.linalg.norm(native - exact, axis=0) / np.linalg.norm(exact, axis=0)))


def _comment(params, prefix, servos, has_pretension):
    n, tie = params.n_links, params.tie_off
    lines = [
        f"USRT tail exported by usrt {_core.__version__} (usrt's docs/model.md sections 1-4), SI units.",
        f"Frames: the root body {prefix}base is the tail's base frame (body 0, the actuation module): z along",
        "the straight tail, x up, joint 1 at its origin; standalone, gravity is along -x. Mount it with x up",
        f"and z pointing away from the robot. Body {prefix}link<i> has its origin at joint i and the axes of",
        f"link frame R_i; hinge {prefix}pitch<i> (y) then {prefix}yaw<i> (x). qpos is (phi_1, theta_1, phi_2,",
        f"...); usrt's q is (phi_1..phi_{n}, theta_1..theta_{n}).",
        "Sites: disk centres, routing holes, spring anchors, link centres of mass and the tip (disk",
        f"{n} centre). Tendon {prefix}cable<j>_<k> runs through the holes of disks 0..tie_off_k (tie_off =",
        f"{list(tie)}); its length minus tie_off_k * L_H2H0 is usrt's cable displacement delta_jk.",
        f"Extension springs: tendon {prefix}spring<i> between its anchors, stiffness k_ex,i and springlength",
        "L_spg0 - F_spg0 / k_ex,i, so k (L - L_spg0) + F_spg0 exactly."
        + (" Where k_ex,i = 0 the pretension F_spg0 is a constant-force actuator"
           f" {prefix}spring<i>_pretension." if has_pretension else ""),
        "Compression springs, native (approximate): hinge stiffness k_cp on pitch and yaw, energy",
        "1/2 k_cp (phi^2 + theta^2), the second-order match of the exact 1/2 k_cp beta^2 (cos beta = cos phi",
        "cos theta): beta^2 = phi^2 + theta^2 - phi^2 theta^2 / 3 + O(beta^6), so the joint torques exceed the",
        "exact ones by k_cp (phi theta^2, phi^2 theta) / 3 + O(beta^5); at the stop angle that is up to",
        f"{100 * compression_spring_error(params):.1f} % of the exact moment.",
        "Damping, native (approximate): c_dmp on both hinges; the exact law (no roll component of the",
        "relative angular velocity) damps the yaw rate with c_dmp cos^2 phi. Joint stops (beta > beta_lim):",
        "not native. usrt.export.passive_callback(model, params, prefix) installs the exact compression",
        "spring, damping and stop moments through mjcb_passive, with these hinges' stiffness and damping",
        "zeroed while it is installed.",
    ]
    if params.mu_cable > 0:
        lines += [friction_note(params)]
    if servos:
        s = servos[0]
        lines += [
            "Cable actuators: pull-only position servos on the cable tendon lengths, one per motor; the control",
            "is the tendon length (tie_off_k L_H2H0 + delta), its range the displacement over the stop-free range",
            "of every joint plus the slack margin. Gains are the drive's position loop referred to the cable",
            "(kp = Kp (N/r)^2, kv = Kd (N/r)^2, Kp = J (2 pi f)^2, Kd = 2 zeta J 2 pi f at the motor shaft, N the",
            "gear ratio, r the spool radius); force range [-tau_max N / r, 0]. Rotor inertia is not modelled.",
            f"First motor: kp {s.kp:.6g} N/m, kv {s.kv:.6g} N s/m, force limit {s.force_limit:.6g} N. The servos",
            f"are stiff: integrate with implicitfast (their damping implicit) at {1e3 * TIMESTEP:g} ms or less.",
            f"Sensors {prefix}cable<j>_<k>_length (m) and _force (N, negative while pulling).",
        ]
    return ET.Comment("\n  " + "\n  ".join(lines) + "\n")


def friction_note(params):
    return (f"Cable friction: NOT exported. usrt's tail has mu_cable = {params.mu_cable!r} in the routing holes; "
            "MuJoCo's spatial tendons slide through their sites without friction, so this model's cables "
            "carry one tension from tie-off to motor (usrt's mu_cable = 0).")


def _site(parent, name, pos, cls):
    ET.SubElement(parent, "site", name=name, pos=_vec(*pos), **{"class": cls})


def build(params=None, prefix="tail_", actuators="position", module=None, motor_model=None, keyframes=(),
          options=True):
    """The model as an ElementTree element; see :func:`mjcf`. ``options=False`` leaves
    out ``<option>`` (timestep, integrator, gravity), for attaching to another model."""
    params = params if params is not None else _core.Parameters()
    if actuators not in ACTUATOR_CHOICES:
        raise ValueError(f"actuators must be one of {', '.join(ACTUATOR_CHOICES)}, got {actuators!r}")
    if not isinstance(prefix, str):
        raise ValueError(f"prefix must be a string, got {prefix!r}")
    if params.mu_cable > 0:
        warnings.warn(friction_note(params), FrictionIgnoredWarning, stacklevel=3)
    servos = []
    if actuators == "position":
        if module is None:
            from usrt.control import ActuationModule

            module = ActuationModule()
        module.validate(params.n_segments)
        servos = cable_servos(params, module, motor_model)
    n, tie = params.n_links, list(params.tie_off)
    nm = names(prefix, n, tie)
    mass, inertia = np.asarray(params.mass), np.asarray(params.inertia)
    k_cp, c_dmp, k_ex = np.asarray(params.k_cp), np.asarray(params.c_dmp), np.asarray(params.k_ex)
    pretension = [i for i in range(n) if k_ex[i] == 0.0 and params.f_spg0 != 0.0]
    visual = f"{prefix}visual"   # the default class of every geom, site and tendon: no contacts, no mass
    angles = [math.radians(180.0 + 120.0 * j) for j in range(3)]
    hole = [(params.r_hl * math.cos(a), params.r_hl * math.sin(a)) for a in angles]

    root = ET.Element("mujoco", model="usrt_tail")
    root.append(_comment(params, prefix, servos, bool(pretension)))
    ET.SubElement(root, "compiler", angle="radian", autolimits="true", inertiafromgeom="false")
    if options:
        ET.SubElement(root, "option", gravity=_vec(-params.g, 0, 0), timestep=_num(TIMESTEP),
                      integrator="implicitfast")
    default = ET.SubElement(ET.SubElement(root, "default"), "default", **{"class": visual})
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1", density="0")
    ET.SubElement(default, "site", size=_num(SITE_SIZE), group="3", rgba="0.9 0.9 0.9 1")
    ET.SubElement(default, "tendon", group="1")

    disk_size = _vec(DISK_RADIUS_PER_HOLE_RADIUS * params.r_hl, DISK_HALF_THICKNESS)
    spine = SPINE_RADIUS_PER_HOLE_RADIUS * params.r_hl

    def add_disk(body, i, z):
        ET.SubElement(body, "geom", name=f"{nm['disks'][i]}_plate", type="cylinder", size=disk_size, pos=_vec(0, 0, z),
                      rgba="0.35 0.55 0.85 1", **{"class": visual})
        _site(body, nm["disks"][i], (0, 0, z), visual)
        for j in range(3):
            _site(body, nm["holes"][i][j], (hole[j][0], hole[j][1], z), visual)
        if i < n:  # the lower anchor of spring i + 1 sits on disk i
            p1 = params.p1
            _site(body, nm["spring_lower"][i], (p1[0], p1[1], z + p1[2]), visual)

    worldbody = ET.SubElement(root, "worldbody")
    base = ET.SubElement(worldbody, "body", name=nm["base"])
    ET.SubElement(base, "geom", name=f"{prefix}base_spine", type="capsule", size=_num(spine),
                  fromto=_vec(0, 0, -params.l_d2j0, 0, 0, 0), rgba="0.5 0.5 0.5 1", **{"class": visual})
    add_disk(base, 0, -params.l_d2j0)
    parent = base
    for i in range(1, n + 1):
        body = ET.SubElement(parent, "body", name=nm["links"][i - 1],
                             pos=_vec(0, 0, 0 if i == 1 else params.l_j2j))
        ET.SubElement(body, "inertial", pos=_vec(0, 0, params.l_j2c), mass=_num(mass[i - 1]),
                      diaginertia=_vec(*inertia[i - 1]))
        for name, axis in ((nm["pitch"][i - 1], (0, 1, 0)), (nm["yaw"][i - 1], (1, 0, 0))):
            ET.SubElement(body, "joint", name=name, type="hinge", pos="0 0 0", axis=_vec(*axis),
                          stiffness=_num(k_cp[i - 1]), springref="0", damping=_num(c_dmp[i - 1]))
        reach = params.l_j2j if i < n else params.l_j2d   # the spine runs to the next joint
        ET.SubElement(body, "geom", name=f"{nm['links'][i - 1]}_spine", type="capsule", size=_num(spine),
                      fromto=_vec(0, 0, 0, 0, 0, reach), rgba="0.5 0.5 0.5 1", **{"class": visual})
        add_disk(body, i, params.l_j2d)
        p2 = params.p2
        _site(body, nm["spring_upper"][i - 1], (p2[0], p2[1], params.l_j2d + p2[2]), visual)
        _site(body, nm["coms"][i - 1], (0, 0, params.l_j2c), visual)
        if i == n:
            _site(body, nm["tip"], (0, 0, params.l_j2d), visual)
        parent = body

    tendon = ET.SubElement(root, "tendon")
    for k in range(len(tie)):
        for j in range(3):
            t = ET.SubElement(tendon, "spatial", name=nm["cables"][j][k], width="0.0006", rgba=CABLE_COLOURS[j],
                              **{"class": visual})
            for i in range(tie[k] + 1):
                ET.SubElement(t, "site", site=nm["holes"][i][j])
    for i in range(n):
        rest = params.l_spg0 - (params.f_spg0 / k_ex[i] if k_ex[i] != 0.0 else 0.0)
        t = ET.SubElement(tendon, "spatial", name=nm["springs"][i], stiffness=_num(k_ex[i]),
                          springlength=_num(rest), width="0.0015", rgba="0.2 0.65 0.3 1", **{"class": visual})
        ET.SubElement(t, "site", site=nm["spring_lower"][i])
        ET.SubElement(t, "site", site=nm["spring_upper"][i])

    if servos or pretension:
        actuator = ET.SubElement(root, "actuator")
        for s in servos:
            ET.SubElement(actuator, "position", name=f"{prefix}{s.name}",
                          tendon=nm["cables"][s.cable - 1][s.segment - 1], kp=_num(s.kp), kv=_num(s.kv),
                          ctrllimited="true", ctrlrange=_vec(*s.ctrl_range),
                          forcelimited="true", forcerange=_vec(-s.force_limit, 0))
        for i in pretension:  # a constant pull F_spg0 along the spring: force = bias = -F_spg0
            ET.SubElement(actuator, "general", name=f"{nm['springs'][i]}_pretension", tendon=nm["springs"][i],
                          gainprm="0", biastype="affine", biasprm=_vec(-params.f_spg0, 0, 0))
    sensor = ET.SubElement(root, "sensor")
    for k in range(len(tie)):
        for j in range(3):
            ET.SubElement(sensor, "tendonpos", name=f"{nm['cables'][j][k]}_length", tendon=nm["cables"][j][k])
    if servos:
        for k in range(len(tie)):
            for j in range(3):
                if any(s.segment == k + 1 and s.cable == j + 1 for s in servos):
                    ET.SubElement(sensor, "tendonactuatorfrc", name=f"{nm['cables'][j][k]}_force",
                                  tendon=nm["cables"][j][k])

    if keyframes:
        frames = ET.SubElement(root, "keyframe")
        for key in keyframes:
            q = np.asarray(key.q, float)
            if q.shape != (2 * n,) or not np.isfinite(q).all():
                raise ValueError(f"keyframe {key.name!r}: q must be {2 * n} finite angles, got {q!r}")
            attrs = {"name": key.name, "time": _num(key.time), "qpos": _vec(*np.column_stack([q[:n], q[n:]]).ravel())}
            if key.ctrl is not None and servos:
                if len(key.ctrl) != len(servos):
                    raise ValueError(f"keyframe {key.name!r}: ctrl needs {len(servos)} values, got {len(key.ctrl)}")
                attrs["ctrl"] = _vec(*(list(key.ctrl) + [0.0] * len(pretension)))
            ET.SubElement(frames, "key", **attrs)
    return root


def mjcf(params=None, prefix="tail_", actuators="position", module=None, motor_model=None, keyframes=(),
         options=True):
    """The tail as an MJCF string.

    ``params``: usrt.Parameters (default: the spec's). ``prefix`` starts every name, so
    that two tails, or a tail and a robot, never collide. ``actuators``: "position" (a
    pull-only position servo per motor of ``module``, a usrt.control.ActuationModule,
    default six motors; gains from ``motor_model``, firmware_sim.MotorModel, one or a dict
    by node id) or "none". ``keyframes``: :class:`Keyframe` states to include.
    ``options=False`` leaves out ``<option>`` (gravity along -x, timestep, integrator),
    for a file that a robot model attaches: MuJoCo keeps the robot's options then, and
    says so for each one the file sets. The cables are frictionless whatever ``mu_cable``
    is: with ``mu_cable > 0`` a :class:`~usrt.errors.FrictionIgnoredWarning` says so.

    :raises ValueError: naming the bad argument.
    """
    return to_text(build(params, prefix, actuators, module, motor_model, keyframes, options))


def to_text(root):
    """An MJCF element tree as indented XML text."""
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
