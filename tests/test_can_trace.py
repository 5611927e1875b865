"""--can-trace records every frame of a CAN run in a standard trace file (python-can's
Logger, the format by the extension); usrt-can-replay plays it back into the controller
with the run's setpoints: the same can_log.csv, byte for byte but for the run line from
a lockstep run, every column but the times from a real-time one; a controller that
parts ways with the trace is stopped at the first frame that differs, named."""

import json

import can
import pytest

from helpers import EXAMPLES, RT_ARGS, csv_comments, csv_rows

SWEEP = f"{EXAMPLES}/sweep.csv"


def record(tmp_path, name, *extra):
    from usrt.cli import main

    out = tmp_path / "run"
    assert main(["--trajectory", SWEEP, "--can", "--sim", "--can-trace", name, "--out", str(out), "--quiet",
                 *extra]) == 0
    return out


def replay(tmp_path, trace, *extra):
    from usrt.replay_cli import main

    out = tmp_path / "replay"
    return main([str(trace), "--trajectory", SWEEP, "--out", str(out), *extra]), out


@pytest.mark.parametrize("name", ["trace.blf", "trace.csv"])
def test_a_lockstep_trace_replays_to_the_same_log(tmp_path, name, capsys):
    run = record(tmp_path, name)
    summary = json.loads((run / "summary.json").read_text())["can"]
    frames = list(can.LogReader(str(run / name)))
    assert summary["trace"] == {"file": name, "frames": len(frames)}
    # every frame both ways: per cycle six RPDOs, a SYNC and the master's heartbeat out (the heartbeat
    # again before each SDO transfer of the end of the run), six TPDOs in -- the last SYNC's read with
    # the answers of those transfers
    ids = [m.arbitration_id for m in frames]
    assert ids.count(0x80) == summary["cycles"] and ids.count(0x201) == ids.count(0x181) >= summary["cycles"]
    assert ids.count(0x77F) > summary["cycles"]
    code, out = replay(tmp_path, run / name)
    assert code == 0, capsys.readouterr().err
    # the same log byte for byte, but for the run line: the replay is a run of its own
    replayed, recorded = (out / "can_log.csv").read_bytes(), (run / "can_log.csv").read_bytes()
    assert replayed.split(b"\n", 1)[1] == recorded.split(b"\n", 1)[1]
    run_id = json.loads((run / "summary.json").read_text())["run_id"]
    assert run_id in csv_comments(run / "can_log.csv")[0] and run_id not in csv_comments(out / "can_log.csv")[0]
    assert csv_comments(out / "can_log.csv")[0].endswith(f": replay of {name}")
    assert f"usrt-can-replay: {len(frames)} frames (lockstep), {summary['cycles']} cycles" in capsys.readouterr().out


@pytest.mark.wall_clock
def test_a_real_time_trace_replays_to_the_same_log_but_the_times(tmp_path, capsys):
    # about the trace, not the host's timing: limits wide enough for a shared machine's stalls
    # (a process held 110 ms is a SYNC loss at the default 100 ms)
    (tmp_path / "m.toml").write_text("[defaults]\nfollowing_error_limit = 5000\n"
                                     "[can]\nsync_loss_ms = 1000\ntpdo_timeout_cycles = 250\n")
    module = ["--module", str(tmp_path / "m.toml")]
    run = record(tmp_path, "trace.asc", "--realtime", *RT_ARGS, *module)
    code, out = replay(tmp_path, run / "trace.asc", *module)
    assert code == 0, capsys.readouterr().err
    assert "(real time: the SYNC read off the trace)" in capsys.readouterr().out
    a, b = csv_rows(run / "can_log.csv"), csv_rows(out / "can_log.csv")
    assert len(a) == len(b) > 0
    assert [{k: v for k, v in r.items() if k != "t"} for r in a] == [{k: v for k, v in r.items() if k != "t"} for r in b]
    # the log's times are the cycles', the replay's the SYNCs' on the trace: apart by at most a
    # period plus how late this run's loop woke, worked and saw its SYNC (as it measured them)
    timing = json.loads((run / "summary.json").read_text())["can"]["timing"]
    late = 1e-6 * sum(timing[k]["max"] for k in ("wake_latency_us", "work_us", "sync_jitter_us"))
    assert max(abs(float(r["t"]) - float(s["t"])) for r, s in zip(a, b)) < 1 / 250 + late


def test_a_controller_that_parts_ways_with_the_trace_is_named(tmp_path, capsys):
    run = record(tmp_path, "trace.log")
    (tmp_path / "m.toml").write_text("[defaults]\nrated_torque = 0.25\n")  # other torque offsets in the RPDOs
    code, _ = replay(tmp_path, run / "trace.log", "--module", str(tmp_path / "m.toml"))
    err = capsys.readouterr().err
    assert code == 1
    assert "usrt-can-replay: frame " in err and " of the trace is 0x" in err and ", the controller sends 0x" in err


@pytest.mark.parametrize("args, message", [
    (["--can-trace", "trace.pdf"], "--can-trace trace.pdf: the extension says the format: one of .blf, .asc"),
    (["--can-trace", "/nowhere/trace.blf"], "--can-trace /nowhere/trace.blf: the folder /nowhere does not exist"),
])
def test_bad_trace_options_are_refused_before_anything_is_written(tmp_path, capsys, args, message):
    from usrt.cli import main

    assert main(["--trajectory", SWEEP, "--can", "--sim", *args, "--out", str(tmp_path / "o")]) == 2
    assert message in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_replay_of_no_trace_is_refused(tmp_path, capsys):
    code, _ = replay(tmp_path, tmp_path / "none.blf")
    assert code == 2 and "none.blf: no such trace file" in capsys.readouterr().err
    (tmp_path / "empty.csv").write_text("timestamp,arbitration_id,extended,remote,error,dlc,data\n")
    code, _ = replay(tmp_path, tmp_path / "empty.csv")
    assert code == 2 and "empty.csv: holds no frame" in capsys.readouterr().err


def test_a_trace_on_a_full_disk_fails_the_run_but_writes_the_rest(tmp_path, monkeypatch, capsys):
    """The disk holding the trace fills after 500 frames. Old: the trace's OSError escaped
    usrt-run as a traceback and the staged folder, the finished run in it, was thrown
    away. Now the run is written (solution, can_log.csv, plant.csv, summary.json with the
    reason), no partial trace is left, one line names the trace, and the exit status is 1."""
    import errno
    import os

    from usrt.cli import main
    from usrt.control import can_trace

    logger = can.Logger

    class FillingDisk(can.Listener):
        def __init__(self, path):
            self.writer, self.frames = logger(path), 0

        def on_message_received(self, msg):
            if self.frames == 500:
                raise OSError(errno.ENOSPC, "No space left on device")
            self.frames += 1
            self.writer.on_message_received(msg)

        def stop(self):
            self.writer.stop()

    monkeypatch.setattr(can_trace.can, "Logger", FillingDisk)
    out = tmp_path / "run"
    code = main(["--trajectory", SWEEP, "--can", "--sim", "--plant", "--can-trace", "trace.log", "--out", str(out),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 1
    written = sorted(os.listdir(out))
    assert {"solution.csv", "can_log.csv", "plant.csv", "summary.json"} <= set(written)
    assert not any(name.startswith("trace") for name in written), written
    summary = json.loads((out / "summary.json").read_text())["can"]
    reason = "the CAN trace trace.log could not be written ([Errno 28] No space left on device)"
    assert summary["fault"]["message"].startswith(reason)
    assert summary["trace"]["frames"] == 500 and summary["trace"]["error"].startswith(reason)
    assert len(csv_rows(out / "can_log.csv")) == 6 * summary["cycles"] > 0 and len(csv_rows(out / "plant.csv")) > 0
    lines = [line for line in err.splitlines() if "trace" in line]  # (besides the run's own warnings)
    assert len(lines) == 1 and lines[0].startswith(f"usrt-run: CAN: {reason}"), err
