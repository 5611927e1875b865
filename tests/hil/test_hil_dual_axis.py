"""Six motors on three dual-axis drives (CiA 301 multiple device modules: axis 2's
objects at 0x6800+, its PDOs the second RPDO and TPDO): the same sweep, the same
tracking as six single-axis drives, cycle by cycle; the PDO layout and the bus load
follow the axes."""

import numpy as np

from usrt.control import ActuationModule, Phase
from usrt.control.bus_load import frame_bits

from hil_rig import assert_left_de_energised, solved_sweep


def dual_axis_module():
    module = ActuationModule().validate()
    for i, m in enumerate(module.motors):
        m.node_id, m.axis = 1 + i // 2, 1 + i % 2
    return module.validate()


def test_three_dual_axis_drives_track_the_sweep_as_six_single_axis_ones(make_run):
    single, dual = ActuationModule().validate(), dual_axis_module()
    sp = solved_sweep(single)
    logs = []
    for module in (single, dual):
        run = make_run(setpoints=solved_sweep(module), module=module)
        report = run.run()
        assert report.fault is None and run.controller.phase is Phase.DONE
        logs.append(run.controller.log.cycles)
        if module is dual:
            assert sorted(run.sim.drives) == [(n, a) for n in (1, 2, 3) for a in (1, 2)]
            assert_left_de_energised(run, nodes=[1, 2, 3])
            dual_run = run
    a, b = logs
    assert len(a) == len(b) > len(sp.t)
    # every cycle: phase, commanded, actual, following error, torques, states, controlwords
    assert [row[2:] for row in a] == [row[2:] for row in b]
    moved = np.ptp(np.array([row[4] for row in b], dtype=float), axis=0)
    assert moved.min() > 1000  # every axis really moved
    # axis 2 of node 2 was configured at its own objects, by its own PDO
    d = dual_run.sim.drive(2, 2)
    assert d.node.sdo[0x6860].raw == 8 and d.node.sdo[0x68C2][1].raw == 4
    mapping = [d.node.sdo[0x1601][k].raw for k in range(4)]
    assert mapping == [3, 0x68400010, 0x687A0020, 0x68B20010]
    assert (d.rpdo_cob, d.tpdo_cob) == (0x302, 0x282)
    assert d.node.sdo[0x1000].raw == 0xFFFF0192 and d.node.sdo[0x6FFF].raw == 0x00020192


def test_the_bus_load_counts_a_heartbeat_a_node(make_run):
    run = make_run(module=dual_axis_module())
    load = run.controller.load
    # PDOs, SYNC, the master's heartbeat (every cycle), the drives' (every 100 ms)
    per_cycle = 6 * 2 * frame_bits(8) + 6 * frame_bits(4) + frame_bits(0) + frame_bits(1) + \
        3 * frame_bits(1) * (1000 / 100) / 250
    assert (load.drives, load.nodes) == (6, 3) and load.bits_per_cycle == per_cycle
    assert "6 axes on 3 drives" in str(load)
