"""usrt-run --can and usrt-firmware-sim from the command line (in-process, except where
the process itself -- its signals, another process on the bus -- is what is tested)."""

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, RT_ARGS, csv_comments, csv_rows, sweep_q
from usrt.control.motor_model import MotorModel

SWEEP = os.path.join(EXAMPLES, "sweep.csv")
VCAN0 = os.path.exists("/sys/class/net/vcan0")


def run(*args):
    """usrt-run on the sweep in this process: (returncode, stdout, stderr) as a subprocess's."""
    import contextlib
    import io
    import types

    from usrt.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["--trajectory", SWEEP, *args])
    return types.SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


def firmware_sim(*args):
    return subprocess.run([sys.executable, "-m", "firmware_sim.cli", *args], capture_output=True, text=True,
                          timeout=60)


def test_streams_the_sweep_to_the_simulated_module(tmp_path):
    p = run("--can", "--sim", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert "CAN: " in p.stdout and "lockstep" in p.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())["can"]
    assert summary["interface"] == "virtual" and "fault" not in summary
    # 12 x 135 + 6 x 95 + 55 + 65 (the master's heartbeat) + 6 x 65 / 25 (the drives') bits a cycle
    assert summary["bus_load_percent"] == pytest.approx(58.14)
    assert summary["max_following_error_counts"] < 150
    rows = csv_rows(tmp_path / "can_log.csv")
    assert len(rows) == 6 * summary["cycles"]
    streamed = [r for r in rows if r["phase"] == "stream"]
    assert len(streamed) == 6 * 126  # 0.5 s at 250 Hz, both ends
    assert {r["state"] for r in streamed} == {"OPERATION ENABLED"}
    # the streamed targets are the setpoints, resampled: the first equals setpoints.csv's first
    first = csv_rows(tmp_path / "setpoints.csv")[0]
    assert int(streamed[0]["commanded_counts"]) == int(first["m1_counts"])


def test_a_fault_stops_the_run_and_keeps_the_log(tmp_path):
    p = run("--can", "--sim", "--sim-fault", "emcy=2@1.0", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 1
    assert "drive 2 (m2): EMCY 0x2310" in p.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())["can"]
    assert summary["fault"]["node"] == 2 and summary["fault"]["cycle"] == 250
    cycles = {int(r["cycle"]) for r in csv_rows(tmp_path / "can_log.csv")}
    assert cycles == set(range(summary["cycles"])) and 250 in cycles


def test_a_bus_load_above_the_limit_is_refused_and_nothing_written(tmp_path):
    p = run("--can", "--sim", "--rate", "500", "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "bus load too high" in p.stderr and "at most 301 Hz" in p.stderr
    assert not (tmp_path / "out").exists()


def test_no_module_on_the_bus_is_named(tmp_path):
    p = run("--can", "--out", str(tmp_path), "--quiet")  # virtual bus, nobody there
    assert p.returncode == 1
    assert "no boot-up from nodes 1, 2, 3, 4, 5, 6" in p.stderr
    # no cycle ran, so there is no log, and the summary claims none
    assert not (tmp_path / "can_log.csv").exists()
    assert json.loads((tmp_path / "summary.json").read_text())["files"] == ["setpoints.csv", "solution.csv",
                                                                            "summary.json"]


@pytest.mark.parametrize("args, message", [
    (["--sim-fault", "drop=2"], "the fraction must be in"),
    (["--sim-fault", "silent=3@1"], "--sim-fault: only with --can --sim"),  # without --sim
    (["--rate", "-5"], "--rate -5.0: must be a finite number > 0"),
])
def test_bad_can_options(args, message, tmp_path):
    extra = [] if "only with" in message else ["--sim"]
    p = run("--can", *extra, *args, "--out", str(tmp_path / "out"))
    assert p.returncode == 2 and message in p.stderr
    assert not (tmp_path / "out").exists()


def test_the_dynamic_feed_forward_and_the_feedback_from_the_command_line(tmp_path):
    """--dynamic-feed-forward through the plant: the tip's error against the plan well
    below the open-loop run's (the benchmark's figure, in summary.json's plant section);
    the control section says what ran."""
    open_loop = run("--can", "--sim", "--plant", "--out", str(tmp_path / "open"), "--quiet")
    tracked = run("--can", "--sim", "--plant", "--dynamic-feed-forward", "--feedback-gain", "0.02", "--estimator",
                  "kalman", "--out", str(tmp_path / "tracked"), "--quiet")
    assert open_loop.returncode == 0 and tracked.returncode == 0, tracked.stderr
    s0, s1 = (json.loads((tmp_path / f / "summary.json").read_text())["can"] for f in ("open", "tracked"))
    assert s0["control"] == {"feedback_gain": 0.0, "estimator": None, "cable_stiffness_N_per_m": 2e4,
                             "dynamic_feed_forward": None}
    ff = s1["control"]["dynamic_feed_forward"]
    assert s1["control"]["feedback_gain"] == 0.02 and s1["control"]["estimator"] == "kalman"
    assert ff["model_tip_rms_m"]["kept"] < 0.2 * ff["model_tip_rms_m"]["static_plan"]
    assert s1["plant"]["rms_tip_error_m"] < 0.25 * s0["plant"]["rms_tip_error_m"]


@pytest.mark.parametrize("args, message", [
    (["--feedback-gain", "0.1"], "--feedback-gain: only with --can"),
    (["--can", "--sim", "--feedback-gain", "2"], "--feedback-gain 2.0: must be a number in [0, 1]"),
    (["--can", "--sim", "--dynamic-feed-forward"], "--dynamic-feed-forward needs the cables' stiffness"),
])
def test_bad_tracking_options(args, message, tmp_path):
    p = run(*args, "--out", str(tmp_path / "out"))
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.wall_clock
def test_a_realtime_run_reports_its_timing_and_draws_it(tmp_path):
    """summary.json's can.timing, against the run's own log and bus: one SYNC source, the
    missed windows per motor, the SYNC period measured, the histograms summing to the
    cycles; --plot adds can_timing.png."""
    from usrt.cli import main

    # about the timing report, not the host's timing: a missed window at the sweep's speed is several
    # hundred counts, and a shared machine's stall of a process past 100 ms is a SYNC loss at the default
    (tmp_path / "m.toml").write_text("[defaults]\nfollowing_error_limit = 5000\n"
                                     "[can]\nsync_loss_ms = 1000\ntpdo_timeout_cycles = 250\n")
    out = tmp_path / "out"
    assert main(["--trajectory", SWEEP, "--module", str(tmp_path / "m.toml"), "--can", "--sim", "--realtime", *RT_ARGS,
                 "--plot", "--out", str(out), "--quiet"]) == 0
    can = json.loads((out / "summary.json").read_text())["can"]
    t = can["timing"]
    assert t["sync_source"] == "python-can thread (bus.send_periodic)" and t["cycles"] == can["cycles"]
    assert set(t["missed_windows"]) == {f"m{i}" for i in range(1, 7)}
    assert t["missed_windows_percent"]["m1"] == pytest.approx(100 * t["missed_windows"]["m1"] / (t["syncs"] - 1))
    assert t["sync_period_us"] == pytest.approx(4000, rel=0.01)
    assert sum(t["histogram"]["work"]["counts"]) == t["cycles"]
    assert sum(t["histogram"]["sync_interval"]["counts"]) == t["syncs"] - 1
    assert t["work_us"]["p50"] <= t["work_us"]["p99"] <= t["work_us"]["max"]
    assert (out / "can_timing.png").stat().st_size > 10_000


def test_a_lockstep_run_reports_no_missed_window(tmp_path):
    from usrt.cli import main

    assert main(["--trajectory", SWEEP, "--can", "--sim", "--out", str(tmp_path), "--quiet"]) == 0
    t = json.loads((tmp_path / "summary.json").read_text())["can"]["timing"]
    assert t["sync_source"] == "the controller, after its RPDOs (lockstep)"
    assert set(t["missed_windows"].values()) == {0} and t["sync_jitter_us"]["max"] == pytest.approx(0, abs=1e-6)


@pytest.mark.parametrize("args, message", [
    (["--sim", "--rt-priority", "10"], "--rt-priority and --rt-cpus act on the real-time cycles: with --sim, add "
                                       "--realtime"),
    (["--sim", "--realtime", "--rt-priority", "0"], "--rt-priority 0: SCHED_FIFO priorities are 1..99"),
    (["--sim", "--realtime", "--rt-cpus", "4096"], "--rt-cpus 4096: CPU 4096 is not one this process may run on"),
    (["--sim", "--realtime", "--rt-cpus", "one"], "--rt-cpus 'one': expected CPU numbers"),
])
def test_bad_realtime_options_are_refused_before_anything_is_sent(args, message, tmp_path, capsys):
    from usrt.cli import main

    assert main(["--trajectory", SWEEP, "--can", *args, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_sched_fifo_not_permitted_is_refused(tmp_path, capsys, monkeypatch):
    from usrt.cli import main

    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    assert main(["--trajectory", SWEEP, "--can", "--sim", "--realtime", "--rt-priority", "20", "--out",
                 str(tmp_path / "out")]) == 2
    assert "--rt-priority 20: this process may not use SCHED_FIFO (it needs CAP_SYS_NICE" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.skipif(VCAN0, reason="vcan0 exists here: the socketcan path is exercised by the HIL bring-up")
def test_socketcan_without_vcan0_says_how_to_make_it(tmp_path):
    p = run("--can", "--sim", "-i", "socketcan", "-c", "vcan0", "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "cannot open the CAN bus socketcan:vcan0" in p.stderr and "ip link add dev vcan0 type vcan" in p.stderr


def test_firmware_sim_runs_standalone_for_a_while():
    p = firmware_sim("--duration", "0.2", "--fault", "refuse=3:SWITCHED ON")
    assert p.returncode == 0, p.stderr
    assert "drives 1, 2, 3, 4, 5, 6 on virtual:usrt" in p.stderr
    assert "drive 1: SWITCH ON DISABLED" in p.stderr


@pytest.mark.parametrize("args, message", [
    (["--load", "spring:-1"], "expected constant:TORQUE or spring:STIFFNESS"),
    (["--fault", "send-errors=1"], "acts on the master's bus"),
    (["--fault", "emcy=1@x"], "could not convert"),
    (["--duration", "-1"], "--duration -1: must be a finite time > 0"),
])
def test_firmware_sim_bad_options(args, message, capsys):
    from firmware_sim.cli import main

    assert main([*args, *([] if "--duration" in args else ["--duration", "0.1"])]) == 2
    assert message in capsys.readouterr().err


def test_the_closed_loop_through_the_plant(tmp_path):
    """The plan is the dynamic model (inextensible cables, ideal motors); the plant is the
    tail on elastic cables behind the simulated drives. What separates them is bounded by
    - lag: each drive holds a setpoint for a cycle and its critically damped 40 Hz position
      loop follows a ramp 2 zeta / omega behind, tau = 1 / rate + 2 zeta / omega (12 ms);
      an angle moving at |q'| is off by at most |q'| tau, the tip by |d_6'| tau;
    - stretch: a cable at tension T is e = T / k + b / 2 longer than planned (b the toe);
      the most loaded cable of each segment, taken up by one joint with the hole radius as
      lever, turns it by at most e / r_hl, and the tip by that times its distance from o_1."""
    p = run("--model", "dynamic", "--can", "--sim", "--plant", "--plot", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 0, p.stderr
    plant = json.loads((tmp_path / "summary.json").read_text())["can"]["plant"]
    assert plant["cable_stiffness_N_per_m"] == 2e4

    tail = usrt.Tail()
    t, q_des = sweep_q()
    plan = tail.simulate(usrt.Trajectory(t, q_des=q_des), t)
    motor = MotorModel()
    tau = 1 / 250.0 + 2 * motor.damping_ratio / (2 * math.pi * motor.bandwidth_hz)
    k, toe = plant["cable_stiffness_N_per_m"], usrt.ElasticPlant(tail).toe_tension
    stretch = sum(plan.T[:, :, s].max() / k + toe / k for s in range(tail.n_segments))  # b / 2 = T_toe / k
    turn = stretch / tail.params.r_hl
    tips = np.array([tail.kinematics(x)["disks"][-1] for x in plan.q])
    tip_speed = np.linalg.norm(np.gradient(tips, t, axis=0), axis=1).max()
    reach = np.linalg.norm(tips, axis=1).max()  # the tip's distance from o_1
    assert plant["max_joint_angle_error_rad"] < np.abs(plan.v).max() * tau + turn
    assert plant["max_tip_error_m"] < tip_speed * tau + turn * reach
    rows = csv_rows(tmp_path / "plant.csv")
    assert list(rows[0])[:3] == ["t", "t_trajectory", "phi1"] and "T3_2" in rows[0]
    run_line, units = csv_comments(tmp_path / "plant.csv")
    assert json.loads((tmp_path / "summary.json").read_text())["run_id"] in run_line
    assert units == "units: s,s," + ",".join(["rad"] * 12 + ["N"] * 12)  # tie-off and motor tensions
    assert all(r[f"Tm{c}"] == r[f"T{c}"] for r in rows for c in ("1_1", "3_2")), "no friction: the motors pull T"
    streamed = [r for r in rows if 0 <= float(r["t_trajectory"]) <= 0.5]
    assert len(streamed) == 126
    assert (tmp_path / "plant_vs_plan.png").stat().st_size > 10_000


@pytest.mark.parametrize("args, message", [
    (["--can", "--plant"], "--plant: only with --can --sim"),
    (["--can", "--sim", "--plant", "--cable-stiffness", "0"], "--cable-stiffness 0.0: must be a finite number > 0"),
    (["--can", "--sim", "--plant", "--cable-damping", "-1"], "--cable-damping -1.0: must be a finite number >= 0"),
])
def test_bad_plant_options(args, message, tmp_path):
    p = run(*args, "--out", str(tmp_path / "out"))
    assert p.returncode == 2 and message in p.stderr
    assert not (tmp_path / "out").exists()


def in_process(*args):
    from usrt.cli import main

    return main(["--trajectory", SWEEP, *args])


@pytest.mark.parametrize("how", [["-b", "125000"], ["--bus-kwargs", "bitrate=125000"], "module", "environment"])
def test_the_bitrate_set_anywhere_is_the_one_checked(how, tmp_path, monkeypatch, capsys):
    """-b, --bus-kwargs, the module file and python-can's environment: one bitrate, the one
    the bus opens at, the bus-load check sizes (8 times 58.1 % at 125 kbit/s) and the summary names."""
    args = ["--can", "--sim", "--out", str(tmp_path / "out")]
    if how == "module":
        (tmp_path / "m.toml").write_text("[can]\nbitrate = 125000\n")
        args += ["--module", str(tmp_path / "m.toml")]
    elif how == "environment":
        monkeypatch.setenv("CAN_BITRATE", "125000")
    else:
        args += how
    assert in_process(*args) == 2
    err = capsys.readouterr().err
    assert "bus load too high" in err and "on 125 kbit/s" in err and "465.1 %" in err
    assert not (tmp_path / "out").exists()


def test_the_summary_reports_the_bitrate_the_bus_opened_at(tmp_path, monkeypatch):
    opened = []
    import can

    real = can.Bus

    def spy(*a, **kw):
        opened.append(kw.get("bitrate"))
        return real(*a, **kw)

    monkeypatch.setattr(can, "Bus", spy)
    assert in_process("--can", "--sim", "--rate", "100", "-b", "500000", "--out", str(tmp_path), "--quiet") == 0
    c = json.loads((tmp_path / "summary.json").read_text())["can"]
    # per cycle: 12 PDOs of 135 bits, 6 velocity RPDOs of 95, a 55-bit SYNC and the master's 65-bit
    # heartbeat; 6 heartbeats of 65 bits every 100 ms (a tenth a cycle)
    expected = 100 * (12 * 135 + 6 * 95 + 55 + 65 + 6 * 65 / 10) / 500_000
    assert c["bitrate"] == 500_000 and c["bus_load_percent"] == pytest.approx(100 * expected)
    assert opened and set(opened) == {500_000}  # the master's bus and the simulated module's


def saturated(log_rows, limit_nm=0.5):
    """(motor -> streamed cycles whose reported torque is at the limit), counted from the log."""
    counts = {}
    for r in log_rows:
        if r["phase"] == "stream":
            counts.setdefault(r["motor"], 0)
            if r["torque_actual_Nm"] and abs(float(r["torque_actual_Nm"])) >= limit_nm - 0.25e-3:
                counts[r["motor"]] += 1
    return counts


# motors whose torque limit the sweep's accelerations reach (its feed-forward peaks at 0.026 N m, the
# drives' torque at 0.06 N m); saturated, a drive falls 2 100 counts behind: the following-error
# limit out of the way
LOW_TORQUE_LIMIT = 0.04


def low_torque_module(folder):
    path = folder / "low_torque.toml"
    path.write_text(f"[defaults]\ntorque_limit = {LOW_TORQUE_LIMIT}\nfollowing_error_limit = 100000\n")
    return str(path)


def test_torque_saturation_is_counted_and_reported(tmp_path, capsys):
    assert in_process("--can", "--sim", "--module", low_torque_module(tmp_path), "--out", str(tmp_path / "out")) == 0
    tmp_path = tmp_path / "out"
    out = capsys.readouterr().out
    c = json.loads((tmp_path / "summary.json").read_text())["can"]
    from_log = saturated(csv_rows(tmp_path / "can_log.csv"), LOW_TORQUE_LIMIT)
    sat = c["torque_saturation"]
    assert sat["torque_actual"] == from_log and sum(from_log.values()) > 60  # the fast sweep saturates
    assert sat["streamed_samples"] == 126 and sat["refused"] is False
    assert sat["feed_forward"] == {f"m{i}": 0 for i in range(1, 7)}
    total = sum(from_log.values())
    assert f"drive torque at its limit in {total} of 756 streamed motor samples (" in out
    assert ", ".join(f"{m} {n}" for m, n in from_log.items() if n) in out


def test_refused_saturation_stops_the_run_at_the_first_saturated_sample(tmp_path, capsys):
    assert in_process("--can", "--sim", "--module", low_torque_module(tmp_path), "--refuse-saturation", "--out",
                      str(tmp_path / "out"), "--quiet") == 1
    tmp_path = tmp_path / "out"
    err = capsys.readouterr().err
    assert re.search(r"drive \d \(m\d\): torque actual -?0.04 N m at its limit 0.04 N m "
                     r"\(\[can\] refuse_torque_saturation\)", err)
    c = json.loads((tmp_path / "summary.json").read_text())["can"]
    assert set(c["drive_states"].values()) == {"SWITCH ON DISABLED"}
    rows = csv_rows(tmp_path / "can_log.csv")
    # the cycle that read the first torque at the limit quick-stopped (its row's phase is "stopping")
    at_limit = lambda r: r["torque_actual_Nm"] and abs(float(r["torque_actual_Nm"])) >= LOW_TORQUE_LIMIT - 0.25e-3
    assert not any(at_limit(r) for r in rows if r["phase"] == "stream")
    stopped = [r for r in rows if int(r["cycle"]) == c["fault"]["cycle"]]
    assert any(at_limit(r) and int(r["node"]) == c["fault"]["node"] for r in stopped)
    after = [r for r in rows if int(r["cycle"]) >= c["fault"]["cycle"]]
    assert [r["controlword"] for r in after] == sorted((r["controlword"] for r in after), reverse=True)
    assert {r["controlword"] for r in after} == {"0x0002", "0x0000"}  # the quick stop, then Disable Voltage


def test_a_feed_forward_at_the_limit_is_counted_or_refused(tmp_path, capsys):
    """A held pose whose largest cable tension needs exactly the torque limit as
    feed-forward: counted in every streamed sample of that motor, or refused up front."""
    from usrt.cli import main

    traj = tmp_path / "hold.csv"
    traj.write_text("t," + ",".join(f"d{j}_{k}" for k in (1, 2) for j in (1, 2, 3)) + "\n"
                    + "".join(f"{0.01 * s:.2f},0,0,0,0,0,0\n" for s in range(11)))
    assert main(["--trajectory", str(traj), "--out", str(tmp_path / "plan"), "--quiet", "--digits", "17"]) == 0
    first = csv_rows(tmp_path / "plan" / "setpoints.csv")[0]
    torque = {m: abs(float(first[f"{m}_torque"])) for m in (f"m{i}" for i in range(1, 7))}
    limit = max(torque.values())
    # the drive's 0x6072 and the offsets are per mille of the rated torque: at the limit is 1000 of it
    at_limit = [m for m, tq in torque.items() if round(1000 * tq / limit) >= 1000]
    (tmp_path / "m.toml").write_text(f"[defaults]\ntorque_limit = {limit!r}\nrated_torque = {limit!r}\n")
    args = ["--trajectory", str(traj), "--module", str(tmp_path / "m.toml"), "--can", "--sim", "--quiet"]
    main(args + ["--out", str(tmp_path / "counted")])
    sat = json.loads((tmp_path / "counted" / "summary.json").read_text())["can"]["torque_saturation"]
    assert sat["streamed_samples"] == 26  # 0.1 s at 250 Hz
    assert sat["feed_forward"] == {m: 26 if m in at_limit else 0 for m in torque}
    capsys.readouterr()
    assert main(args + ["--refuse-saturation", "--out", str(tmp_path / "refused")]) == 2
    err = capsys.readouterr().err
    assert f"sample 0: motor {at_limit[0]} torque feed-forward {-limit:.4g} N m is at its limit {limit:g} N m " \
           f"([can] refuse_torque_saturation); nothing was sent" in err
    assert not (tmp_path / "refused").exists()


def stream_in_the_background(tmp_path):
    """usrt-run --can --sim --realtime on the sweep (a quick approach), once it is streaming:
    (process, output folder); the partial log on disk says when."""
    (tmp_path / "m.toml").write_text("[can]\napproach_speed = 0.3\n")
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "usrt", "--trajectory", SWEEP, "--module", str(tmp_path / "m.toml"),
                          "--can", "--sim", "--realtime", *RT_ARGS, "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_phase(p, out, "stream")
    return p, out


def staged_log(out):
    """The log a run streams: in its staging folder beside ``out`` until the run ends."""
    found = list(out.parent.glob(f".{out.name}.usrt-*/can_log.partial.csv"))
    return found[0] if found else None


def wait_for_phase(p, out, phase, timeout=30.0):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        partial = staged_log(out)
        if partial is not None and f",{phase}," in partial.read_text():
            return
        if p.poll() is not None:
            raise AssertionError(f"usrt-run ended before the {phase} phase: {p.communicate()}")
        time.sleep(0.001)
    p.kill()
    raise AssertionError(f"no {phase} phase within {timeout} s")


@pytest.mark.wall_clock
@pytest.mark.parametrize("signals, code", [(["SIGINT"], 130), (["SIGTERM"], 143), (["SIGINT", "SIGINT"], 130)])
def test_a_signal_while_streaming_stops_and_disables_every_drive(signals, code, tmp_path):
    import signal

    p, out = stream_in_the_background(tmp_path)
    p.send_signal(getattr(signal, signals[0]))
    if len(signals) > 1:
        wait_for_phase(p, out, "stopping")  # the second comes while the drives are stopping
        p.send_signal(getattr(signal, signals[1]))
    stdout, stderr = p.communicate(timeout=30)
    assert p.returncode == code, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1 and stdout == ""
    assert re.fullmatch(rf"usrt-run: CAN: interrupted by {signals[0]} at cycle \d+ \(t = [\d.]+ s, stream\): every "
                        rf"drive stopped and disabled{' [(]2 signals[)]' if len(signals) > 1 else ''}; wrote "
                        rf"can_log.csv "
                        rf"and summary.json in {re.escape(str(out))}", lines[0])
    summary = json.loads((out / "summary.json").read_text())["can"]
    fault = summary["fault"]
    assert fault["signal"] == signals[0] and fault["node"] is None
    assert set(summary["drive_states"].values()) == {"SWITCH ON DISABLED"}
    rows = csv_rows(out / "can_log.csv")
    assert not (out / "can_log.partial.csv").exists() and staged_log(out) is None
    last = {r["motor"]: r for r in rows}  # each node's last row: what it was last sent and last said
    assert {r["controlword"] for r in last.values()} == {"0x0000"}
    assert {r["state"] for r in last.values()} == {"SWITCH ON DISABLED"}
    # the cycle that saw the signal sent the quick stop; the one before streamed; Disable Voltage
    # once the drives were at rest
    words = {int(r["cycle"]): r["controlword"] for r in rows}
    phases = {int(r["cycle"]): r["phase"] for r in rows}
    assert words[fault["cycle"]] == "0x0002" and words[fault["cycle"] - 1] == "0x000F"
    assert {(phases[k], words[k]) for k in words if k >= fault["cycle"]} == \
        {("stopping", "0x0002"), ("disable", "0x0000"), ("stopped", "0x0000")}


@pytest.mark.wall_clock
def test_a_killed_run_keeps_its_log_up_to_the_last_cycle(tmp_path):
    """SIGKILL cannot be caught: what the log streamed is on disk, whole cycles, as a
    partial log in the run's staging folder (the output folder appears only for a run
    that ended)."""
    import signal

    p, out = stream_in_the_background(tmp_path)
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    assert p.returncode == -signal.SIGKILL
    assert not out.exists()
    rows = csv_rows(staged_log(out))
    cycles = [int(r["cycle"]) for r in rows]
    assert cycles == [k for k in range(cycles[-1] + 1) for _ in range(6)]  # every cycle, every motor, in order
    assert all(r["state"] for r in rows) and "stream" in {r["phase"] for r in rows}


@pytest.mark.wall_clock
@pytest.mark.skipif(not VCAN0, reason="no vcan0 (ip link add dev vcan0 type vcan && ip link set up vcan0); this kernel "
                                      "may have no CAN support")
def test_sigint_against_drives_in_another_process_as_the_bus_saw_it(tmp_path):
    """usrt-firmware-sim in its own process on vcan0, usrt-run streaming to it, a bus
    listener in this one: after SIGINT the last RPDO to every node carries Disable
    Voltage, and the drives say they are in SWITCH ON DISABLED when the simulator ends."""
    import signal

    import can

    last = {}

    def on_frame(msg):
        if 0x201 <= msg.arbitration_id <= 0x27F and len(msg.data) >= 2:  # RPDO1: the controlword first
            last[msg.arbitration_id - 0x200] = int.from_bytes(msg.data[:2], "little")

    listener = can.Bus(interface="socketcan", channel="vcan0")
    notifier = can.Notifier(listener, [on_frame])
    drives = subprocess.Popen([sys.executable, "-m", "firmware_sim.cli", "-i", "socketcan", "-c", "vcan0"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        (tmp_path / "m.toml").write_text("[can]\napproach_speed = 0.3\n")
        out = tmp_path / "out"
        p = subprocess.Popen([sys.executable, "-m", "usrt", "--trajectory", SWEEP, "--module", str(tmp_path / "m.toml"),
                              "--can", "-i", "socketcan", "-c", "vcan0", "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for_phase(p, out, "stream")
        p.send_signal(signal.SIGINT)
        _, stderr = p.communicate(timeout=30)
        assert p.returncode == 130, stderr
    finally:
        drives.send_signal(signal.SIGTERM)
        _, states = drives.communicate(timeout=30)
        notifier.stop()
        listener.shutdown()
    assert last == {n: 0x00 for n in range(1, 7)}
    assert all(f"drive {n}: SWITCH ON DISABLED" in states for n in range(1, 7)), states


def test_the_max_following_error_counts_the_faulting_sample(tmp_path, capsys):
    """A following-error window the sweep overruns: the summary's largest following error
    is the one that tripped the fault (the log's row of the stopping cycle), not the
    largest before it."""
    (tmp_path / "m.toml").write_text("[defaults]\nfollowing_error_limit = 40\n")
    assert in_process("--can", "--sim", "--module", str(tmp_path / "m.toml"), "--out", str(tmp_path / "o"),
                      "--quiet") == 1
    c = json.loads((tmp_path / "o" / "summary.json").read_text())["can"]
    rows = csv_rows(tmp_path / "o" / "can_log.csv")
    at_fault = [abs(int(r["following_error_counts"])) for r in rows
                if int(r["cycle"]) == c["fault"]["cycle"] and r["following_error_counts"]]
    streamed = [abs(int(r["following_error_counts"])) for r in rows
                if r["phase"] == "stream" and r["following_error_counts"]]
    assert max(at_fault) > 40 and max(at_fault) > max(streamed, default=0)
    assert c["max_following_error_counts"] == max(at_fault)
    assert "following error" in c["fault"]["reason"]
    capsys.readouterr()


def test_a_kinematic_plan_through_the_plant_has_no_tension_error(tmp_path, capsys):
    """The kinematic model plans no tensions: no tension error against zero; and on a
    trajectory that starts at 0.2 s, plant.csv's t_trajectory is on that axis."""
    rows = [r for r in csv_rows(SWEEP)]
    shifted = tmp_path / "late.csv"
    header = list(rows[0])
    shifted.write_text(",".join(header) + "\n" + "".join(
        ",".join([repr(float(r["t"]) + 0.2)] + [r[h] for h in header[1:]]) + "\n" for r in rows[::4]))
    out = tmp_path / "o"
    assert main_in_process("--trajectory", str(shifted), "--model", "kinematic", "--can", "--sim", "--plant",
                           "--out", str(out), "--quiet") == 0
    plant = json.loads((out / "summary.json").read_text())["can"]["plant"]
    assert plant["max_tension_error_N"] is None and "no tensions" in plant["tension_error"]
    t_traj = [float(r["t_trajectory"]) for r in csv_rows(out / "plant.csv") if r["t_trajectory"]]
    streamed = [x for x in t_traj if 0.2 - 1e-9 <= x <= 0.7 + 1e-9]
    assert len(streamed) == 126 and abs(streamed[0] - 0.2) < 1e-6  # 0.5 s at 250 Hz from the start at 0.2 s
    capsys.readouterr()


def test_a_fault_after_the_end_of_the_run_is_reported(tmp_path, capsys):
    assert in_process("--can", "--sim", "--sim-fault", "emcy=2@99", "--out", str(tmp_path / "o"), "--quiet") == 0
    err = capsys.readouterr().err
    assert "usrt-run: warning: --sim-fault: drive 2's EMCY 0x2310 never happened: due at 99 s, but the run ended at" \
        in err
    missed = json.loads((tmp_path / "o" / "summary.json").read_text())["can"]["faults_not_reached"]
    assert list(missed) == ["drive 2's EMCY 0x2310"]


def test_a_solution_streams_from_python(tmp_path):
    """Solution.stream: the same run as usrt-run --can --sim, from the API."""
    import usrt

    sol = usrt.run(SWEEP)
    stream = sol.stream({"interface": "virtual", "channel": "api-test", "bitrate": 1_000_000}, sim=True)
    try:
        section, failure = stream.run(str(tmp_path))
    finally:
        stream.close()
    assert failure is None and section["cycles"] > 126 and section["mode"] == "lockstep"
    assert sum(r["phase"] == "stream" for r in csv_rows(tmp_path / "can_log.csv")) == 6 * 126


def main_in_process(*args):
    from usrt.cli import main

    return main(list(args))
