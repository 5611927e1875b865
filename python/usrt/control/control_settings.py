"""The ``[control]`` table of a module file: feedback on the estimated shape while
streaming (:class:`~usrt.control.shape_feedback.ShapeFeedback`). The default gain, 0, is
the open-loop stream, frame for frame."""

import math
from dataclasses import dataclass, fields
from typing import Optional

from usrt.errors import InputError

ESTIMATORS = ("static", "kalman")


@dataclass
class ControlSettings:
    feedback_gain: float = 0.0          # per cycle, of the cable correction the tip error asks for (0: open loop)
    estimator: str = "static"           # the shape estimator the feedback uses: static or kalman
    max_correction: float = 0.005       # m, the most a cable's command is moved from the plan
    cable_stiffness: Optional[float] = None  # N/m, the cables' axial stiffness (unset: rigid, the engine's model)
    toe_tension: float = 1.0            # N, where the cables' toe ends (with cable_stiffness)

    def validate(self):
        g = self.feedback_gain
        if not (_real(g) and 0 <= g <= 1):
            raise InputError(f"[control] feedback_gain must be a number in [0, 1] (a fraction a cycle), got {g!r}")
        if self.estimator not in ESTIMATORS:
            raise InputError(f"[control] estimator must be one of {', '.join(ESTIMATORS)}, got {self.estimator!r}")
        if not (_real(self.max_correction) and math.isfinite(self.max_correction) and self.max_correction > 0):
            raise InputError(f"[control] max_correction must be a finite length > 0 (m), got {self.max_correction!r}")
        k = self.cable_stiffness
        if k is not None and not (_real(k) and math.isfinite(k) and k > 0):
            raise InputError(f"[control] cable_stiffness must be a finite number > 0 (N/m), got {k!r}")
        if not (_real(self.toe_tension) and math.isfinite(self.toe_tension) and self.toe_tension >= 0):
            raise InputError(f"[control] toe_tension must be a finite number >= 0 (N), got {self.toe_tension!r}")
        return self


def _real(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


CONTROL_FIELDS = [f.name for f in fields(ControlSettings)]
