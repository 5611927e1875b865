"""The exported tail moving on its own in MuJoCo: no actuation, a fixed base, from a given
state, sampled at the output times. The check of an export against the engine's
``tail.simulate_passive`` and the MuJoCo side of the benchmarks."""

import numpy as np

from usrt.export.coordinates import TailCoordinates, require_mujoco
from usrt.export.mjcf import mjcf
from usrt.export.passive import passive_callback


class FreeMotion:
    """A compiled model of ``params`` (actuators none) to run again at several time steps.

    ``exact``: the exact passive moments through the callback (else MuJoCo's native
    approximation); ``integrator``: a ``mujoco.mjtIntegrator`` (RK4 by default).
    """

    def __init__(self, params, exact=True, integrator=None):
        mujoco = require_mujoco()
        self.params = params
        self.exact = exact
        self.model = mujoco.MjModel.from_xml_string(mjcf(params, actuators="none"))
        self.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4 if integrator is None else integrator
        self.data = mujoco.MjData(self.model)
        self.coords = TailCoordinates(self.model, params.n_links)

    def run(self, q0, v0, t_out, timestep):
        """q at the times ``t_out`` (uniform, from 0), from (q0, v0) at t = 0: (len(t_out), 2n).

        :raises ValueError: ``t_out`` does not start at 0, is not uniform, or its spacing is
            not a whole number of ``timestep``.
        """
        mujoco = require_mujoco()
        t_out = np.asarray(t_out, dtype=float)
        spacing = np.diff(t_out)
        if t_out.ndim != 1 or len(t_out) < 2 or t_out[0] != 0.0 or np.ptp(spacing) > 1e-9 * spacing[0]:
            raise ValueError("t_out: uniform output times from 0 are needed")
        per_output = int(round(spacing[0] / timestep))
        if per_output < 1 or abs(per_output * timestep - spacing[0]) > 1e-9 * spacing[0]:
            raise ValueError(f"timestep {timestep:g} s does not divide the output spacing {spacing[0]:g} s")
        model, data = self.model, self.data
        model.opt.timestep = timestep
        mujoco.mj_resetData(model, data)
        self.coords.set_state(data, q0, v0)
        out = [self.coords.q(data)]
        callback = passive_callback(model, self.params) if self.exact else None
        try:
            for _ in range(len(t_out) - 1):
                for _ in range(per_output):
                    mujoco.mj_step(model, data)
                out.append(self.coords.q(data))
        finally:
            if callback is not None:
                callback.uninstall()
        return np.array(out)
