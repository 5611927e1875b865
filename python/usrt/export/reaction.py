"""MuJoCo's view of the load the tail puts on its base: the body wrench of docs/model.md
section 8, from MuJoCo's own recursive Newton-Euler pass (mj_rnePostConstraint).

``cfrc_int`` of the base body (massless: the export gives it no inertia) is the spatial
force that the body it is fixed to exerts on the base and the links together, about the
tree's centre of mass in world axes. The springs and cables run between the base and the
links, so whether MuJoCo counts their forces as body forces (``cfrc_ext``, as MuJoCo 4
does) or only as joint forces, they cancel inside that subtree, as docs/model.md section 8
says. The body wrench is its opposite, moved to joint 1 (the base body's origin) and
turned into base axes. The tail's geoms are visual (no contacts), so nothing else loads
the tail.
"""

import copy

import numpy as np

from usrt.export.coordinates import TailCoordinates, require_mujoco


def base_reaction(model, q, v, vdot, n_links=6, prefix="tail_", data=None):
    """Force (3,) N and moment (3,) N m that the tail exerts on its base, about joint 1 in
    base axes, moving with usrt's q, v = q', vdot = q'' (rad, rad/s, rad/s^2).

    ``model``: a compiled MuJoCo model holding the tail (alone or on a robot). The rest of
    the state, the robot's positions, velocities and accelerations (qpos, qvel, qacc), is
    taken from ``data`` (copied, not changed); default the model's reference
    configuration at rest.
    """
    mujoco = require_mujoco()
    coords = TailCoordinates(model, n_links, prefix)
    d = mujoco.MjData(model) if data is None else copy.copy(data)
    coords.set_state(d, q, v)
    mujoco.mj_fwdPosition(model, d)
    mujoco.mj_fwdVelocity(model, d)
    d.qacc[:] = 0.0 if data is None else data.qacc
    d.qacc[coords.dof] = np.asarray(vdot, float)
    mujoco.mj_rnePostConstraint(model, d)
    b = coords.base
    torque, force = d.cfrc_int[b, :3], d.cfrc_int[b, 3:]
    about = d.subtree_com[model.body_rootid[b]]
    moment_origin = torque + np.cross(about - d.xpos[b], force)   # on the tail, about joint 1
    R = d.xmat[b].reshape(3, 3)                                    # world <- base
    return -R.T @ force, -R.T @ moment_origin
