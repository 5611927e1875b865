"""The tail mounted at a site of a robot model: one combined MJCF file.

MuJoCo's model editor (mjSpec) attaches the tail's world body at the site, with the name
prefix, and merges the tail's defaults, tendons, actuators and sensors and the robot's
keyframes (extended with the tail's rest pose). MuJoCo writes numbers with 6 significant
digits, so the tail's own elements are then put back as the exporter wrote them (full
precision); the robot's keep MuJoCo's rendering. Relative asset directories are
rewritten for the output file's directory.
"""

import copy
import os
import xml.etree.ElementTree as ET

import numpy as np

from usrt.errors import InputError
from usrt.export.coordinates import require_mujoco
from usrt.export.mjcf import build, to_text
from usrt.export.passive import suspended


class AttachError(InputError):
    """The robot file or the site cannot take the tail; the message names which."""


def _asset_dirs(combined, spec, robot_path, out_dir):
    """The robot's asset directories, relative to the output file's directory."""
    robot_dir = os.path.dirname(os.path.abspath(robot_path))
    compiler = combined.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        combined.insert(0, compiler)
    for attr in ("meshdir", "texturedir"):
        current = getattr(spec, attr) or ""
        if not os.path.isabs(current):
            compiler.set(attr, os.path.relpath(os.path.join(robot_dir, current), out_dir))


def _restore(combined, exact, prefix):
    """Replace the tail's elements in ``combined`` (MuJoCo's rendering) by the exporter's.

    MuJoCo renders the tail's defaults as a class (the tail's "main", under the robot's)
    and writes inherited values out; the exporter's elements get that class instead, so
    that the robot's defaults (a joint armature, an actuator gear) do not leak into them.
    """
    parents = {child: parent for parent in combined.iter() for child in parent}
    visual = [d for d in combined.iter("default") if d.get("class") == f"{prefix}visual"]
    if len(visual) != 1 or parents[visual[0]].get("class") is None:
        raise AttachError(f"the combined model has no default class {prefix + 'visual'!r} under the tail's own")
    main = parents[visual[0]].get("class")
    base = copy.deepcopy(exact.find("worldbody/body"))
    base.set("childclass", main)
    found = [b for b in combined.iter("body") if b.get("name") == base.get("name")]
    if len(found) != 1:
        raise AttachError(f"the combined model has {len(found)} bodies named {base.get('name')!r}")
    holder = parents[found[0]]
    holder[list(holder).index(found[0])] = base
    for section in ("tendon", "actuator", "sensor"):
        mine, theirs = exact.find(section), combined.find(section)
        if mine is None or theirs is None:
            continue
        by_name = {e.get("name"): e for e in mine}
        for i, e in enumerate(list(theirs)):
            if e.get("name") in by_name:
                theirs[i] = copy.deepcopy(by_name[e.get("name")])
                if section != "sensor" and theirs[i].get("class") is None:
                    theirs[i].set("class", main)


# compiled fields that must come out of the combined file as they do from the tail's own
_SAME = {
    "body": ("body_pos", "body_quat", "body_mass", "body_inertia", "body_ipos", "body_iquat"),
    "jnt": ("jnt_type", "jnt_axis", "jnt_pos", "jnt_stiffness", "jnt_limited"),
    "dof": ("dof_damping", "dof_armature", "dof_frictionloss"),
    "site": ("site_pos", "site_quat"),
    "tendon": ("tendon_stiffness", "tendon_lengthspring", "tendon_damping", "tendon_frictionloss",
               "tendon_armature", "tendon_limited", "tendon_num"),
    "actuator": ("actuator_trntype", "actuator_gear", "actuator_gainprm", "actuator_biasprm", "actuator_biastype",
                 "actuator_gaintype", "actuator_dyntype", "actuator_ctrlrange", "actuator_forcerange",
                 "actuator_ctrllimited", "actuator_forcelimited"),
}


def _check_tail(model, tail_model, prefix):
    """Every tail element of ``model`` (the combined one) compiles to what it does in the
    tail's own model; the base's pose is the mount's and is not compared."""
    mujoco = require_mujoco()
    kinds = {"body": (mujoco.mjtObj.mjOBJ_BODY, "nbody"), "jnt": (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
             "site": (mujoco.mjtObj.mjOBJ_SITE, "nsite"), "tendon": (mujoco.mjtObj.mjOBJ_TENDON, "ntendon"),
             "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu")}
    for kind, (obj, count) in kinds.items():
        for i in range(getattr(tail_model, count)):
            name = mujoco.mj_id2name(tail_model, obj, i)
            if not name or name == f"{prefix}base":
                continue
            j = mujoco.mj_name2id(model, obj, name)
            if j < 0:
                raise AttachError(f"the combined model lost the tail's {kind} {name!r}")
            rows = [(field, i, j) for field in _SAME[kind]]
            if kind == "jnt":
                rows += [(field, tail_model.jnt_dofadr[i], model.jnt_dofadr[j]) for field in _SAME["dof"]]
                rows += [("qpos_spring", tail_model.jnt_qposadr[i], model.jnt_qposadr[j])]
            if kind == "tendon" and not tail_model.tendon_stiffness[i].any():
                rows = [r for r in rows if r[0] != "tendon_lengthspring"]   # computed from the pose, and unused
            for field, a, b in rows:
                x, y = getattr(tail_model, field)[a], getattr(model, field)[b]
                if not np.array_equal(x, y):
                    raise AttachError(f"{kind} {name!r} of the combined model differs from the tail's in {field} "
                                      f"({y} instead of {x}): does the robot file's compiler change inertias or "
                                      "masses (inertiafromgeom, settotalmass, boundmass)?")


def attach(robot_path, site, out_path, params=None, prefix="tail_", actuators="position", module=None,
           motor_model=None):
    """The combined model as an MJCF string: the robot of ``robot_path`` with the tail
    mounted at ``site`` (the tail's base frame on the site frame: mount the site with
    x up and z pointing out of the robot). ``out_path`` is where the string will be
    written: asset paths are made relative to it. Other arguments as :func:`mjcf`. The
    result is compiled and its tail checked against the tail's own model.

    :raises AttachError: the robot file does not parse or compile, has no such site, a
        name collides with the tail's, or the robot's compiler settings change the tail.
    """
    mujoco = require_mujoco()
    if not prefix:
        raise AttachError("attaching needs a non-empty prefix, so that the tail's names cannot collide")
    try:
        robot = mujoco.MjSpec.from_file(robot_path)
    except Exception as e:
        raise AttachError(f"{robot_path}: not a MuJoCo model ({str(e).strip()})") from None
    try:
        with suspended():
            robot.compile()
    except Exception as e:
        raise AttachError(f"{robot_path}: does not compile ({str(e).strip()})") from None
    if robot.site(site) is None:
        known = sorted(s.name for s in robot.sites if s.name)
        raise AttachError(f"{robot_path}: no site named {site!r}"
                          + (f" (its sites: {', '.join(known)})" if known else " (it has no named sites)"))
    tail = mujoco.MjSpec.from_string(to_text(build(params, "", actuators, module, motor_model, options=False)))
    try:
        robot.attach(tail, site=site, prefix=prefix)
        with suspended():
            robot.compile()
    except Exception as e:
        raise AttachError(f"{robot_path}: the tail cannot be attached at site {site!r} with prefix {prefix!r} "
                          f"({str(e).strip()})") from None
    out_dir = os.path.dirname(os.path.abspath(out_path))
    with suspended():   # writing recompiles
        combined = ET.fromstring(robot.to_xml())
    _asset_dirs(combined, robot, robot_path, out_dir)
    exact = build(params, prefix, actuators, module, motor_model, options=False)
    _restore(combined, exact, prefix)
    combined.insert(0, copy.deepcopy(next(e for e in exact if e.tag is ET.Comment)))
    text = to_text(combined)
    spec = mujoco.MjSpec.from_string(text)
    spec.modelfiledir = out_dir
    try:
        with suspended():
            model = spec.compile()
            tail_model = mujoco.MjModel.from_xml_string(to_text(exact))
    except Exception as e:
        raise AttachError(f"the combined model does not compile ({str(e).strip()})") from None
    _check_tail(model, tail_model, prefix)
    return text
