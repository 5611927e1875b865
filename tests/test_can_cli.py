"""usrt-run --can and usrt-firmware-sim from the command line: in-process through their
main(argv), and usrt-firmware-sim once as the installed console script."""

import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from firmware_sim import cli as firmware_cli
from firmware_sim.drive import MotorModel
from helpers import EXAMPLES, run_main, sweep_q
from usrt import cli

SWEEP = os.path.join(EXAMPLES, "sweep.csv")
VCAN0 = os.path.exists("/sys/class/net/vcan0")


def run(*args):
    return run_main(cli.main, "--trajectory", SWEEP, *args)


def firmware_sim(*args):
    return run_main(firmware_cli.main, *args)


def test_streams_the_sweep_to_the_simulated_module(tmp_path):
    p = run("--can", "--sim", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert "CAN: " in p.stdout and "lockstep" in p.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())["can"]
    assert summary["interface"] == "virtual" and "fault" not in summary
    assert summary["bus_load_percent"] == pytest.approx(42.265)
    assert summary["max_following_error_counts"] < 150
    with open(tmp_path / "can_log.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 * summary["cycles"]
    streamed = [r for r in rows if r["phase"] == "stream"]
    assert len(streamed) == 6 * 126  # 0.5 s at 250 Hz, both ends
    assert {r["state"] for r in streamed} == {"OPERATION ENABLED"}
    # the streamed targets are the setpoints, resampled: the first equals setpoints.csv's first
    with open(tmp_path / "setpoints.csv") as f:
        first = next(csv.DictReader(f))
    assert int(streamed[0]["commanded_counts"]) == int(first["m1_counts"])


def test_a_fault_stops_the_run_and_keeps_the_log(tmp_path):
    p = run("--can", "--sim", "--sim-fault", "emcy=2@1.0", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 1
    assert "drive 2 (m2): EMCY 0x2310" in p.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())["can"]
    assert summary["fault"]["node"] == 2 and summary["fault"]["cycle"] == 250
    with open(tmp_path / "can_log.csv") as f:
        cycles = {int(r["cycle"]) for r in csv.DictReader(f)}
    assert cycles == set(range(summary["cycles"])) and 250 in cycles


def test_a_bus_load_above_the_limit_is_refused_and_nothing_written(tmp_path):
    p = run("--can", "--sim", "--rate", "500", "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "bus load too high" in p.stderr and "at most 415 Hz" in p.stderr
    assert not (tmp_path / "out").exists()


def test_no_module_on_the_bus_is_named(tmp_path):
    p = run("--can", "--out", str(tmp_path), "--quiet")  # virtual bus, nobody there
    assert p.returncode == 1
    assert "no boot-up from nodes 1, 2, 3, 4, 5, 6" in p.stderr


@pytest.mark.parametrize("args, message", [
    (["--sim-fault", "drop=2"], "the fraction must be in"),
    (["--sim-fault", "silent=3@1"], "add --sim"),  # without --sim
    (["--rate", "-5"], "rate_hz must be a finite number > 0"),
])
def test_bad_can_options(args, message, tmp_path):
    extra = [] if "add --sim" in message else ["--sim"]
    p = run("--can", *extra, *args, "--out", str(tmp_path / "out"))
    assert p.returncode == 2 and message in p.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.skipif(VCAN0, reason="vcan0 exists here: the socketcan path is exercised by the HIL bring-up")
def test_socketcan_without_vcan0_says_how_to_make_it(tmp_path):
    p = run("--can", "--sim", "-i", "socketcan", "-c", "vcan0", "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "cannot open the CAN bus socketcan:vcan0" in p.stderr and "ip link add dev vcan0 type vcan" in p.stderr


def test_firmware_sim_runs_standalone_for_a_while():
    exe = os.path.join(os.path.dirname(sys.executable), "usrt-firmware-sim")
    p = subprocess.run([exe, "--duration", "0.2", "--fault", "refuse=3:SWITCHED ON"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    assert "drives 1, 2, 3, 4, 5, 6 on virtual:usrt" in p.stderr
    assert "drive 1: SWITCH ON DISABLED" in p.stderr


@pytest.mark.parametrize("args, message", [
    (["--load", "spring:-1"], "expected constant:TORQUE or spring:STIFFNESS"),
    (["--fault", "send-errors=1"], "acts on the master's bus"),
    (["--fault", "emcy=1@x"], "could not convert"),
])
def test_firmware_sim_bad_options(args, message):
    p = firmware_sim(*args, "--duration", "0.1")
    assert p.returncode == 2 and message in p.stderr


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
    with open(tmp_path / "plant.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:3] == ["t", "t_trajectory", "phi1"] and "T3_2" in rows[0]
    streamed = [r for r in rows if 0 <= float(r["t_trajectory"]) <= 0.5]
    assert len(streamed) == 126
    assert (tmp_path / "plant_vs_plan.png").stat().st_size > 10_000


@pytest.mark.parametrize("args, message", [
    (["--can", "--plant"], "add --sim"),
    (["--can", "--sim", "--plant", "--cable-stiffness", "0"], "--cable-stiffness 0.0: must be a finite number > 0"),
    (["--can", "--sim", "--plant", "--cable-damping", "-1"], "--cable-damping -1.0: must be a finite number >= 0"),
])
def test_bad_plant_options(args, message, tmp_path):
    p = run(*args, "--out", str(tmp_path / "out"))
    assert p.returncode == 2 and message in p.stderr
    assert not (tmp_path / "out").exists()
