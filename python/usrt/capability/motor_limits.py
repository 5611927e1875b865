"""What a motion asks of the actuation module and the joints, as fractions of their limits:
the motors' torque (from the motor-side cable tension through spool and gearbox), speed,
acceleration and position (the module file's limits), and the joints' bend against the
stops. A fraction above 1 is a limit the motion breaks."""

import numpy as np

CONSTRAINTS = ("torque", "speed", "acceleration", "position", "stop")


def _per_motor(module, a):
    """(samples, motors) of a (samples, 3, n_segments) cable array, in the module's motor order."""
    return np.stack([a[:, m.cable - 1, m.segment - 1] for m in module.motors], axis=1)


def bend_angles(q, n_links):
    """beta_i per sample and joint, (samples, n_links) rad: cos beta = cos phi cos theta."""
    q = np.asarray(q, float)
    return np.arccos(np.clip(np.cos(q[:, :n_links]) * np.cos(q[:, n_links:]), -1.0, 1.0))


def motor_fractions(module, delta, delta_rate, delta_acc, motor_T):
    """Per motor constraint (torque, speed, acceleration, position), ``(fractions (samples,
    motors), values (samples, motors), limits (motors,), unit)``: each sample's value over
    the motor's limit, the arrays as :func:`usage` takes them."""
    radius = np.array([m.spool_radius for m in module.motors])
    gear = np.array([m.gear_ratio for m in module.motors])
    torque = np.abs(_per_motor(module, motor_T)) * radius / gear
    speed = np.abs(_per_motor(module, delta_rate)) * gear / radius
    acceleration = np.abs(_per_motor(module, delta_acc)) * gear / radius
    position = np.abs(_per_motor(module, delta) * np.array([m.counts_per_metre() for m in module.motors]))
    out = {}
    for name, values, limit, unit in (
            ("torque", torque, [m.torque_limit for m in module.motors], "N m"),
            ("speed", speed, [m.velocity_limit for m in module.motors], "rad/s"),
            ("acceleration", acceleration, [m.acceleration_limit for m in module.motors], "rad/s^2"),
            ("position", position, [m.position_limit for m in module.motors], "counts")):
        limit = np.array(limit, float)
        out[name] = (values / limit, values, limit, unit)
    return out


def usage(module, beta_lim, delta, delta_rate, delta_acc, motor_T, q):
    """Per constraint, ``{"fraction": largest value / limit, "motor": its motor's name or
    the joint "joint N", "value": the value, "limit": the limit, "unit"}``.

    delta, delta_rate, delta_acc: the commanded cable displacements (m) and their rates
    (m/s, m/s^2), motor_T the tensions the motors pull (N: the tie-off tensions through the
    routing holes' friction, a run's ``motor_tensions``), all (samples, 3, n_segments); q
    (samples, nq) the achieved joint angles.
    """
    out = {}
    for name, (frac, values, limit, unit) in motor_fractions(module, delta, delta_rate, delta_acc, motor_T).items():
        s, i = np.unravel_index(int(np.argmax(frac)), frac.shape)
        out[name] = {"fraction": float(frac[s, i]), "where": module.motors[i].name, "value": float(values[s, i]),
                     "limit": float(limit[i]), "unit": unit}
    beta = bend_angles(q, q.shape[1] // 2)
    s, i = np.unravel_index(int(np.argmax(beta)), beta.shape)
    out["stop"] = {"fraction": float(beta[s, i] / beta_lim), "where": f"joint {i + 1}", "value": float(beta[s, i]),
                   "limit": float(beta_lim), "unit": "rad"}
    return out


def binding(used):
    """The constraint with the largest fraction, and whether it is beyond its limit."""
    name = max(CONSTRAINTS, key=lambda c: used[c]["fraction"])
    return name, used[name]["fraction"] > 1.0
