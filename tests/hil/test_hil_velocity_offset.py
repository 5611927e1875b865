"""The velocity offset 0x60B1 on the bus: RPDO2 (RPDO axes + k on a multi-axis node), mapped
at bring-up, carries the planned velocity every cycle; the simulated drive feeds it into
its velocity loop; the bus load counts its frame; a stock CANopen master configures it
from the EDS."""

import configparser
import math
import os
import time

import can
import numpy as np
import pytest

from usrt.control import ActuationModule, Phase
from usrt.control.cia402 import EDS, object_dictionary
from usrt.control.streaming import StreamRun
from usrt.errors import InputError

from hil_rig import await_sync_lock, solved_sweep


def eds_velocity_rpdo(node_id):
    """(COB-ID, [(index, subindex, bits)], {index: signed}) of RPDO2 as the EDS file writes it,
    read here with configparser, not canopen."""
    eds = configparser.ConfigParser()
    eds.optionxform = str
    eds.read(EDS)
    cob = eds["1401sub1"]["DefaultValue"]
    assert cob.startswith("$NODEID+")
    cob = int(cob[len("$NODEID+"):], 0) + node_id
    count = int(eds["1601sub0"]["DefaultValue"], 0)
    entries = [int(eds[f"1601sub{k}"]["DefaultValue"], 0) for k in range(1, count + 1)]
    mapped = [(e >> 16, (e >> 8) & 0xFF, e & 0xFF) for e in entries]
    signed = {index: int(eds[f"{index:04X}"]["DataType"], 0) in (0x2, 0x3, 0x4) for index, _, _ in mapped}
    return cob, mapped, signed


def decode(data, mapped, signed):
    values, at = {}, 0
    for index, sub, bits in mapped:
        n = bits // 8
        values[index, sub] = int.from_bytes(data[at:at + n], "little", signed=signed[index])
        at += n
    return values


class FrameTap:
    """Every frame on a virtual channel, in order, from another bus on it."""

    def __init__(self, channel):
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.frames = []

    def take(self):
        while (m := self.bus.recv(0)) is not None:
            self.frames.append((m.arbitration_id, bytes(m.data)))
        return self.frames

    def close(self):
        self.bus.shutdown()


def tapped_run(make_run, module, name, setpoints=None):
    """A run, and every frame its channel carried."""
    channel = f"usrt-test-{os.getpid()}-{name}"
    run = make_run(setpoints, module=module, channel=channel)
    tap = FrameTap(channel)
    try:
        report = run.run()
        return run, report, tap.take()
    finally:
        tap.close()


def test_rpdo2_carries_the_planned_velocity_every_stream_cycle(make_run):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    run, report, frames = tapped_run(make_run, module, "velocity-frames", sp)
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE, report.fault
    expected = np.rint(sp.velocity * np.array([m.counts_per_rev for m in module.motors]) / (2 * math.pi))
    assert np.abs(expected).max() > 1000  # the sweep moves: the frames carry more than zeros
    # per SYNC, the velocity each node was sent before it (lockstep: SYNC k ends cycle k)
    per_sync, current = [], {}
    layouts = {m.node_id: eds_velocity_rpdo(m.node_id) for m in module.motors}
    by_cob = {layout[0]: node for node, layout in layouts.items()}
    for cob, data in frames:
        if cob == 0x80:
            per_sync.append(current)
            current = {}
        elif cob in by_cob:
            node = by_cob[cob]
            _, mapped, signed = layouts[node]
            current[node] = decode(data, mapped, signed)[0x60B1, 0]
    stream = [row[0] for row in c.log.cycles if row[2] == "stream"]
    assert len(stream) == len(sp.t)
    for k, cycle in enumerate(stream):
        sent = per_sync[cycle]
        assert [sent[m.node_id] for m in module.motors] == list(expected[k].astype(int)), k
    # the log's column is what went out
    assert [row[10] for row in c.log.cycles if row[2] == "stream"] == [tuple(r) for r in expected.astype(int)]
    # the drives took it: the simulated drive's own velocity feed-forward off (0x2101)
    assert all(d.velocity_feed_forward == 0.0 for d in run.sim.drives.values())


def following_errors(make_run, module, sp, with_offset):
    run = make_run(sp, module=module)
    for d in run.sim.drives.values():
        d.node.sdo[0x2101].raw = 0  # a CiA 402 cascade with no velocity feed-forward of its own
    if not with_offset:
        for d in run.controller.drives:
            d.velocity_pdo = None  # RPDO2 not mapped: 0x60B1 stays zero
    report = run.run()
    assert report.fault is None, report.fault
    rows = [row for row in run.controller.log.cycles if row[2] == "stream"]
    errors = np.array([[np.nan if e is None else e for e in row[5]] for row in rows], dtype=float)
    assert all(d.velocity_feed_forward == 0.0 for d in run.sim.drives.values())
    return errors[np.isfinite(errors).all(axis=1)]


def test_the_velocity_offset_shrinks_the_following_error_on_the_same_plan(make_run):
    module = ActuationModule().validate()
    for m in module.motors:  # without any velocity feed-forward the sweep lags beyond the default limit
        m.following_error_limit = 20_000
    sp = solved_sweep(module)
    with_offset = following_errors(make_run, module, sp, True)
    without = following_errors(make_run, module, sp, False)
    rms = lambda e: np.sqrt(np.mean(e ** 2, axis=0))
    # per motor: the velocity loop fed the planned velocity follows closer than one that
    # waits for the position error to ask for the speed
    assert (rms(with_offset) < 0.5 * rms(without)).all(), (rms(with_offset), rms(without))
    assert np.abs(with_offset).max() < np.abs(without).max()


def test_the_bus_load_counts_the_velocity_frames_on_the_bus(make_run):
    module = ActuationModule().validate()
    run, report, frames = tapped_run(make_run, module, "velocity-load")
    assert report.fault is None
    c = run.controller
    # the cyclic frames between two SYNCs of the stream, by data length, counted off the bus
    syncs = [k for k, (cob, _) in enumerate(frames) if cob == 0x80]
    stream = [row[0] for row in c.log.cycles if row[2] == "stream"]
    middle = stream[len(stream) // 2]
    window = frames[syncs[middle - 1] + 1:syncs[middle] + 1]
    # RPDOs, TPDOs, the SYNC and the master's heartbeat (0x700 + its node id, 127)
    cyclic = [len(data) for cob, data in window if cob >> 7 in (0x3, 0x4, 0x6) or cob in (0x80, 0x77F)]
    assert sorted(cyclic) == sorted([8] * 6 + [8] * 6 + [4] * 6 + [0] + [1]), cyclic
    # worst-case bits of a classical frame, 11-bit id: 44 + 8n, 3 of interframe space, and a
    # stuff bit per 4 of the 34 + 8n stuffable ones after the first
    worst = lambda n: 44 + 8 * n + 3 + (34 + 8 * n - 1) // 4
    heartbeats = 6 * worst(1) * (1000 / module.can.heartbeat_ms) / module.can.rate_hz
    assert c.load.bits_per_cycle == pytest.approx(sum(worst(n) for n in cyclic) + heartbeats)
    assert c.load.fraction == pytest.approx(c.load.bits_per_cycle * module.can.rate_hz / 1_000_000)


def test_a_bitrate_that_cannot_carry_the_velocity_frames_is_refused():
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    # 800 kbit/s at 250 Hz: 6 x 2 frames of 8 bytes, a SYNC and the master's heartbeat fit under 70 %; with 6 of
    # 4 bytes more they do not
    worst = lambda n: 47 + 8 * n + (34 + 8 * n - 1) // 4
    heartbeats = worst(1) + 6 * worst(1) * 10 / 250
    without = (12 * worst(8) + worst(0) + heartbeats) * 250 / 800_000
    with_velocity = (12 * worst(8) + 6 * worst(4) + worst(0) + heartbeats) * 250 / 800_000
    assert without < module.can.bus_load_limit < with_velocity
    with pytest.raises(InputError, match=r"bus load too high: .* 72\.7 % bus load"):
        StreamRun(module, sp, {"interface": "virtual", "channel": "usrt-test-velocity-800k", "bitrate": 800_000},
                  sim=True)


def test_a_dual_axis_node_numbers_its_velocity_rpdos_after_its_axes():
    od = object_dictionary(5, 2)
    for number, axis in ((3, 1), (4, 2)):
        assert od[0x1400 + number - 1][1].default == 0x100 * number + 0x100 + 5
        mapping = od[0x1600 + number - 1]
        assert mapping[0].default == 1
        assert mapping[1].default == (0x60B1 + 0x800 * (axis - 1)) << 16 | 32
    for axis in (1, 2):  # the axes' own RPDOs are unchanged
        assert od[0x1400 + axis - 1][1].default == 0x100 * axis + 0x100 + 5
        assert od[0x1600 + axis - 1][1].default >> 16 == 0x6040 + 0x800 * (axis - 1)
    # three axes and more: no predefined COB-ID left for a velocity RPDO
    od = object_dictionary(5, 3)
    assert all(od[0x1600 + k][1].default >> 16 == 0x6040 + 0x800 * k for k in range(3))
    assert 0x1403 not in od


def test_a_stock_canopen_master_configures_rpdo2_from_the_eds(stock_master):
    sim, node, network = stock_master
    drive = sim.drives[1]
    node.nmt.state = "PRE-OPERATIONAL"
    node.tpdo.read()
    node.rpdo.read()  # from the drive, by SDO
    assert node.rpdo[2].cob_id == 0x301 and [(v.index, v.subindex) for v in node.rpdo[2].map] == [(0x60B1, 0)]
    node.tpdo[1].enabled = node.rpdo[1].enabled = False  # controlword and statusword by SDO
    node.rpdo[2].clear()
    node.rpdo[2].add_variable(0x60B1)
    node.rpdo[2].trans_type = 1
    node.rpdo[2].enabled = True
    node.tpdo.save()
    node.rpdo.save()
    assert node.sdo[0x1601][0].raw == 1 and node.sdo[0x1601][1].raw == 0x60B10020
    assert node.sdo[0x1401][1].raw == 0x301
    node.sdo[0x2101].raw = 0
    node.setup_402_state_machine()
    node.sdo[0x60C2][1].raw, node.sdo[0x60C2][2].raw = 10, -3
    node.op_mode = "CYCLIC SYNCHRONOUS POSITION"
    network.sync.start(0.010)
    assert await_sync_lock(drive)
    node.state = "OPERATION ENABLED"
    node.nmt.state = "OPERATIONAL"
    time.sleep(0.05)
    node.rpdo[2]["Velocity offset"].raw = 2048  # counts/s: half a revolution a second
    node.rpdo[2].transmit()
    deadline = time.monotonic() + 2.0
    while drive.velocity_offset == 0.0 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert drive.velocity_offset == pytest.approx(2048 * 2 * math.pi / 4096)
    node.state = "SWITCH ON DISABLED"
    assert not drive.energised
