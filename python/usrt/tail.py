"""``usrt.Tail``: the engine's tail (:class:`usrt._core.Tail`) with the Python side of
its contract -- every failure of a dynamic run raised as :class:`usrt.SimulationError`,
including those of its start (no consistent initial state, a singular initial block
system), which the engine raises as a bare RuntimeError --, the sampled workspace
(:mod:`usrt.workspace`), and pickling (its parameters, static and task options), so
that tails travel to worker processes."""

from usrt import _core
from usrt.errors import SimulationError


def _simulation_error(e, t):
    return SimulationError(f"{e} (at the start, t = {t:g} s: nothing was integrated)", t=t, flag="initial_state",
                           partial=None)


class Tail(_core.Tail):
    __doc__ = _core.Tail.__doc__

    def simulate(self, trajectory, t_out, q0=None, v0=None, options=None, progress=None, base=None, body=None,
                 body_state=None):
        try:
            return super().simulate(trajectory, t_out, q0=q0, v0=v0, options=options, progress=progress, base=base,
                                    body=body, body_state=body_state)
        except SimulationError:
            raise
        except RuntimeError as e:
            raise _simulation_error(e, trajectory.t_begin) from None

    simulate.__doc__ = _core.Tail.simulate.__doc__

    def simulate_passive(self, q0, v0, t_end, t_out=None, options=None, base=None, body=None, body_state=None):
        try:
            return super().simulate_passive(q0, v0, t_end, t_out=t_out, options=options, base=base, body=body,
                                            body_state=body_state)
        except SimulationError:
            raise
        except RuntimeError as e:
            raise _simulation_error(e, 0.0) from None

    simulate_passive.__doc__ = _core.Tail.simulate_passive.__doc__

    def workspace(self, n=2000, points_per_ray=8, base=None):
        """About ``n`` reachable tip points of the static model, sampled over the cable
        displacements up to the stops, with the boundary (a joint at its stop):
        a :class:`usrt.workspace.Workspace`. ``base``: a still, tilted base (a BasePose or
        BaseMotion.still; None: level), whose gravity the statics see. usrt-workspace draws
        and writes it."""
        from usrt.workspace import workspace

        return workspace(self, n, points_per_ray, base=base)

    def __reduce__(self):
        return _rebuild_tail, (self.params, self.static_options, self.task_options)


def _rebuild_tail(params, static_options, task_options):
    tail = Tail(params)
    tail.static_options = static_options
    tail.task_options = task_options
    return tail
