"""Where the tail's coordinates sit in a compiled MuJoCo model: usrt orders q as
(phi_1..phi_n, theta_1..theta_n), MuJoCo's qpos follows the body tree (phi_1, theta_1,
phi_2, ...), and in a robot model the tail's dofs sit among the robot's."""

import numpy as np

from usrt.export.mjcf import names


def require_mujoco():
    try:
        import mujoco
    except ImportError as e:
        raise ImportError("usrt.export needs MuJoCo for this: pip install 'usrt[mujoco]'") from e
    return mujoco


class TailCoordinates:
    """Addresses of the tail's hinges in ``model`` (mujoco.MjModel), in usrt's q order.

    ``qpos``, ``dof`` (2n,) int arrays: ``data.qpos[c.qpos]`` is usrt's q.
    :raises ValueError: a hinge of the tail is not in the model (wrong prefix or n_links).
    """

    def __init__(self, model, n_links, prefix="tail_"):
        mujoco = require_mujoco()
        nm = names(prefix, n_links, [])
        joints = []
        for name in nm["pitch"] + nm["yaw"]:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"joint '{name}' is not in the model: is the prefix {prefix!r} and are there "
                                 f"{n_links} links?")
            if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
                raise ValueError(f"joint '{name}' is not a hinge")
            joints.append(jid)
        self.n_links = n_links
        self.prefix = prefix
        self.joints = np.array(joints, dtype=int)
        self.qpos = np.array(model.jnt_qposadr[self.joints], dtype=int)
        self.dof = np.array(model.jnt_dofadr[self.joints], dtype=int)
        self.base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, nm["base"])
        if self.base < 0:
            raise ValueError(f"body '{nm['base']}' is not in the model")

    def set_state(self, data, q, v=None):
        """Write usrt's q (and v) into ``data.qpos`` (and ``data.qvel``)."""
        data.qpos[self.qpos] = np.asarray(q, float)
        if v is not None:
            data.qvel[self.dof] = np.asarray(v, float)

    def q(self, data):
        return np.array(data.qpos[self.qpos])

    def v(self, data):
        return np.array(data.qvel[self.dof])

    def matrix(self, full):
        """The tail's block of an (nv, nv) matrix, rows and columns in usrt's order."""
        return np.asarray(full)[np.ix_(self.dof, self.dof)]
