"""Motor setpoints from solved cable trajectories (usrt.control.ActuationModule)."""

import math

import numpy as np
import pytest

from usrt.control import ActuationModule, Motor, SetpointLimitError
from usrt.errors import InputError


def trajectory(n=201, t_end=1.0):
    t = np.linspace(0, t_end, n)
    delta = np.zeros((n, 3, 2))
    delta[:, 0, 0] = 0.004 * np.sin(2 * np.pi * t)  # cable 1 of segment 1, m
    T = np.zeros((n, 3, 2))
    T[:, 1, 1] = 12.0                                # cable 2 of segment 2, N
    pairs = [((1, 2), (2, 3))] * n
    return t, delta, T, pairs


def test_positions_speeds_and_torques_follow_the_mechanics():
    m = ActuationModule()
    t, delta, T, pairs = trajectory()
    sp = m.setpoints(t, delta, T, pairs)
    m1, m5 = m.motors[0], m.motors[4]
    counts_per_m = m1.gear_ratio / m1.spool_radius * m1.counts_per_rev / (2 * math.pi)
    np.testing.assert_array_equal(sp.position[:, 0], np.rint(delta[:, 0, 0] * counts_per_m))
    # speed at the motor: d(delta)/dt * G / r
    expected = 0.004 * 2 * np.pi * np.cos(2 * np.pi * t) * m1.gear_ratio / m1.spool_radius
    np.testing.assert_allclose(sp.velocity[1:-1, 0], expected[1:-1], rtol=2e-3, atol=1e-9)
    # a tension unwinds the spool: the motor holds with -T r / G
    np.testing.assert_allclose(sp.torque[:, 4], -12.0 * m5.spool_radius / m5.gear_ratio)
    assert (sp.torque[:, 0] == 0).all()
    assert sp.header()[:4] == ["t", "m1_counts", "m1_velocity", "m1_torque"] and len(sp.header()) == 19


def test_direction_and_zero_offset():
    motors = [Motor(name=f"m{i}", segment=1 + i // 3, cable=1 + i % 3, direction=-1 if i == 0 else 1,
                    zero_counts=1000) for i in range(6)]
    m = ActuationModule(motors=motors).validate()
    t, delta, T, pairs = trajectory()
    sp = m.setpoints(t, delta, T, pairs)
    base = ActuationModule().setpoints(t, delta, T, pairs)
    np.testing.assert_array_equal(sp.position[:, 0] - 1000, -base.position[:, 0])


def quintic(x):
    """6x^5 - 15x^4 + 10x^3 on [0, 1], written out here as the test's own reference."""
    x = np.clip(x, 0.0, 1.0)
    return 6 * x ** 5 - 15 * x ** 4 + 10 * x ** 3


def slack_run(n=1001, t_end=1.0, taut=(400, 600)):
    """Cable 1 of segment 1 taut over samples taut[0]:taut[1], slack otherwise; nothing moves."""
    t = np.linspace(0, t_end, n)
    delta, T = np.zeros((n, 3, 2)), np.zeros((n, 3, 2))
    pairs = [((2, 3), (2, 3))] * n
    pairs[taut[0]:taut[1]] = [((1, 2), (2, 3))] * (taut[1] - taut[0])
    return t, delta, T, pairs


def test_slack_cables_get_an_eased_margin():
    m = ActuationModule(slack_margin=0.002, slack_ramp=0.05)
    t, delta, T, pairs = slack_run()
    sp = m.setpoints(t, delta, T, pairs)
    c = 1.0 / m.motors[0].counts_per_metre()
    margin = sp.position[:, 0] * c
    assert margin[0] == pytest.approx(0.002, abs=c)             # slack from the start: full margin
    assert np.abs(margin[400:600]).max() < c                    # taut: exactly its displacement
    # eased out before the taut run (last slack sample 399) and in after it (first taut sample
    # after is none: the run ends at 599, the slack starts again at 600)
    before = 0.002 * quintic((t[400] - t[:400]) / 0.05)
    after = 0.002 * quintic((t[600:] - t[599]) / 0.05)
    np.testing.assert_allclose(margin[:400], before, atol=c)
    np.testing.assert_allclose(margin[600:], after, atol=c)


def test_the_margin_is_smooth_in_speed_and_acceleration():
    """Sampled ten times finer, the speed setpoint of the easing changes by at most the
    smoothstep's peak acceleration times the step: no jump (a linear ramp jumps by
    slack_margin / slack_ramp whatever the step), and the acceleration stays at the
    closed-form peak 10 / sqrt(3) * slack_margin / slack_ramp^2 (to the motor)."""
    m = ActuationModule(slack_margin=0.002, slack_ramp=0.05).validate()
    t, delta, T, pairs = slack_run(n=10001)
    sp = m.setpoints(t, delta, T, pairs)
    dt = t[1] - t[0]
    to_motor = m.motors[0].gear_ratio / m.motors[0].spool_radius  # rad at the motor per m of cable
    peak_speed = 15 / 8 * 0.002 / 0.05 * to_motor
    peak_acceleration = 10 / np.sqrt(3) * 0.002 / 0.05 ** 2 * to_motor
    v = sp.velocity[:, 0]
    assert np.abs(v).max() == pytest.approx(peak_speed, rel=1e-3)
    assert np.abs(np.diff(v)).max() <= peak_acceleration * dt * 1.001
    a = np.gradient(v, t)
    assert np.abs(a).max() == pytest.approx(peak_acceleration, rel=1e-3)
    # it starts and ends at rest: speed and acceleration vanish at the taut samples' side
    assert abs(v[4000]) < 1e-6 * peak_speed and abs(a[3999]) < 1e-3 * peak_acceleration


def test_a_short_slack_run_eases_in_and_out_at_once():
    """Slack for 60 ms between two taut runs, shorter than two 50 ms ramps: the margin is
    the product of the two easings -- never full, and without a corner at its peak (the
    speed changes by at most the product's bound on curvature, |f''| + 2|f'||g'| + |g''|
    <= 2 * 10/sqrt(3) + 2 * (15/8)^2 in slack_margin / slack_ramp^2, times the step)."""
    m = ActuationModule(slack_margin=0.002, slack_ramp=0.05)
    t, delta, T, pairs = slack_run(n=10001, taut=(0, 10001))
    pairs[4000:4600] = [((2, 3), (2, 3))] * 600  # slack from sample 4000 to 4599; taut at 3999 and 4600
    sp = m.setpoints(t, delta, T, pairs)
    c = 1.0 / m.motors[0].counts_per_metre()
    margin = sp.position[:, 0] * c
    run = t[4000:4600]
    expected = 0.002 * quintic((run - t[3999]) / 0.05) * quintic((t[4600] - run) / 0.05)
    np.testing.assert_allclose(margin[4000:4600], expected, atol=c)
    assert margin.max() < 0.002 * 0.7
    to_motor = m.motors[0].gear_ratio / m.motors[0].spool_radius
    bound = (2 * 10 / np.sqrt(3) + 2 * (15 / 8) ** 2) * 0.002 / 0.05 ** 2 * to_motor
    assert np.abs(np.diff(sp.velocity[:, 0])).max() <= bound * (t[1] - t[0])


def test_acceleration_beyond_the_limit_names_the_line_and_motor():
    t, delta, T, pairs = trajectory()
    # 4 mm at 1 Hz: (2 pi)^2 * 0.004 m/s^2 of cable, 157.9 rad/s^2 at the motor
    module = ActuationModule()
    module.motors[0].acceleration_limit = 150.0
    with pytest.raises(SetpointLimitError, match=r"line 1\d\d: motor m1 \(cable 1 of segment 1\) acceleration "
                                                 r"15\d\.?\d* rad/s\^2 exceeds its limit 150 rad/s\^2$") as e:
        module.setpoints(t, delta, T, pairs, lines=list(range(100, 100 + len(t))))
    assert e.value.motor == "m1" and abs(t[e.value.sample] - 0.25) < 0.1  # near the first peak, at 0.25 s
    module.motors[0].acceleration_limit = 160.0
    module.setpoints(t, delta, T, pairs)
    # a slack margin eased in too fast is named as the cause
    module = ActuationModule(slack_ramp=0.02)  # 5.77 * 2 mm / (20 ms)^2: 28 868 rad/s^2 at the motor
    t, delta, T, pairs = slack_run()
    with pytest.raises(SetpointLimitError, match="motor m1 .* acceleration .*its slack margin eases in or out there "
                                                 "over slack_ramp = 0.02 s"):
        module.setpoints(t, delta, T, pairs)


def test_limits_name_the_sample_and_motor():
    t, delta, T, pairs = trajectory()
    T[150, 1, 1] = 600.0  # 600 N * 0.01 m / 10 = 0.6 N m > 0.5
    with pytest.raises(SetpointLimitError, match=r"line 999: motor m5 \(cable 2 of segment 2\) torque 0.6 N m"):
        ActuationModule().setpoints(t, delta, T, pairs, lines=list(range(849, 849 + len(t))))
    t, delta, T, pairs = trajectory(n=11, t_end=0.01)
    delta[:, 0, 0] = t  # 1 m/s of cable: 1000 rad/s at the motor
    with pytest.raises(SetpointLimitError, match="motor m1 .* speed 1000 rad/s exceeds its limit 600"):
        ActuationModule().setpoints(t, delta, T, pairs)
    t, delta, T, pairs = trajectory()
    delta[5, 2, 0] = np.nan
    with pytest.raises(SetpointLimitError, match="sample 5: motor m3 has no finite setpoint"):
        ActuationModule().setpoints(t, delta, T, pairs)


def test_module_file(tmp_path):
    f = tmp_path / "module.toml"
    f.write_text("slack_margin = 0.003\n[defaults]\ngear_ratio = 20.0\n" +
                 "".join(f"[[motor]]\nname = 'a{i}'\nsegment = {1 + i // 3}\ncable = {1 + i % 3}\n" for i in range(6)))
    m = ActuationModule.from_toml(str(f))
    assert m.slack_margin == 0.003 and all(x.gear_ratio == 20.0 for x in m.motors) and m.motors[5].name == "a5"
    for text, words in [("[defaults]\ngear_ration = 2.0\n", "did you mean 'gear_ratio'"),
                        ("gear_ratio = 2.0\n", "under \\[defaults\\] or \\[\\[motor\\]\\]"),
                        ("[defaults]\nspool_radius = -1.0\n", "spool_radius must be a finite number > 0"),
                        ("[[motor]]\nsegment = 1\ncable = 1\n", "no motor drives cable 2 of segment 1"),
                        ("[[motor]]\nsegment = 1\n", "has no 'cable'"),
                        ("slack_margin = \n", "module.toml")]:
        f.write_text(text)
        with pytest.raises(InputError, match=words):
            ActuationModule.from_toml(str(f))


def test_can_table_and_node_ids(tmp_path):
    f = tmp_path / "module.toml"
    f.write_text("[can]\nrate_hz = 200.0\nchannel = 'bench'\nheartbeat_ms = 50\nsdo_timeout_s = 1.5\nsdo_retries = 0\n" +
                 "".join(f"[[motor]]\nsegment = {1 + i // 3}\ncable = {1 + i % 3}\nnode_id = {10 + i}\n"
                         for i in range(6)))
    m = ActuationModule.from_toml(str(f))
    assert (m.can.rate_hz, m.can.channel, m.can.heartbeat_ms) == (200.0, "bench", 50)
    assert (m.can.sdo_timeout_s, m.can.sdo_retries) == (1.5, 0)
    assert [x.node_id for x in m.motors] == list(range(10, 16))
    assert [x.node_id for x in ActuationModule().validate().motors] == [1, 2, 3, 4, 5, 6]
    for text, words in [("[can]\nrate = 100\n", "unknown key 'rate' in \\[can\\]; did you mean 'rate_hz'"),
                        ("[can]\nbus_load_limit = 1.5\n", "bus_load_limit must be a fraction"),
                        ("[can]\nheartbeat_ms = 70000\n", "16-bit 0x1017"),
                        ("[can]\nsdo_timeout_s = 0\n", r"\[can\] sdo_timeout_s must be a finite number > 0"),
                        ("[can]\nsdo_retries = -1\n", r"\[can\] sdo_retries must be an integer in 0..10"),
                        ("[can]\nsdo_retries = 1.5\n", r"\[can\] sdo_retries must be an integer"),
                        ("[defaults]\nnode_id = 3\n", "unknown key 'node_id' in \\[defaults\\]"),
                        ("".join(f"[[motor]]\nsegment = {1 + i // 3}\ncable = {1 + i % 3}\nnode_id = 4\n"
                                 for i in range(6)), "motors 'm1' and 'm2' are both axis 1 of node 4"),
                        ("[[motor]]\nsegment = 1\ncable = 1\nnode_id = 128\n", "node_id must be a CANopen node id"),
                        ("[[motor]]\nsegment = 1\ncable = 1\naxis = 5\n", "axis must be 1..4"),
                        ("[defaults]\naxis = 2\n", "unknown key 'axis' in \\[defaults\\]")]:
        f.write_text(text)
        with pytest.raises(InputError, match=words):
            ActuationModule.from_toml(str(f))


def test_the_host_heartbeat_settings_are_read_and_refused_by_name(tmp_path):
    f = tmp_path / "module.toml"
    f.write_text("[can]\nrate_hz = 300.0\nhost_node_id = 100\nhost_heartbeat_timeout_cycles = 3\n"
                 "host_loss_reaction = 'quick-stop'\n")
    s = ActuationModule.from_toml(str(f)).can
    assert (s.host_node_id, s.host_heartbeat_timeout_cycles, s.host_loss_reaction) == (100, 3, "quick-stop")
    assert s.host_heartbeat_timeout_ms() == 10  # 3 cycles of 3.33 ms: 10 ms, not 11 from the rounding
    assert ActuationModule().validate().can.host_heartbeat_timeout_ms() == 40
    node_id = r"\[can\] host_node_id must be a CANopen node id 1..127"
    cycles = r"\[can\] host_heartbeat_timeout_cycles must be an integer >= 2"
    for text, words in [("[can]\nhost_node_id = 0\n", node_id), ("[can]\nhost_node_id = 128\n", node_id),
                        ("[can]\nhost_node_id = 1.5\n", node_id), ("[can]\nhost_node_id = '7'\n", node_id),
                        ("[can]\nhost_node_id = 4\n",
                         r"\[can\] host_node_id 4 is the node id of the drive of motor 'm4'"),
                        ("[can]\nhost_heartbeat_timeout_cycles = 1\n", cycles),
                        ("[can]\nhost_heartbeat_timeout_cycles = 2.5\n", cycles),
                        ("[can]\nhost_heartbeat_timeout_cycles = true\n", cycles),
                        ("[can]\nhost_heartbeat_timeout_cycles = 16384\n", cycles + ".*16-bit consumer time"),
                        ("[can]\nhost_loss_reaction = 'brake'\n",
                         r"\[can\] host_loss_reaction must be one of disable-voltage, quick-stop, got 'brake'"),
                        ("[can]\nhost_heartbeat = 3\n", "unknown key 'host_heartbeat' in \\[can\\]")]:
        f.write_text(text)
        with pytest.raises(InputError, match=f"module.toml: {words}"):
            ActuationModule.from_toml(str(f))


def test_control_table(tmp_path):
    f = tmp_path / "module.toml"
    f.write_text("[control]\nfeedback_gain = 0.02\nestimator = 'kalman'\ncable_stiffness = 2e4\n")
    c = ActuationModule.from_toml(str(f)).control
    assert (c.feedback_gain, c.estimator, c.cable_stiffness, c.max_correction) == (0.02, "kalman", 2e4, 0.005)
    assert ActuationModule().validate().control.feedback_gain == 0.0  # open loop unless asked
    for text, words in [("[control]\ngian = 0.1\n", "unknown key 'gian' in \\[control\\]"),
                        ("[control]\nfeedback_gain = 2\n", "feedback_gain must be a number in \\[0, 1\\]"),
                        ("[control]\nestimator = 'ukf'\n", "estimator must be one of static, kalman"),
                        ("[control]\ncable_stiffness = -1\n", "cable_stiffness must be a finite number > 0")]:
        f.write_text(text)
        with pytest.raises(InputError, match=words):
            ActuationModule.from_toml(str(f))


def test_three_dual_axis_drives(tmp_path):
    """node_id plus axis: six motors on three nodes, the axes of one node its two."""
    f = tmp_path / "module.toml"
    f.write_text("".join(f"[[motor]]\nsegment = {1 + i // 3}\ncable = {1 + i % 3}\nnode_id = {1 + i // 2}\n"
                         f"axis = {1 + i % 2}\n" for i in range(6)))
    m = ActuationModule.from_toml(str(f))
    assert [(x.node_id, x.axis) for x in m.motors] == [(1, 1), (1, 2), (2, 1), (2, 2), (3, 1), (3, 2)]


def test_resample_to_the_cycle_rate():
    m = ActuationModule()
    t = np.linspace(0.0, 0.5, 11)  # every 50 ms
    delta = np.zeros((11, 3, 2))
    delta[:, 2, 1] = 0.01 * t      # linear: resampled exactly
    T = np.zeros((11, 3, 2))
    T[:, 0, 0] = 3.0 + t
    pairs = [((1, 2), (2, 3))] * 6 + [((1, 2), (1, 3))] * 5  # a switch at 0.3 s
    tc, dc, Tc, pc = m.resample(t, delta, T, pairs, rate_hz=250.0)
    assert len(tc) == 126 and tc[-1] == pytest.approx(0.5) and np.allclose(np.diff(tc), 0.004)
    assert np.allclose(dc[:, 2, 1], 0.01 * tc) and np.allclose(Tc[:, 0, 0], 3.0 + tc)
    seg2 = np.array([sets[1] for sets in pc])
    assert (seg2[tc < 0.3 - 1e-9] == (2, 3)).all() and (seg2[tc >= 0.3 - 1e-9] == (1, 3)).all()


@pytest.mark.parametrize("change, words", [
    (lambda t, d, T, p: (t, d[:, :2], T, p), r"delta: expected shape \(11, 3, 2\) for 11 samples, got \(11, 2, 2\)"),
    (lambda t, d, T, p: (t, d, T[:-1], p), r"T: expected shape \(11, 3, 2\)"),
    (lambda t, d, T, p: (t, d, T, p[:-1]), r"taut: expected one entry per sample \(11\), got 10"),
    (lambda t, d, T, p: (t, d, T, [((1, 2),)] * 11), r"taut\[0\]: expected None or 2 tuples"),
    (lambda t, d, T, p: (t[::-1], d, T, p), "t: expected increasing finite times"),
    (lambda t, d, T, p: (t, d, T, p, 0.0), r"rate_hz: expected a finite rate > 0 Hz, got 0.0"),
    (lambda t, d, T, p: (t, d, T, p, "250"), r"rate_hz: expected a finite rate > 0 Hz, got '250'"),
])
def test_resample_refuses_arrays_that_do_not_fit(change, words):
    module = ActuationModule().validate()
    t = np.linspace(0, 0.1, 11)
    args = change(t, np.zeros((11, 3, 2)), np.zeros((11, 3, 2)), [((1, 2), (1, 2))] * 11)
    with pytest.raises(ValueError, match=words):
        module.resample(*args)


def test_a_stream_run_validates_its_module():
    """An ActuationModule() straight from its constructor has no node ids yet (0):
    StreamRun gives them (1..6), as validate() does, instead of addressing node 0."""
    from usrt.control.streaming import StreamRun

    module = ActuationModule()
    t = np.linspace(0, 0.1, 11)
    sp = module.setpoints(*ActuationModule().validate().resample(t, np.zeros((11, 3, 2)), np.zeros((11, 3, 2)),
                                                                 [((1, 2), (1, 2))] * 11))
    run = StreamRun(module, sp, {"interface": "virtual", "channel": "validate-test", "bitrate": 1_000_000}, sim=True)
    try:
        assert [m.node_id for m in module.motors] == [1, 2, 3, 4, 5, 6]
        assert run.run().fault is None
    finally:
        run.close()
