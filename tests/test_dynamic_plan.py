"""The dynamic feed-forward: commands learnt on the model carry its tip along the plan."""

import numpy as np
import pytest

import usrt
from usrt.control import ActuationModule
from usrt.control.actuation_module import SetpointLimitError
from usrt.control.dynamic_plan import DynamicPlan, dynamic_setpoints, limited_step, model_response, plan_dynamic_feed_forward
from usrt.control.shape_feedback import ShapeFeedback
from usrt.errors import InputError

from helpers import sweep_q, wrap_angles

STIFFNESS = 2.0e4


def static_plan(tail, module):
    t, q = sweep_q()
    delta = np.array([tail.cable_displacements(x) for x in q])
    sol = tail.static_trajectory(delta)
    tc, dc, Tc, taut = module.resample(t, delta, sol.T, sol.taut)
    sp = module.setpoints(tc, dc, Tc, taut)
    qc = np.array([np.interp(tc, t, q[:, i]) for i in range(tail.nq)]).T
    fb = ShapeFeedback(tail, module, qc, taut, "static")
    u0 = np.array([fb.estimator.readings.paid_out(p) for p in sp.position.astype(float)])
    return tc, qc, fb, u0


def tip_rms(fb, q, q_ref):
    return np.sqrt(np.mean([np.sum((fb.tip(a) - fb.tip(b)) ** 2) for a, b in zip(q, q_ref)]))


def test_the_learnt_commands_bring_the_model_tip_onto_the_plan(tail):
    module = ActuationModule().validate()
    tc, qc, fb, u0 = static_plan(tail, module)
    plan = plan_dynamic_feed_forward(fb, tc, u0, STIFFNESS, iterations=10)
    first, best = plan.tip_rms[0], plan.tip_rms[plan.best]
    # the static plan's commands leave the model's tip tens of millimetres off the plan
    assert first > 0.02
    assert best < 0.35 * first
    # the figure is the model's own response to the commands kept, run afresh
    q, T, Tm = model_response(tail, tc, plan.u, STIFFNESS, 50.0)
    assert tip_rms(fb, q, qc) == pytest.approx(best, rel=1e-6)
    assert np.allclose(T, plan.T)
    assert np.array_equal(Tm, T), "without friction the motors pull the tie-off tensions"
    # as setpoints: within every motor limit, the model's tensions as the torque feed-forward
    sp = dynamic_setpoints(module, plan)
    arm = np.array([m.direction * m.spool_radius / m.gear_ratio for m in module.motors])
    tension = np.array([[T_[m.cable - 1, m.segment - 1] for m in module.motors] for T_ in plan.T])
    assert np.allclose(sp.torque, -tension * arm)


def test_a_rigid_model_is_refused(tail):
    module = ActuationModule().validate()
    tc, qc, fb, u0 = static_plan(tail, module)
    with pytest.raises(InputError, match=r"\[control\] cable_stiffness"):
        plan_dynamic_feed_forward(fb, tc, u0, None)


def test_a_step_beyond_an_acceleration_limit_is_eased_only_where_it_breaks_it(tail):
    module = ActuationModule().validate()
    tc, qc, fb, u0 = static_plan(tail, module)
    T = np.zeros_like(u0)
    # a uniform pay-out everywhere (no speed or acceleration) and one sharp kink at sample 60
    # of segment 1's cable 1: alone it takes that motor beyond its acceleration limit
    step = np.full_like(u0, 1e-4)
    step[60, 0, 0] += 0.05
    plan = DynamicPlan(tc, u0, T, qc)
    with pytest.raises(SetpointLimitError):
        dynamic_setpoints(module, DynamicPlan(tc, u0 + step, T, qc))
    trial = limited_step(module, plan, step, width=21)
    dynamic_setpoints(module, DynamicPlan(tc, trial, T, qc))  # within every limit
    done = trial - u0
    # every other cable, and this one away from the kink, takes the whole step (the kink's
    # acceleration, a central difference of a central difference, reaches two samples either side)
    assert np.allclose(np.delete(done.reshape(len(tc), -1), 0, axis=1), 1e-4, rtol=1e-12, atol=0)
    far = np.abs(np.arange(len(tc)) - 60) >= 21 + 2
    assert np.allclose(done[far, 0, 0], step[far, 0, 0], rtol=1e-12, atol=0)
    assert 0 < done[60, 0, 0] < 0.5 * step[60, 0, 0]


def test_with_friction_the_feed_forward_holds_what_the_motors_pull():
    """The model's motor tensions are its tie-off tensions through the holes' capstan gain,
    exp(s mu Psi) with Psi from the hole positions and s = -tanh(rate / v_eps) at the
    plant's own rates: |s| <= 1 everywhere, and -sign(rate) where a cable runs fast; the
    setpoints' torque feed-forward holds them."""
    mu = 0.15
    tail = usrt.Tail(usrt.Parameters(mu_cable=mu))
    module = ActuationModule().validate()
    tc, qc, fb, u0 = static_plan(tail, module)
    tc, u0 = tc[:80], u0[:80]
    q, T, Tm = model_response(tail, tc, u0, STIFFNESS, 50.0)
    rate = np.gradient(np.array([tail.cable_displacements(x) for x in q]), tc, axis=0)
    fast = 0
    for i in range(len(tc)):
        psi = wrap_angles(tail, q[i])
        for k, end in enumerate(tail.params.tie_off):
            for j in range(3):
                if T[i, j, k] < 0.5:
                    continue
                s = np.log(Tm[i, j, k] / T[i, j, k]) / (mu * psi[:end, j].sum())
                assert abs(s) <= 1 + 1e-9
                if abs(rate[i, j, k]) > 20 * tail.params.v_eps:
                    assert s == pytest.approx(-np.sign(rate[i, j, k]), abs=1e-3), (i, j, k)
                    fast += 1
    assert fast > 50
    plan = DynamicPlan(tc, u0, T, q[:len(tc)], motor_tensions=Tm)
    sp = dynamic_setpoints(module, plan)
    arm = np.array([m.direction * m.spool_radius / m.gear_ratio for m in module.motors])
    tension = np.array([[x[m.cable - 1, m.segment - 1] for m in module.motors] for x in Tm])
    assert np.allclose(sp.torque, -tension * arm)
    assert not np.allclose(Tm, T, rtol=0.05), "friction changes what the motors pull"
