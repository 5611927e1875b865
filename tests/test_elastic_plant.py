"""The elastic-cable plant (usrt.ElasticPlant): its limit as the cables stiffen is the
displacement-constrained dynamic model; energy with and without damping; slack cables; the
motor tensions through the routing holes' friction."""

import numpy as np
import pytest

import usrt

from helpers import capstan_motor_tensions, sweep_q


def commanded(tail, t, q):
    """delta_des and its rate along q(t): the dynamic model's commands for all six cables."""
    delta = np.array([tail.cable_displacements(x) for x in q])
    qd = np.gradient(q, t, axis=0)
    rate = np.array([(tail.cable_jacobian(x) @ v).reshape(tail.n_segments, 3).T for x, v in zip(q, qd)])
    return delta, rate


def run_plant(plant, t, u, du):
    out = [plant.q]
    for i in range(1, len(t)):
        plant.advance(t[i], t[i - 1:i + 1], u[i - 1:i + 1], du[i - 1:i + 1])
        out.append(plant.q)
    return np.array(out)


def test_stiff_cables_become_the_constrained_model(tail):
    t, q_des = sweep_q()
    dynamic = tail.simulate(usrt.Trajectory(t, q_des=q_des), t)
    u, du = commanded(tail, t, q_des)
    errors = []
    for k in (2e5, 2e6, 2e7):
        # damping scaled with the stiffness keeps the cable mode's damping ratio
        plant = usrt.ElasticPlant(tail, stiffness=k, damping=50 * np.sqrt(k / 2e4), rtol=1e-7, atol=1e-9)
        # the same start: the static shape, each cable paid out short by its static stretch
        plant.reset(t[0], dynamic.q[0], None, u[0] - dynamic.T[0] / k - plant.toe_tension / k)
        errors.append(np.abs(run_plant(plant, t, u, du) - dynamic.q).max())
    # the error falls as 1/k: tenfold per decade of stiffness
    assert errors[0] / errors[1] == pytest.approx(10, rel=0.4)
    assert errors[1] / errors[2] == pytest.approx(10, rel=0.4)
    assert errors[2] < 1e-4


def bent_at_rest(tail):
    q = np.zeros(tail.nq)
    q[tail.n_links:] = np.radians(8.0)
    return q


@pytest.mark.parametrize("toe", [0.0, 1.0])
def test_energy_is_conserved_without_damping(toe):
    p = usrt.Parameters()
    p.c_dmp = [0.0] * p.n_links
    tail = usrt.Tail(p)
    q0 = bent_at_rest(tail)
    u = tail.cable_displacements(q0) - 5e-4  # every cable stretched 0.5 mm: they all pull
    plant = usrt.ElasticPlant(tail, stiffness=2e4, damping=0.0, toe_tension=toe, rtol=1e-10, atol=1e-12)
    plant.reset(0.0, q0, None, u)
    energy = []
    for k in range(1, 201):
        plant.advance(0.005 * k, [0.005 * (k - 1), 0.005 * k], np.stack([u, u]))
        energy.append(tail.energy(plant.q, plant.v) + plant.elastic_energy)
    energy = np.array(energy)
    assert np.abs(plant.v).max() > 0.1  # it does swing
    assert np.ptp(energy) / np.abs(energy).mean() < 1e-6


def test_energy_never_increases_with_damping(tail):
    q0 = bent_at_rest(tail)
    u = tail.cable_displacements(q0) - 5e-4
    plant = usrt.ElasticPlant(tail)
    plant.reset(0.0, q0, None, u)
    energy = [tail.energy(plant.q, plant.v) + plant.elastic_energy]
    for k in range(1, 201):
        plant.advance(0.005 * k, [0.005 * (k - 1), 0.005 * k], np.stack([u, u]))
        energy.append(tail.energy(plant.q, plant.v) + plant.elastic_energy)
    assert (np.diff(energy) <= 1e-9 * abs(energy[0])).all()
    assert energy[-1] < energy[0]


def test_a_cable_paid_out_beyond_the_shape_carries_nothing(tail):
    q0 = bent_at_rest(tail)
    u = tail.cable_displacements(q0) - 5e-4
    u[2, 1] += 2.5e-3  # cable 3 of segment 2: 2 mm slack
    plant = usrt.ElasticPlant(tail)
    plant.reset(0.0, q0, None, u)
    for k in range(1, 51):
        plant.advance(0.01 * k, [0.01 * (k - 1), 0.01 * k], np.stack([u, u]))
        assert plant.T[2, 1] == 0.0 and plant.elongations[2, 1] < 0
    assert (plant.T[:, 0] > 0).all()


def pull_and_release(tail, steps=60, dt=0.005):
    """The bent tail's cables pulled in 3 mm, then paid back out (1 - cos, over steps
    cycles): (q, v, T, T_motor) of the plant each cycle."""
    q0 = bent_at_rest(tail)
    u0 = tail.cable_displacements(q0) - 5e-4
    t = dt * np.arange(steps + 1)
    u = u0[None] - 1.5e-3 * (1 - np.cos(2 * np.pi * t / t[-1]))[:, None, None]
    du = np.gradient(u, t, axis=0)
    plant = usrt.ElasticPlant(tail)
    plant.reset(0.0, q0, None, u0)
    out = []
    for i in range(1, len(t)):
        plant.advance(t[i], t[i - 1:i + 1], u[i - 1:i + 1], du[i - 1:i + 1])
        out.append((plant.q, plant.v, plant.T, plant.motor_tensions))
    return out


def test_the_motors_pull_the_tie_off_tensions_through_the_holes_friction():
    tail = usrt.Tail(usrt.Parameters(mu_cable=0.15))
    gains = []
    for q, v, T, Tm in pull_and_release(tail):
        assert np.allclose(Tm, capstan_motor_tensions(tail, q, v, T), rtol=1e-12, atol=1e-12)
        gains.append(np.where(T > 1.0, Tm / np.where(T > 1.0, T, 1.0), 1.0))
    gains = np.array(gains)
    # pulled in: the motors pull more than the tie-offs hold; paid out: less, by tens of percent
    assert gains.max() > 1.1 and gains.min() < 0.9


def test_without_friction_the_motors_pull_the_tie_off_tensions(tail):
    for _, _, T, Tm in pull_and_release(tail, steps=20):
        assert np.array_equal(Tm, T)


def test_bad_input_is_named(tail):
    plant = usrt.ElasticPlant(tail)
    with pytest.raises(ValueError, match="reset\\(\\) first"):
        plant.advance(0.1, [0.0, 0.1], np.zeros((2, 3, 2)))
    plant.reset(0.0, np.zeros(tail.nq))
    with pytest.raises(ValueError, match="knots must span"):
        plant.advance(0.2, [0.0, 0.1], np.zeros((2, 3, 2)))
    with pytest.raises(ValueError, match="one \\(3, n_segments\\) entry per knot"):
        plant.advance(0.1, [0.0, 0.1], np.zeros((3, 3, 2)))
    with pytest.raises(ValueError, match="u"):
        plant.advance(0.1, [0.0, 0.1], np.full((2, 3, 2), np.nan))
    with pytest.raises(ValueError, match="stiffness"):
        usrt.ElasticPlant(tail, stiffness=0.0)
