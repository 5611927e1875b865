"""Switches of cable-space sinusoids (issue 20's envelope cells that stopped with 'no taut
set is consistent after a switch'): every cable plays its own sinusoid, so cables go slack
and are drawn in several at a time, a take-up's impact can leave it slack at once, and all
three cables of a segment can be drawn in together. Each run completes, and at every output
the cables satisfy the complementarity of the model (docs/model.md section 5)."""

import math

import numpy as np
import pytest

import usrt
from usrt import _core
from usrt.capability import sinusoid


def cable_sinusoid(tail, f, direction_deg, amplitude_deg):
    c = sinusoid.Cycles()
    t = np.linspace(0.0, c.total / f, int(round(c.total * c.samples)) + 1)
    delta, _, _ = sinusoid.commanded(tail, f, math.radians(direction_deg), math.radians(amplitude_deg), c, t, "cable")
    return t, delta


def complementary_run(f, direction, amplitude):
    """The run of the sinusoid, checked: complete, and at every output each taut cable on its
    command and pulling, each slack one unloaded and not stretched."""
    tail = usrt.Tail(usrt.Parameters())
    t, delta = cable_sinusoid(tail, f, direction, amplitude)
    r = tail.simulate(_core.Trajectory(t, delta_des=delta), t, options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    assert len(r) == len(t) and not r.partial
    assert any(e["reason"] == "stretch" for e in r.events) and any(e["reason"] == "tension" for e in r.events)
    tol = 1e-6  # m and N, as the dynamics tests hold the sweep's cables
    for s in range(len(t)):
        for k, cables in enumerate(r.taut[s]):
            for j in range(3):
                if j + 1 in cables:  # taut: on its command, pulling
                    assert abs(r.delta[s, j, k] - delta[s, j, k]) < tol
                    assert r.T[s, j, k] >= -tol
                else:  # slack: no tension, not stretched
                    assert r.T[s, j, k] == 0.0
                    assert r.delta[s, j, k] <= delta[s, j, k] + tol
    return r


@pytest.mark.parametrize("f, direction, amplitude", [(4.0, 30.0, 2.0), (3.0, 90.0, 6.0), (1.0, 90.0, 22.0),
                                                     (4.0, 90.0, 10.0)])
def test_cable_sinusoids_switch_to_complementary_taut_sets(f, direction, amplitude):
    complementary_run(f, direction, amplitude)


def test_a_release_and_a_take_up_in_one_switch():
    """At 1 Hz, 90 deg, 22 deg one switch releases a cable of segment 2 as it draws one of
    segment 3 in: the take-up's impact unloads the pair. The run goes on with both sets, and
    the complementarity above holds at every output."""
    r = complementary_run(1.0, 90.0, 22.0)
    at = {}
    for e in r.events:
        at.setdefault(e["t"], []).append(e)
    both = [es for es in at.values()
            if any(set(e["to"]) - set(e["from"]) for e in es) and any(set(e["from"]) - set(e["to"]) for e in es)]
    assert both, "no switch both releases and takes up a cable"
