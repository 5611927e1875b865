"""Limits: setpoints beyond a motor limit are refused before streaming; NaN and inf,
and values that do not fit the PDOs, never reach the bus."""

import numpy as np
import pytest

from usrt.control import ActuationModule, Controller, SetpointLimitError
from usrt.errors import InputError

from hil_rig import smooth_move


def test_a_setpoint_beyond_a_motor_limit_is_refused_before_streaming():
    module = ActuationModule().validate()
    module.motors[2].velocity_limit = 5.0  # rad/s; the move needs ~13 at the motor
    with pytest.raises(SetpointLimitError, match=r"motor m3 \(cable 3 of segment 1\) speed .* exceeds its limit 5 rad/s"):
        smooth_move(module)


def test_nan_never_reaches_the_bus(channel_pair):
    master, ear = channel_pair
    module = ActuationModule().validate()
    sp = smooth_move(module)
    sp.torque[40, 1] = np.nan
    with pytest.raises(InputError, match="NaN or inf; nothing was sent"):
        Controller(module, master, sp)
    assert ear.recv(0.05) is None


def test_a_torque_offset_beyond_16_bits_is_refused(channel_pair):
    master, ear = channel_pair
    module = ActuationModule().validate()
    module.motors[0].rated_torque = 1e-5  # N m: 0.004 N m is 400 000 per mille
    sp = smooth_move(module)
    with pytest.raises(InputError, match=r"motor m1 torque offset .* does not fit 0x60B2"):
        Controller(module, master, sp)
    assert ear.recv(0.05) is None


def test_a_target_beyond_32_bits_is_refused(channel_pair):
    master, ear = channel_pair
    module = ActuationModule().validate()
    sp = smooth_move(module)
    sp.position[10, 4] = 2 ** 31
    with pytest.raises(InputError, match="does not fit 0x607A"):
        Controller(module, master, sp)
    assert ear.recv(0.05) is None
