"""Feedback on the estimated shape while streaming: the tip's error against the plan,
turned into cable corrections added to the planned targets.

Each stream cycle the estimator (:class:`~usrt.control.shape_estimation.ShapeEstimator`)
takes the drives' latest report, which answers the SYNC before: the shape the target sent
two cycles ago has reached. Against the plan's shape at that sample, the tip's error e
(m) asks for a change of the taut cables' displacements through the tail's static
sensitivity there: at fixed load, K dq - J_t^T dT = 0 and J_t dq = d delta_t (K the
engine's ``static_stiffness`` at the estimated tensions, J_t the taut rows of its
analytic ``cable_jacobian``), so dq = S d delta_t, and the tip moves by G d delta_t with
G = P S, P the tip's Jacobian (forward differences of ``kinematics``: the bindings have
none). d delta_t = G^T (G G^T + lambda^2 I)^-1 e, the damped least-squares step; a
slack cable follows the changed shape by its own Jacobian row (J_s S d delta_t), keeping
its margin, so that it never pulls. The taut set is the plan's at that sample: the pairs
the stream commands. With cable friction in the routing holes (``mu_cable > 0``, docs/model.md
section 10) the statics are those of the cables sliding at the plan's rates there: K holds
the chord tensions' stiffness and the tension columns are -J_f^T, each chord's row of J
through its capstan gain (``Tail.cable_tensions``), so that the step is the friction
statics' own.

The correction integrates, ``gain`` of the step a cycle, each cable's within
``max_correction``; in counts it is added to the planned target. The step is low-passed
first (over ``filter_s``: the tail's own lightly damped modes would ring through a loop
with the drives' two cycles of delay, and did at gains of 0.05 a cycle and more: the feedback is for what persists
-- the cables' stretch and sag, a model's error --, the dynamic feed-forward
(:mod:`usrt.control.dynamic_plan`) for the motion), and the correction moves by at most
``max_rate`` (m/s) so that a drive never sees a jump in its target. With gain 0 it stays
0 and the stream is the open-loop one, frame for frame.
"""

import numpy as np

from usrt.control.shape_estimation import ShapeEstimator

LAG_CYCLES = 2     # the report read at a cycle shows the target sent two cycles before
TIP_FD_STEP = 1e-7  # rad: forward differences of the tip position
DAMPING = 1e-3     # m of tip error per m of cable: the damped least squares' lambda


class ShapeFeedback:
    """``tail``, ``module``: the :class:`usrt.Tail` and its ActuationModule;
    ``q_plan`` (samples, nq) and ``taut_plan`` (per sample, the taut cables of each
    segment): the plan at the setpoints' samples; ``estimator``: a ShapeEstimator (or
    the name of its model, made with ``elasticity``); ``gain`` in [0, 1] a cycle;
    ``max_correction``, m; ``filter_s``, s; ``max_rate``, m/s."""

    def __init__(self, tail, module, q_plan, taut_plan, estimator="static", gain=0.0, max_correction=0.005,
                 elasticity=None, filter_s=0.05, max_rate=0.02):
        self.tail, self.module = tail, module
        self.q_plan = np.asarray(q_plan, float)
        self.taut_plan = list(taut_plan)
        if len(self.taut_plan) != len(self.q_plan):
            raise ValueError(f"taut_plan: one entry a sample ({len(self.q_plan)}), got {len(self.taut_plan)}")
        self.estimator = estimator if isinstance(estimator, ShapeEstimator) else \
            ShapeEstimator(tail, module, estimator, elasticity=elasticity)
        self.gain, self.max_correction = float(gain), float(max_correction)
        self.filter_s, self.max_rate = float(filter_s), float(max_rate)
        self._step = None  # the low-passed cable step, m by motor
        readings = self.estimator.readings
        self._place, self._per_metre = readings.place, readings.per_metre
        self.correction = np.zeros(len(module.motors))  # m, by motor
        # with friction, the plan's cable displacements: their rates slide the cables
        self._delta_plan = np.array([tail.cable_displacements(x) for x in self.q_plan]) \
            if tail.params.mu_cable > 0 else None
        self.offsets = (0,) * len(module.motors)        # counts, by motor: what the stream adds to the plan

    def on_cycle(self, controller, stream_index):
        """After the cycle's reports are read: estimate, and in the stream
        (``stream_index`` the sample it sends; None outside) update the offsets."""
        drives = controller.drives
        if any(d.actual is None or d.torque_actual is None for d in drives):
            return
        rated = [d.motor.rated_torque * 1e-3 for d in drives]
        t = controller.clock() - controller.period  # the reports were sampled at the SYNC before
        est = self.estimator.update(t, [d.actual for d in drives], [d.torque_actual * r for d, r in zip(drives, rated)])
        if stream_index is None or not est.converged or self.gain == 0.0:
            return
        s = max(0, stream_index - LAG_CYCLES)
        period = controller.period
        step = self.cable_step(est.q, est.T, self.q_plan[s], self.taut_plan[s], self.plan_rate(s, period))
        if step is None:
            return
        a = period / (self.filter_s + period)
        self._step = step if self._step is None else self._step + a * (step - self._step)
        change = np.clip(self.gain * self._step, -self.max_rate * period, self.max_rate * period)
        c = np.clip(self.correction + change, -self.max_correction, self.max_correction)
        self.correction = c
        self.offsets = tuple(int(v) for v in np.rint(c * self._per_metre))

    def plan_rate(self, s, period):
        """The plan's cable rates at sample s (3, n_segments), m/s, central differences at
        the cycle period; None without friction (they do not enter then)."""
        d = self._delta_plan
        if d is None or len(d) < 2:
            return None
        a, b = max(0, s - 1), min(len(d) - 1, s + 1)
        return (d[b] - d[a]) / ((b - a) * period)

    def tension_jacobian(self, q, J, delta_rate):
        """Minus the static rows' derivative in the tensions, transposed (3 n_segments, nq):
        J itself without friction, else each chord's row through its capstan gain at the
        cable rates ``delta_rate``."""
        if self.tail.params.mu_cable == 0 or delta_rate is None:
            return J
        chords = self.tail.cable_tensions(q, np.ones((3, self.tail.n_segments)), delta_rate)["chords"]
        gain = np.nan_to_num(chords, nan=0.0).transpose(2, 1, 0).reshape(J.shape[0], -1)  # rows 3 k + j
        return J * np.hstack([gain, gain])  # q: phi_1..phi_n, theta_1..theta_n

    def tip(self, q):
        return self.tail.kinematics(q)["disks"][-1]

    def tip_jacobian(self, q):
        p0 = self.tip(q)
        P = np.empty((3, len(q)))
        for i in range(len(q)):
            e = np.zeros(len(q))
            e[i] = TIP_FD_STEP
            P[:, i] = (self.tip(q + e) - p0) / TIP_FD_STEP
        return P, p0

    def cable_step(self, q, T, q_ref, taut, delta_rate=None):
        """The change of each motor's cable (m, by motor) that moves the tip from the
        shape q (tie-off tensions T) to q_ref's, with the plan's taut set; None without
        one. ``delta_rate`` (3, n_segments), m/s: the cables' rates, through which the
        routing holes' friction enters (None: still cables, frictionless statics)."""
        if taut is None:
            return None
        S = self.tail.n_segments
        rows = [3 * k + (j - 1) for k in range(S) for j in taut[k]]  # Jacobian-row order
        if not rows:
            return None
        J = self.tail.cable_jacobian(q)
        K = self.tail.static_stiffness(q, T, delta_rate)
        n, r = len(q), len(rows)
        Jt, Jf = J[rows], self.tension_jacobian(q, J, delta_rate)[rows]
        # [K, -J_f,t^T; J_t, 0] [dq; dT] = [0; d delta_t]: dq = S d delta_t. Least squares, as
        # the three cables of a segment all taut (the engine's switch may hold them so) have
        # dependent rows: their changes are not free, and the step keeps to those the shape can make
        A = np.block([[K, -Jf.T], [Jt, np.zeros((r, r))]])
        rhs = np.vstack([np.zeros((n, r)), np.eye(r)])
        try:
            sens, _, rank, _ = np.linalg.lstsq(A, rhs, rcond=None)
        except np.linalg.LinAlgError:
            return None
        # each segment with three taut cables drops the rank by one; any further drop is a
        # singular shape, whose least-squares answer would be a step the shape cannot make
        if rank < n + r - sum(len(taut[k]) == 3 for k in range(S)):
            return None
        sens = sens[:n]
        P, p = self.tip_jacobian(q)
        e = self.tip(q_ref) - p
        G = P @ sens
        d_taut = G.T @ np.linalg.solve(G @ G.T + DAMPING ** 2 * np.eye(3), e)
        d_all = J @ (sens @ d_taut)  # every cable, taut ones exactly d_taut
        d_all[rows] = d_taut
        return np.array([d_all[3 * k + j] for j, k in self._place])
