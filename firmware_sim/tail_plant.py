"""The tail itself behind the simulated drives: the closed loop of a hardware-in-the-loop
run through the physics.

Each motor's shaft angle gives its cable's paid-out length, u = (counts - zero_counts) /
counts_per_metre (the actuation module's own mapping, unquantised: the spool turns with
the shaft). The tail on elastic, unilateral cables (:class:`usrt.ElasticPlant`, the
engine's passive dynamics plus the cable forces of all six cables) is integrated in C++
over each cycle, with u a cubic between the shaft angles at the cycle's start and end,
its slopes the mean rates of the last cycle and of this one (u and u' continuous from
one cycle to the next, so IDA goes on without restarting).
Its motor tensions then load the motors for the next cycle: torque = direction * T_motor *
spool_radius / gear_ratio on the shaft, T_motor the tie-off tension through the routing
holes' friction (the tail's ``mu_cable``; the tie-off tension itself without friction).

One cycle, in lockstep: the drives run their position loops for the period under the
cable torques of the cycle's start, then the plant follows the motors over the same
period (a Gauss-Seidel coupling, one cycle of lag in the load the motors feel; through
the gearbox a newton of tension moves a shaft by about a micrometre of cable, so the lag
is far below the drives' own error). Deterministic, like the rest of the lockstep run.
"""

import math
import time

import numpy as np

import usrt
from firmware_sim.loads import ConstantLoad


class TailPlant:
    """Wraps a SimulatedModule: ``poll()`` and ``advance(dt)`` as the module's, so the
    runners step it in the module's place.

    ``actuation``: the usrt.control.ActuationModule whose motors drive the cables;
    ``q0``: the tail's initial shape (default: the static solution for the motors'
    initial paid-out lengths). The default tolerances hold the plant's own error to a
    ten-thousandth, well under what the cables' stretch does to the shape.
    """

    def __init__(self, module, actuation, tail, stiffness=2.0e4, damping=50.0, q0=None, rtol=1e-4, atol=1e-6):
        self.module, self.tail = module, tail
        self.plant = usrt.ElasticPlant(tail, stiffness=stiffness, damping=damping, rtol=rtol, atol=atol)
        self.cables = []  # (drive, segment index, cable index, counts per metre, zero counts, N m per N)
        for m in actuation.motors:
            drive = module.drive(m.node_id, m.axis)
            drive.load = ConstantLoad(0.0)  # set from the plant's tensions every cycle
            self.cables.append((drive, m.segment - 1, m.cable - 1, m.counts_per_metre(), m.zero_counts,
                                m.direction * m.spool_radius / m.gear_ratio))
        u0 = self.paid_out()
        self._rate = np.zeros_like(u0)
        if q0 is None:
            r = tail.solve_static(u0)
            if not r.converged:
                raise usrt.SolverError(f"TailPlant: no static shape for the motors' initial cable lengths "
                                       f"({r.message})", r.status, r.residual)
            q0 = r.q
        self.plant.reset(module.now, q0, None, u0)
        self._apply_tensions()
        # the record, one entry a cycle: module time, q, v, T and T_motor (3, n_segments), cable energy
        self.t, self.q, self.v, self.T = [module.now], [self.plant.q], [self.plant.v], [self.plant.T]
        self.Tm = [self.plant.motor_tensions]
        self.cable_energy = [self.plant.elastic_energy]
        self.wall_s = 0.0  # spent integrating the plant

    def paid_out(self):
        """u (3, n_segments), m: each cable's length paid out by its motor's shaft angle."""
        u = np.zeros((3, self.tail.n_segments))
        for drive, k, j, per_metre, zero, _ in self.cables:
            u[j, k] = (drive.theta * drive.motor.counts_per_rev / (2 * math.pi) - zero) / per_metre
        return u

    def _apply_tensions(self):
        T = self.plant.motor_tensions
        for drive, k, j, _, _, arm in self.cables:
            drive.load.torque = arm * T[j, k]

    def poll(self, timeout=0.0):
        self.module.poll(timeout)

    def advance(self, dt):
        t0, u0 = self.module.now, self.paid_out()
        self.module.advance(dt)
        u1 = self.paid_out()
        started = time.perf_counter()
        # the cable moves as a cubic from the last cycle's mean rate to this one's: continuous
        # in u and u', and free of the position loop's ripple in the shaft speed
        rate = (u1 - u0) / (self.module.now - t0)
        self.plant.advance(self.module.now, [t0, self.module.now], np.stack([u0, u1]), np.stack([self._rate, rate]))
        self.wall_s += time.perf_counter() - started
        self._rate = rate
        self._apply_tensions()
        self.t.append(self.module.now)
        self.q.append(self.plant.q)
        self.v.append(self.plant.v)
        self.T.append(self.plant.T)
        self.Tm.append(self.plant.motor_tensions)
        self.cable_energy.append(self.plant.elastic_energy)

    def energy(self):
        """Energy at each recorded time, J: the tail's (kinetic, gravity, springs, stops)
        plus what the stretched cables store. With the motors held it can only fall."""
        return np.array([self.tail.energy(q, v) for q, v in zip(self.q, self.v)]) + np.array(self.cable_energy)

    def header(self):
        n, cables = self.tail.n_links, [f"{j}_{k}" for k in range(1, self.tail.n_segments + 1) for j in (1, 2, 3)]
        return (["t", "t_trajectory"] + [f"phi{i}" for i in range(1, n + 1)] + [f"theta{i}" for i in range(1, n + 1)] +
                [f"T{c}" for c in cables] + [f"Tm{c}" for c in cables])

    def units(self):
        """The unit of each :meth:`header` column (plant.csv's units row)."""
        n = self.tail.n_links
        return ["s", "s"] + ["rad"] * (2 * n) + ["N"] * (6 * self.tail.n_segments)

    def rows(self, t_offset=None):
        """plant.csv rows; ``t_trajectory`` is the module time less ``t_offset`` (the time
        the first streamed sample was reached), blank without one."""
        for t, q, T, Tm in zip(self.t, self.q, self.T, self.Tm):
            yield ([f"{t:.6f}", "" if t_offset is None else f"{t - t_offset:.6f}"] + [repr(float(x)) for x in q] +
                   [repr(float(x)) for x in T.T.ravel()] + [repr(float(x)) for x in Tm.T.ravel()])
