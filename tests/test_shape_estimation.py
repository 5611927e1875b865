"""The shape estimator against states it must return: the engine's statics, the DAE's
dynamic response, and the error bound that encoder quantisation and torque noise allow."""

import numpy as np
import pytest

import usrt
from usrt.control import ActuationModule, CableElasticity, ShapeEstimator
from usrt.control.motor_model import MotorModel
from usrt.control.shape_estimation import read_drive_reports
from usrt.errors import InputError

from helpers import sweep_q

FRICTIONLESS = MotorModel(viscous_friction=0.0)  # perfect readings: torque actual is -arm T exactly
SLACK_MARGIN = 2e-3


@pytest.fixture
def module():
    return ActuationModule().validate()


def readings_of(est, delta, T):
    """The reports of perfect drives for a shape whose taut cables have displacement
    ``delta`` and tensions T: positions (unrounded counts) paying out delta less the
    elongation, slack cables paid out by the margin; torques that hold the tensions."""
    u = delta - est.elasticity.elongation(T)
    u = np.where(T > 0, u, delta + SLACK_MARGIN)
    return est.readings.counts(u), -est.readings.arm * est.readings.to_motors(T)


def sweep_samples(tail, stride=50):
    t, q = sweep_q()
    return [tail.cable_displacements(x) for x in q[::stride]]


@pytest.mark.parametrize("stiffness", [None, 2.0e4])
def test_static_estimate_is_the_static_solution(tail, module, stiffness):
    """Perfect drives at rest: the estimate is the engine's static solution, to its
    tolerance, rigid cables or elastic ones (their elongation read from the tension)."""
    est = ShapeEstimator(tail, module, "static", elasticity=CableElasticity(stiffness), motor=FRICTIONLESS)
    for s, delta in enumerate(sweep_samples(tail)):
        truth = tail.solve_static(delta)
        assert truth.converged
        e = est.update(0.01 * s, *readings_of(est, delta, truth.T))
        assert e.converged and e.taut == truth.taut
        assert np.abs(e.q - truth.q).max() < 1e-9
        assert np.abs(e.T - truth.T).max() < 1e-6


def test_kalman_holds_a_static_state_to_solver_tolerance(tail, module):
    delta = sweep_samples(tail)[2]
    truth = tail.solve_static(delta)
    est = ShapeEstimator(tail, module, "kalman", motor=FRICTIONLESS)
    reading = readings_of(est, delta, truth.T)
    for s in range(50):
        e = est.update(0.004 * s, *reading)
    assert np.abs(e.q - truth.q).max() < 1e-10
    assert np.abs(e.v).max() < 1e-8
    assert np.abs(e.T - truth.T).max() < 1e-8


def dynamic_truth(tail, period):
    """The DAE's response to the reference sweep's displacements, sampled every period."""
    t, q = sweep_q()
    delta = np.array([tail.cable_displacements(x) for x in q])
    tc = np.arange(0.0, t[-1] + 1e-9, period)
    d = np.stack([np.stack([np.interp(tc, t, delta[:, j, k]) for k in range(2)], axis=1) for j in range(3)],
                 axis=1)
    return tail.simulate(usrt.Trajectory(tc, delta_des=d), tc)


def kalman_error(tail, module, period, noise_rng=None):
    r = dynamic_truth(tail, period)
    est = ShapeEstimator(tail, module, "kalman", motor=FRICTIONLESS)
    worst = 0.0
    for s in range(len(r.t)):
        counts, torque = readings_of(est, r.delta[s], r.T[s])
        if noise_rng is not None:
            counts, torque = np.rint(counts), torque + noise_rng.uniform(-TORQUE_NOISE, TORQUE_NOISE, len(torque))
        e = est.update(r.t[s], counts, torque)
        worst = max(worst, np.abs(e.q - r.q[s]).max())
    return worst


# Stated bound: perfect drives at 250 Hz, the filter within 1.5 mrad of the DAE over the sweep.
# Its prediction holds each cable's tension over the cycle (a random walk) while the DAE's
# varies within it: an error first order in the period, halved at 500 Hz.
KALMAN_BOUND = 1.5e-3


def test_kalman_follows_the_dynamic_model(tail, module):
    at_250 = kalman_error(tail, module, 0.004)
    at_500 = kalman_error(tail, module, 0.002)
    assert at_250 < KALMAN_BOUND
    assert at_500 < 0.6 * at_250


TORQUE_NOISE = 2e-3  # N m, uniform: 2 N of cable at the default spool and gear


def static_sensitivity(tail, delta, h=1e-7):
    """d q / d delta by central differences of the engine's statics, (nq, 3, n_segments)."""
    base = tail.solve_static(delta)
    S = np.zeros((tail.nq, 3, tail.n_segments))
    for j in range(3):
        for k in range(tail.n_segments):
            e = np.zeros_like(delta)
            e[j, k] = h
            plus = tail.solve_static(delta + e, q0=base.q, T0=base.T, taut=base.taut)
            minus = tail.solve_static(delta - e, q0=base.q, T0=base.T, taut=base.taut)
            S[:, j, k] = (plus.q - minus.q) / (2 * h)
    return base, S


def test_static_estimate_error_is_bounded_under_noise(tail, module):
    """Encoder quantisation (half a count of paid-out length, 0.77 um) and a uniform torque
    noise of +-TORQUE_NOISE (+-2 N, read as +-e'(T) of elongation: 0.1 mm at 2e4 N/m) move
    each cable's displacement by at most du + dT / k; to first order the shape moves by
    at most sum_c |dq/d delta_c| of that, the sensitivity taken from the statics by
    finite differences. Stated bound: that, with 10 % for the second order."""
    k = 2.0e4
    est = ShapeEstimator(tail, module, "static", elasticity=CableElasticity(k), motor=FRICTIONLESS)
    half_count = 0.5 / est.readings.per_metre[0]
    rng = np.random.default_rng(7)
    for delta in sweep_samples(tail, stride=100):
        truth, S = static_sensitivity(tail, delta)
        taut = truth.T > 0
        # the elongation the noise reads: past the toe, dT / k
        spread = half_count + np.where(taut, (TORQUE_NOISE / abs(est.readings.arm[0])) / k, 0.0)
        bound = 1.1 * np.abs(S).reshape(tail.nq, -1) @ spread.ravel()
        worst = np.zeros(tail.nq)
        for _ in range(10):
            est.reset()
            counts, torque = readings_of(est, delta, truth.T)
            counts = np.rint(counts)
            torque = torque + rng.uniform(-TORQUE_NOISE, TORQUE_NOISE, len(torque))
            e = est.update(0.0, counts, torque)
            assert e.converged
            worst = np.maximum(worst, np.abs(e.q - truth.q))
        assert (worst <= bound).all(), (worst, bound)
        assert worst.max() > 0.05 * bound.max()  # the noise does move the estimate: the bound is not vacuous


def test_kalman_error_under_noise_stays_within_its_bound(tail, module):
    """The same quantisation and torque noise on the dynamic sweep: the filter weighs a
    tension reading at 200 N (its torque readings are poor during fast motion), so the
    noise adds little to its perfect-drive error: within the same bound."""
    assert kalman_error(tail, module, 0.004, np.random.default_rng(3)) < KALMAN_BOUND


def test_an_unconverged_solve_is_nan_with_its_status(tail, module):
    est = ShapeEstimator(tail, module, "static", motor=FRICTIONLESS)
    counts = est.readings.counts(np.full((3, 2), -0.2))  # every cable hauled in by 20 cm: no shape
    e = est.update(0.0, counts, np.zeros(6))
    assert not e.converged and np.isnan(e.q).all() and np.isnan(e.T).all() and e.status != "converged"
    delta = sweep_samples(tail)[0]
    truth = tail.solve_static(delta)
    e = est.update(0.004, *readings_of(est, delta, truth.T))  # and it searches again afterwards
    assert e.converged and np.abs(e.q - truth.q).max() < 1e-9


def test_readings_take_the_friction_out(module):
    """A shaft turning at constant speed w against friction b: the torque it makes is
    b w - arm T, and the reading gives T back."""
    from usrt.control.cable_readings import CableReadings

    r = CableReadings(module, 2, MotorModel(viscous_friction=1e-4))
    T = np.array([[5.0, 0.0], [12.0, 7.0], [0.0, 30.0]])
    w = 150.0  # rad/s
    arm = r.arm
    for s in range(3):
        counts = s * 0.004 * w / r.rad_per_count
        u, Tr = r.read(s * 0.004, counts, 1e-4 * w - arm * r.to_motors(T))
    assert np.allclose(Tr, T, atol=1e-9)
    assert np.allclose(u, r.paid_out(counts))


def test_a_recorded_log_is_estimated(tmp_path, module, tail):
    """can_log.csv as the controller writes it: read back in the module's motor order,
    and estimated."""
    from usrt.control.cycle_log import CycleLog

    delta = sweep_samples(tail)[1]
    truth = tail.solve_static(delta)
    est = ShapeEstimator(tail, module, "static", motor=FRICTIONLESS)
    counts, torque = readings_of(est, delta, truth.T)
    log = CycleLog(module.motors)
    log.open(tmp_path / "can_log.csv")
    rated = np.array([m.rated_torque * 1e-3 for m in module.motors])
    for c in range(5):
        log.record(c, 0.004 * c, "stream", [0] * 6, [int(round(x)) for x in counts], [0] * 6, [0] * 6,
                   [int(round(x)) for x in torque / rated], [5] * 6, [15] * 6, [0] * 6)
    log.close()
    reports = read_drive_reports(tmp_path / "can_log.csv", module)
    assert len(reports[0]) == 5 and np.allclose(reports[1][0], np.rint(counts))
    run = est.run(reports)
    assert run.converged.all()
    # the log rounds to counts and to per mille: the estimate is within what that moves
    assert np.abs(run.q - truth.q).max() < 1e-3
    other = ActuationModule().validate()
    other.motors[0].name = "x1"
    with pytest.raises(InputError, match="no rows of motor 'x1'"):
        read_drive_reports(tmp_path / "can_log.csv", other)


def test_bad_settings_are_named(tail, module):
    with pytest.raises(InputError, match="model must be one of static, kalman"):
        ShapeEstimator(tail, module, "ukf")
    with pytest.raises(InputError, match="cable stiffness"):
        CableElasticity(-1.0)


def test_with_cable_friction_the_motor_tensions_read_are_tie_off_tensions(module):
    """A quasi-static pull with mu_cable > 0 on elastic cables: the drives hold the motor
    tensions (the tie-off tensions through every hole's capstan gain, by the test's own
    implementation), and the static estimate, which takes the gain back out at the cables'
    rates, returns the statics with friction at those rates; reading the motor tensions
    as tie-off ones would misplace the shape by their extra elongation."""
    from helpers import capstan_motor_tensions

    p = usrt.Parameters()
    p.mu_cable = 0.15
    tail = usrt.Tail(p)
    elasticity = CableElasticity(2.0e4)
    dt = 0.004
    t = dt * np.arange(40)
    q_path = np.zeros((len(t), tail.nq))
    q_path[:, 6:] = np.radians(4.0 + 100.0 * t)[:, None]       # every theta, 25 deg/s
    delta = np.array([tail.cable_displacements(x) for x in q_path])
    rate = np.gradient(delta, t, axis=0)
    truth = tail.static_trajectory(delta, delta_rate_seq=rate)
    assert truth.converged.all()
    est = ShapeEstimator(tail, module, "static", elasticity=elasticity, motor=FRICTIONLESS)
    gain_seen = []
    for s in range(len(t)):
        q, T = truth.q[s], truth.T[s]
        v = (truth.q[s] - truth.q[s - 1]) / dt if s else np.zeros(tail.nq)
        pulled = capstan_motor_tensions(tail, q, v, T)
        u = np.where(T > 0, delta[s] - elasticity.elongation(T), delta[s] + SLACK_MARGIN)
        e = est.update(t[s], est.readings.counts(u), -est.readings.arm * est.readings.to_motors(pulled))
        if s >= 2:  # the cables' rates known from two reports
            assert e.converged and e.taut == truth.taut[s]
            # the gain is taken at the last shape and the paid-out lengths' backward rates: within
            # 0.05 N and 5e-4 rad (the motor tensions read as tie-off ones: 1.1 N and 8e-3 rad)
            assert np.abs(e.T - T).max() < 0.05
            assert np.abs(e.q - q).max() < 5e-4
            taut = T > 1.0
            gain_seen.append(np.abs(pulled[taut] / T[taut] - 1).max())
    # the friction is large enough to matter: the motor tensions differ from the tie-off's
    assert min(gain_seen) > 0.05


def test_a_report_repeated_at_one_time_keeps_the_cables_rates(module):
    """Two reports at one controller time (a drive's duplicated TPDO): with cable friction
    the estimate needs the cables' rates, and a zero interval must not make them inf/NaN;
    the repeated report gives the estimate the first one gave, but for the capstan gain,
    which is taken at the last estimate's shape (a few microradians here)."""
    p = usrt.Parameters()
    p.mu_cable = 0.15
    tail = usrt.Tail(p)
    est = ShapeEstimator(tail, module, "static", elasticity=CableElasticity(2.0e4), motor=FRICTIONLESS)
    q = np.zeros(tail.nq)
    estimates = []
    for s, t in enumerate((0.0, 0.004, 0.008, 0.008)):
        q[6:] = np.radians(4.0 + 0.1 * s if s < 3 else 4.2)
        delta = tail.cable_displacements(q)
        truth = tail.solve_static(delta)
        estimates.append(est.update(t, *readings_of(est, delta, truth.T)))
    assert estimates[-1].converged and np.isfinite(estimates[-1].q).all()
    assert np.abs(estimates[-1].q - estimates[-2].q).max() < 1e-4
