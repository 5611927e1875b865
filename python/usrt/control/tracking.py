"""What a CAN run streams beyond the static plan, as ``usrt-run --can`` sets it up: the
dynamic feed-forward (:mod:`usrt.control.dynamic_plan`) in place of the static plan's
commands, and the feedback on the estimated shape
(:class:`~usrt.control.shape_feedback.ShapeFeedback`), from the module file's
``[control]`` table and the command line."""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from usrt.control.cable_readings import CableElasticity
from usrt.control.dynamic_plan import DynamicPlan, dynamic_setpoints, plan_dynamic_feed_forward
from usrt.control.shape_feedback import ShapeFeedback
from usrt.errors import InputError


@dataclass
class Tracking:
    """``setpoints``: what is streamed; ``feedback``: None for the open loop (gain 0);
    ``plan``: the dynamic plan, None without the dynamic feed-forward."""

    setpoints: object
    feedback: Optional[ShapeFeedback]
    plan: Optional[DynamicPlan]
    settings: object

    def summary(self):
        s = self.settings
        section = {"feedback_gain": s.feedback_gain, "estimator": s.estimator if s.feedback_gain else None,
                   "cable_stiffness_N_per_m": s.cable_stiffness, "dynamic_feed_forward": None}
        if self.plan is not None:
            section["dynamic_feed_forward"] = {"iterations": len(self.plan.tip_rms) - 1, "kept": self.plan.best,
                                               "model_tip_rms_m": {"static_plan": self.plan.tip_rms[0],
                                                                   "kept": self.plan.tip_rms[self.plan.best]}}
        return section


def prepare_tracking(tail, module, setpoints, t_plan, q_plan, taut, settings, dynamic=False, plant_damping=50.0):
    """``setpoints``: the static plan's at the cycle rate; ``t_plan``, ``q_plan``: the
    solution's times and shapes; ``taut``: the taut sets at the setpoints' samples;
    ``settings``: a ControlSettings (gain, estimator, cable stiffness); ``dynamic``: learn
    the dynamic feed-forward on the model of the cables (``cable_stiffness``, damping
    ``plant_damping``).

    :raises InputError: the dynamic feed-forward without a cable stiffness, or its
        commands beyond a motor's limits."""
    t = setpoints.t
    q = np.array([np.interp(t, t_plan, q_plan[:, i]) for i in range(q_plan.shape[1])]).T
    if not (settings.feedback_gain or dynamic):
        return Tracking(setpoints, None, None, settings)
    elasticity = CableElasticity(settings.cable_stiffness, settings.toe_tension)
    fb = ShapeFeedback(tail, module, q, taut, settings.estimator, gain=settings.feedback_gain,
                       max_correction=settings.max_correction, elasticity=elasticity)
    plan = None
    if dynamic:
        if settings.cable_stiffness is None:
            raise InputError("--dynamic-feed-forward needs the cables' stiffness: the module file's [control] "
                             "cable_stiffness (with --plant, the plant's --cable-stiffness)")
        u0 = np.array([fb.estimator.readings.paid_out(p) for p in setpoints.position.astype(float)])
        plan = plan_dynamic_feed_forward(fb, t, u0, settings.cable_stiffness, plant_damping, settings.toe_tension)
        setpoints = dynamic_setpoints(module, plan)
        fb.taut_plan = plan.taut()
    return Tracking(setpoints, fb if settings.feedback_gain else None, plan, settings)
