"""The passive joint moments MuJoCo cannot express natively, installed through
``mjcb_passive``: docs/model.md section 3's compression spring (k_cp beta / sin beta), damping
(the roll-free relative angular velocity) and joint stop, per joint i, as generalised
forces on (phi_i, theta_i):

    spring  -k_cp (beta / sin beta) (sin phi cos theta, cos phi sin theta)
    damping -c_dmp (phi', cos^2 phi theta')
    stop    -k0 (beta - beta_lim) / sin beta (sin phi cos theta, cos phi sin theta)
            -c1 (beta - beta_lim) (phi', cos^2 phi theta'),   beta > beta_lim only

with cos beta = cos phi cos theta. (sin phi cos theta, cos phi sin theta) / sin beta is the
gradient of beta, so the spring is exactly the gradient of 1/2 k_cp beta^2; and the yaw
axis is R_i e_x, at an angle phi to the pitch frame's x axis, hence cos^2 phi.

MuJoCo goes on computing its native approximation of the same loads (hinge stiffness and
damping, see the model file's comment); the callback adds the exact forces minus that
native part, read from the model at each call, so the total ``qfrc_passive`` is exact and
nothing is counted twice. Keeping the native damping lets the implicit integrators treat
its bulk implicitly; only the difference (c_dmp sin^2 phi on the yaw rate, and the stop's
damping) is explicit. The model is not modified. ``qfrc_spring`` and ``qfrc_damper`` and
MuJoCo's potential energy still show the native parts. MuJoCo's spring and damper disable
flags switch the exact springs (and stop stiffness) and dampers (and stop damping) off
with the native ones.

MuJoCo has one passive callback per process: installations are kept per model and
dispatched from it, and a callback set before the first one is called first. MuJoCo's
Python bindings cannot hand a model that is being compiled to a Python callback, so while
any is installed no model compiles ("engine error: Python exception raised"): compile
first, or inside :func:`suspended`.
"""

from contextlib import contextmanager

import numpy as np

from usrt.export.coordinates import TailCoordinates, require_mujoco

_installed = {}     # model address -> (model, [ExactPassive])
_previous = None    # the passive callback set before ours


def _dispatch(model, data):
    if _previous is not None:
        _previous(model, data)
    entry = _installed.get(model._address)
    if entry is not None:
        for tail in entry[1]:
            tail.apply(data)


class ExactPassive:
    """The exact passive moments of one tail (``prefix``) in one compiled model.

    ``forces(q, v)`` evaluates them (usrt's order); :func:`passive_callback` installs
    them. Use as a context manager or call :meth:`uninstall`.
    """

    def __init__(self, model, params, prefix="tail_"):
        self.model = model
        self.coords = TailCoordinates(model, params.n_links, prefix)
        self.k_cp = np.asarray(params.k_cp, float)
        self.c_dmp = np.asarray(params.c_dmp, float)
        self.beta_lim, self.k0, self.c1 = params.beta_lim, params.k0, params.c1
        bits = require_mujoco().mjtDisableBit
        self._spring_off, self._damper_off = int(bits.mjDSBL_SPRING), int(bits.mjDSBL_DAMPER)
        self.installed = False

    def forces(self, q, v, springs=True, dampers=True):
        """Spring + damping + stop generalised forces (2n,), N m, at usrt's q and v."""
        n = self.coords.n_links
        phi, theta, dphi, dtheta = q[:n], q[n:], v[:n], v[n:]
        sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        g_phi, g_theta = sp * ct, cp * st                 # sin(beta) * d beta / d(phi, theta)
        sin_beta = np.sqrt(st * st + g_phi * g_phi)       # |e_z x Q e_z|, accurate near 0
        beta = np.arctan2(sin_beta, cp * ct)
        b2 = beta * beta
        small = beta < 1e-3                               # beta / sin(beta) by its series there
        ratio = np.where(small, 1.0 + b2 / 6.0 + 7.0 * b2 * b2 / 360.0,
                         beta / np.where(small, 1.0, sin_beta))
        over = np.maximum(beta - self.beta_lim, 0.0)
        stiff = (self.k_cp * ratio + self.k0 * over / np.where(over > 0, sin_beta, 1.0)) if springs else 0.0
        damp = (self.c_dmp + self.c1 * over) if dampers else 0.0
        return np.concatenate([-stiff * g_phi - damp * dphi, -stiff * g_theta - damp * cp * cp * dtheta])

    def apply(self, data):
        m, c = self.model, self.coords
        q, v = data.qpos[c.qpos], data.qvel[c.dof]
        springs = not m.opt.disableflags & self._spring_off
        dampers = not m.opt.disableflags & self._damper_off
        native = np.zeros(len(c.dof))
        if springs:
            native -= m.jnt_stiffness[c.joints] * (q - m.qpos_spring[c.qpos])
        if dampers:
            native -= m.dof_damping[c.dof] * v
        data.qfrc_passive[c.dof] += self.forces(q, v, springs, dampers) - native

    def install(self):
        global _previous
        if self.installed:
            raise ValueError("this callback is already installed")
        mujoco = require_mujoco()
        entry = _installed.setdefault(self.model._address, (self.model, []))
        if any(t.coords.prefix == self.coords.prefix for t in entry[1]):
            raise ValueError(f"the exact passive forces of tail {self.coords.prefix!r} are already installed "
                             "on this model")
        entry[1].append(self)
        current = mujoco.get_mjcb_passive()
        if current is not _dispatch:
            _previous = current
            mujoco.set_mjcb_passive(_dispatch)
        self.installed = True
        return self

    def uninstall(self):
        """Remove the callback for this tail (MuJoCo's native forces remain). A no-op when
        not installed."""
        global _previous
        if not self.installed:
            return
        mujoco = require_mujoco()
        m = self.model
        entry = _installed[m._address]
        entry[1].remove(self)
        if not entry[1]:
            del _installed[m._address]
        if not _installed:
            if mujoco.get_mjcb_passive() is _dispatch:
                mujoco.set_mjcb_passive(_previous)
            _previous = None
        self.installed = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.uninstall()


def passive_callback(model, params, prefix="tail_"):
    """Install the exact compression-spring, damping and stop moments of the tail named
    by ``prefix`` in ``model`` (mujoco.MjModel compiled from :func:`usrt.export.mjcf`,
    alone or attached to a robot), for every mj_step / mj_forward on that model.

    Returns the installed :class:`ExactPassive`; ``.uninstall()`` (or leaving a ``with``
    block) removes it. Works with every integrator; with the implicit ones MuJoCo's
    native damping is implicit and the callback's correction explicit.

    Compile models before installing it, or inside :func:`suspended` (see the module's
    note).

    :raises ValueError: the model has no such tail, or it is installed already.
    """
    return ExactPassive(model, params, prefix).install()


@contextmanager
def suspended():
    """No Python passive callback inside the block (any installed one is back after it),
    so that models can be compiled."""
    mujoco = require_mujoco()
    current = mujoco.get_mjcb_passive()
    mujoco.set_mjcb_passive(None)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(current)
