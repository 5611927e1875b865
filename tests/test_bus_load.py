"""The bus-load calculator against frames built and stuffed bit by bit."""

import numpy as np
import pytest

from usrt.control import ActuationModule, bus_load, check_bus_load, frame_bits
from usrt.errors import InputError


def crc15(bits):
    crc = 0
    for b in bits:
        feedback = b ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if feedback:
            crc ^= 0x4599
    return [(crc >> k) & 1 for k in range(14, -1, -1)]


def wire_bits(can_id, data):
    """Bits on the wire of a classical data frame, 11-bit id, with stuffing and 3 bits IFS."""
    bits = [0] + [(can_id >> k) & 1 for k in range(10, -1, -1)] + [0, 0, 0]  # SOF, id, RTR, IDE, r0
    bits += [(len(data) >> k) & 1 for k in range(3, -1, -1)]
    for byte in data:
        bits += [(byte >> k) & 1 for k in range(7, -1, -1)]
    bits += crc15(bits)
    stuffed, run, last = [], 0, None
    for b in bits:
        stuffed.append(b)
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            stuffed.append(1 - b)
            last, run = 1 - b, 1
    return len(stuffed) + 1 + 2 + 7 + 3  # CRC delimiter, ACK slot and delimiter, EOF, IFS


@pytest.mark.parametrize("n", range(9))
def test_frame_bits_bound_every_frame(n, rng):
    unstuffed = 47 + 8 * n
    worst = 0
    patterns = [bytes(n), bytes([0xFF] * n), bytes([0x0F, 0x83, 0xE0, 0xF8, 0x3E, 0x0F, 0x83, 0xE0][:n])]
    patterns += [bytes(rng.integers(0, 256, n, dtype=np.uint8)) for _ in range(300)]
    for can_id in (0x000, 0x080, 0x181, 0x201, 0x7FF, 0x3E0):
        for data in patterns:
            bits = wire_bits(can_id, data)
            assert unstuffed <= bits <= frame_bits(n)
            worst = max(worst, bits)
    # the bound is tight to within a few bits of frames that occur
    assert frame_bits(n) - worst <= 8


def test_default_configuration_load():
    # per cycle: 6 RPDOs and 6 TPDOs of 8 bytes (135 bits each, worst case) and a SYNC
    # (55 bits); heartbeats: 6 frames of 1 byte (65 bits) every 100 ms, a 25th of them a cycle
    load = bus_load(6, 250.0, 1_000_000, heartbeat_ms=100)
    per_cycle = 12 * 135 + 55 + 6 * 65 / 25
    assert load.bits_per_cycle == pytest.approx(per_cycle)
    assert load.fraction == pytest.approx(per_cycle * 250 / 1e6)
    assert 100 * load.fraction == pytest.approx(42.265)
    module = ActuationModule().validate()
    assert check_bus_load(load, module.can.bus_load_limit) is load


def test_refused_above_the_limit_naming_the_options():
    load = bus_load(6, 500.0, 1_000_000)
    with pytest.raises(InputError) as e:
        check_bus_load(load, 0.70)
    message = str(e.value)
    assert "84.1 %" in message and "70 % limit" in message
    assert "Lower the rate" in message and "CAN FD" in message and "second bus" in message
    # the rate named is the highest that fits
    best = int(message.split("at most ")[1].split(" Hz")[0])
    assert bus_load(6, best, 1_000_000).fraction <= 0.70 < bus_load(6, best + 1, 1_000_000).fraction
    # a higher limit is the user's call
    assert check_bus_load(load, 0.9) is load


def test_frame_bits_rejects_a_long_frame():
    with pytest.raises(ValueError, match="0..8 data bytes"):
        frame_bits(9)
