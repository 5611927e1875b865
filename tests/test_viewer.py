"""usrt-view and usrt.view on the server side: what the viewer draws at a time (against
the engine's kinematics of that row, and the CSV's own tip), the cables' colours and
dashes, the body wrench, the plant beside its plan, the CAN log, the HTML export, the
command line and its refusals. The browser itself: tests/test_viewer_browser.py."""

import base64
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs viser (pip install 'usrt[viewer]')")

import msgspec  # noqa: E402  (viser's dependency: its recordings are msgpack)
import zstandard  # noqa: E402

import usrt  # noqa: E402
from helpers import EXAMPLES  # noqa: E402
from usrt.viewer import app, scene  # noqa: E402
from usrt.viewer.cli import main  # noqa: E402
from usrt.viewer.export import frame_samples  # noqa: E402
from usrt.viewer.viewed_run import ViewedRun, read_folder  # noqa: E402

SWEEP = os.path.join(EXAMPLES, "sweep.csv")


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("viewer") / "sweep"
    usrt.run(SWEEP).write(str(folder))
    return folder


@pytest.fixture(scope="module")
def plant_folder(tmp_path_factory):
    """The sweep, statically solved, streamed to the simulated drives moving the tail."""
    from usrt.cli import main as usrt_run

    folder = tmp_path_factory.mktemp("viewer") / "plant"
    assert usrt_run(["--trajectory", SWEEP, "--can", "--sim", "--plant", "--out", str(folder), "--quiet"]) == 0
    return folder


@pytest.fixture
def viewer_of():
    opened = []

    def start(run, **options):
        v = app.Viewer(run if isinstance(run, ViewedRun) else read_folder(run), port=0, **options)
        opened.append(v)
        return v

    yield start
    for v in opened:
        v.close()


def rotate(wxyz, v):
    """v rotated by the unit quaternion (w, x, y, z): v + 2 w (u x v) + 2 u x (u x v)."""
    w, u = wxyz[0], np.asarray(wxyz[1:])
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


def assert_pose_drawn(v, kin, tie_off, root="/tail"):
    """The nodes under ``root`` hold the geometry of ``kin`` (float32 on the wire)."""
    close = dict(rtol=0, atol=2e-7)
    n = len(kin["joints"])
    spine = v.nodes[f"{root}/spine"].points
    np.testing.assert_allclose(spine[:, 0], np.vstack([kin["disks"][0], np.column_stack(
        [kin["joints"], kin["disks"][1:]]).reshape(-1, 3)[:-1]]), **close)
    np.testing.assert_allclose(spine[-1, 1], kin["disks"][-1], **close)
    np.testing.assert_allclose(v.nodes[f"{root}/links"].points[:, 0], kin["joints"], **close)
    np.testing.assert_allclose(v.nodes[f"{root}/links"].points[:, 1], kin["disks"][1:], **close)
    np.testing.assert_allclose(v.nodes[f"{root}/joints"].points, kin["joints"], **close)
    np.testing.assert_allclose(v.nodes[f"{root}/holes"].points, kin["holes"].reshape(-1, 3), **close)
    disks = v.nodes[f"{root}/disks"]
    for i in range(n + 1):
        np.testing.assert_allclose(disks.batched_positions[i], kin["disks"][i], **close)
        for axis in range(3):  # the disk's frame is the link's: R e_a is column a
            np.testing.assert_allclose(rotate(disks.batched_wxyzs[i], np.eye(3)[axis]), kin["rotations"][i][:, axis],
                                       atol=1e-6)
    coils = v.nodes[f"{root}/springs"].points
    per_coil = len(coils) // n
    for i in range(n):  # each coil runs from the lower anchor to the upper one
        np.testing.assert_allclose(coils[i * per_coil, 0], kin["spring_lower"][i], **close)
        np.testing.assert_allclose(coils[(i + 1) * per_coil - 1, 1], kin["spring_upper"][i], **close)
    for k, end in enumerate(tie_off):
        for j in range(3):
            dashes = v.nodes[f"{root}/cables/segment{k + 1}/cable{j + 1}"].points.reshape(end, scene.DASHES, 2, 3)
            np.testing.assert_allclose(dashes[:, 0, 0], kin["holes"][:end, j], **close)
            np.testing.assert_allclose(dashes[:, -1, 1], kin["holes"][1:end + 1, j], **close)
            along = np.cross(dashes[..., 1, :] - dashes[..., 0, :], (kin["holes"][1:end + 1, j] -
                                                                     kin["holes"][:end, j])[:, None, :])
            assert np.abs(along).max() < 1e-8  # every dash lies on its chord
    np.testing.assert_allclose(v.nodes[f"{root}/tip"].points[0], kin["disks"][-1], **close)


def test_the_scene_at_a_time_is_the_engine_s_kinematics_of_that_row(sweep_folder, viewer_of):
    v = viewer_of(sweep_folder)
    sol = usrt.Solution.read(sweep_folder)
    tail = usrt.Tail(sol.params)
    for when in (0.0, 0.1234, 0.25, 0.3336, 0.5):
        i = v.show(when)
        assert i == int(np.argmin(np.abs(sol.t - when)))  # the sample nearest to the time
        assert v.sample == i and abs(v.time - when) < 1e-12
        kin = tail.kinematics(sol.q[i])
        assert_pose_drawn(v, kin, sol.params.tie_off)
        # the tip drawn is the row's tip_x..z, which usrt-run wrote
        np.testing.assert_allclose(v.nodes["/tail/tip"].points[0], sol.tip[i], atol=2e-7)
        np.testing.assert_allclose(v.pose.tip, sol.tip[i], rtol=1e-9, atol=1e-12)
        past = v.nodes["/trace/past"].points
        if i > 0:
            assert len(past) == i
            np.testing.assert_allclose(past[-1, 1], sol.tip[i], atol=2e-7)
    assert f"t = {sol.t[i]:.4f} s" in v.sample_text.content


def test_the_scene_holds_every_node_of_the_tail(sweep_folder, viewer_of):
    v = viewer_of(sweep_folder)
    cables = {f"/tail/cables/segment{k}/cable{j}" for k in (1, 2) for j in (1, 2, 3)}
    parts = {f"/tail/{p}" for p in ("spine", "links", "joints", "holes", "disks", "springs", "tip")}
    assert set(v.nodes) == cables | parts | {"/grid", "/trace/all", "/trace/past", "/time", "/unsolved", "/wrench"}
    # and viser holds each one as a scene node the browser is sent
    assert set(v.nodes) <= set(v.server.scene._handle_from_node_name)


def luminance(rgb):
    return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]


def test_cables_are_coloured_by_tension_and_slack_ones_dashed_grey(sweep_folder, viewer_of):
    v = viewer_of(sweep_folder)
    sol = usrt.Solution.read(sweep_folder)
    peak = np.nanmax(sol.T)
    seen_slack = seen_taut = 0
    for i in range(0, len(sol), 25):
        v.show(sol.t[i])
        colours = []
        for k, end in enumerate(sol.params.tie_off):
            for j in range(3):
                node = v.nodes[f"/tail/cables/segment{k + 1}/cable{j + 1}"]
                colour = tuple(int(c) for c in node.colors[0, 0])
                assert (node.colors == node.colors[0, 0]).all()
                d = node.points.reshape(end, scene.DASHES, 2, 3)
                gaps = np.linalg.norm(d[:, 1:, 0] - d[:, :-1, 1], axis=-1)
                if sol.taut[i, k, j]:
                    seen_taut += 1
                    assert colour != scene.SLACK_COLOUR and gaps.max() < 1e-6  # drawn whole
                    colours.append((sol.T[i, j, k], colour))
                else:
                    seen_slack += 1
                    assert colour == scene.SLACK_COLOUR and gaps.min() > 1e-4  # dashed
        # a higher tension is drawn darker (the scale runs pale yellow to dark red)
        colours.sort()
        for (t1, c1), (t2, c2) in zip(colours, colours[1:]):
            if t2 - t1 > 0.02 * peak:
                assert luminance(c2) < luminance(c1)
    assert seen_slack and seen_taut
    assert scene.tension_colour(0.0, peak) == tuple(scene.TENSION_STOPS[0].astype(int))
    assert scene.tension_colour(peak, peak) == tuple(scene.TENSION_STOPS[-1].astype(int))


def test_a_kinematic_run_draws_each_cable_in_its_number_s_colour(tmp_path, viewer_of):
    usrt.run(SWEEP, model="kinematic").write(str(tmp_path / "kin"))
    v = viewer_of(tmp_path / "kin")
    for k in (1, 2):
        for j in (1, 2, 3):
            node = v.nodes[f"/tail/cables/segment{k}/cable{j}"]
            assert tuple(node.colors[0, 0]) == scene.CABLE_COLOURS[j - 1]
    assert "no tensions" in v.sample_text.content


def static_body_wrench(tail, q):
    """docs/model.md section 8, statics: F_b = (sum m) g_b, M_b = sum c_j x m_j g_b, g_b = -g e_x."""
    p = tail.params
    g = np.array([-p.g, 0.0, 0.0])
    coms = tail.kinematics(q)["coms"]
    m = np.asarray(p.mass)
    return np.concatenate([m.sum() * g, np.sum(np.cross(coms, m[:, None] * g), axis=0)])


def without_wrench_columns(folder, out):
    """A copy of ``folder`` whose solution.csv lacks the body wrench, as usrt-run wrote it
    before it had one."""
    shutil.copytree(folder, out)
    path = out / "solution.csv"
    lines = path.read_text().splitlines()
    header = lines[2].split(",")
    keep = [i for i, c in enumerate(header) if not c.startswith(("Fb_", "Mb_"))]
    assert len(keep) == len(header) - 6
    lines[1:] = [",".join(line.split(",")[i] for i in keep) for line in lines[1:]]
    path.write_text("\n".join(lines) + "\n")


def assert_arrows_drawn(v, wrench, times):
    """At each time, the force and moment arrows from o_1 along the sample's wrench, the
    run's largest force (moment) drawn ARROW_REACH long; the panel prints it."""
    F, M = np.linalg.norm(wrench[:, :3], axis=1), np.linalg.norm(wrench[:, 3:], axis=1)
    for when in times:
        i = v.show(when)
        force, moment = v.nodes["/wrench"].points
        np.testing.assert_allclose(force[0], 0.0)  # both at o_1
        np.testing.assert_allclose(moment[0], 0.0)
        np.testing.assert_allclose(force[1], app.ARROW_REACH * wrench[i, :3] / F.max(), atol=1e-7)
        np.testing.assert_allclose(moment[1], app.ARROW_REACH * wrench[i, 3:] / M.max(), atol=1e-7)
        assert f"{wrench[i, 0]:.3g}" in v.sample_text.content


def test_the_body_wrench_usrt_run_wrote_is_drawn(sweep_folder, tmp_path, viewer_of):
    """The static sweep's solution.csv (Fb_x..Mb_z): the weight of the tail and its moment
    at each sample's shape, computed here from the kinematics."""
    v = viewer_of(sweep_folder)
    sol = usrt.Solution.read(sweep_folder)
    tail = usrt.Tail(sol.params)
    wrench = np.array([static_body_wrench(tail, q) for q in sol.q])
    np.testing.assert_allclose(v.run.body_wrench, wrench, rtol=1e-9, atol=1e-12)
    assert_arrows_drawn(v, wrench, (0.0, 0.2, 0.5))
    assert v.nodes["/wrench"].points[0][1][0] < 0  # statics: the tail's weight pulls the body down (-x)
    # a folder from before the body wrench: no arrows, and none in the panel
    without_wrench_columns(sweep_folder, tmp_path / "old")
    old = viewer_of(tmp_path / "old")
    assert old.run.body_wrench is None and "/wrench" not in old.nodes
    assert "body wrench" not in old.sample_text.content


def test_a_dynamic_run_s_body_wrench_is_drawn_from_the_solution_in_memory(viewer_of):
    sol = usrt.run(SWEEP, model="dynamic")
    v = viewer_of(ViewedRun.of(sol))
    np.testing.assert_array_equal(v.run.body_wrench, sol.body_wrench)
    assert np.abs(sol.body_wrench[:, 3:] - sol.body_wrench[0, 3:]).max() > 0.01  # it changes along the sweep
    assert_arrows_drawn(v, sol.body_wrench, (0.0, 0.123, 0.31, 0.5))


def test_the_plant_is_drawn_solid_beside_its_plan_ghosted(plant_folder, viewer_of):
    v = viewer_of(plant_folder)
    sol = usrt.Solution.read(plant_folder)
    tail = usrt.Tail(sol.params)
    plant = np.genfromtxt(plant_folder / "plant.csv", delimiter=",", skip_header=3)
    t_traj, q_plant = plant[:, 1], plant[:, 2:14]
    assert {"/plan/spine", "/plan/rims", "/plan/cables"} <= set(v.nodes)
    for when in (0.05, 0.25, 0.45):
        i = v.show(when)
        c = int(np.argmin(np.abs(t_traj - sol.t[i])))
        assert_pose_drawn(v, tail.kinematics(q_plant[c]), sol.params.tie_off)  # achieved: solid
        plan = tail.kinematics(sol.q[i])
        ghost = v.nodes["/plan/spine"].points
        np.testing.assert_allclose(ghost[-1, 1], plan["disks"][-1], atol=2e-7)  # planned: the ghost
        np.testing.assert_allclose(v.nodes["/plan/cables"].points[0], plan["holes"][:2, 0], atol=2e-7)
        # the achieved cables are coloured by the plant's tensions
        T = plant[c, 14:20].reshape(2, 3)  # T1_1..T3_2: [segment, cable] (the motor tensions Tm follow)
        for k in range(2):
            for j in range(3):
                colour = tuple(v.nodes[f"/tail/cables/segment{k + 1}/cable{j + 1}"].colors[0, 0])
                expected = scene.tension_colour(T[k, j], v.scene.peak) if T[k, j] > 0 else scene.SLACK_COLOUR
                assert colour == expected
        assert "plant" in v.sample_text.content


def test_the_can_log_is_set_on_the_trajectory_s_time_axis(plant_folder):
    run = read_folder(plant_folder)
    log = run.can_log
    assert log.motors == ["m1", "m2", "m3", "m4", "m5", "m6"]
    plant = np.genfromtxt(plant_folder / "plant.csv", delimiter=",", skip_header=3)
    # plant.csv's own module time less trajectory time is the same offset
    np.testing.assert_allclose(log.offset, plant[0, 0] - plant[0, 1], atol=1e-9)
    rows = np.genfromtxt(plant_folder / "can_log.csv", delimiter=",", skip_header=3, dtype=None, encoding="utf-8")
    m3 = [r for r in rows if r[3] == "m3"]
    np.testing.assert_array_equal(log.commanded[:, 2], [r[6] for r in m3])
    assert len(log.t) == len(m3)


def test_the_can_log_is_plotted_per_motor(plant_folder, viewer_of):
    v = viewer_of(plant_folder)
    plots = v.can_plots
    assert len(plots) == 6
    log = v.run.can_log
    x, commanded, actual = plots[2].data
    np.testing.assert_allclose(x, log.t - log.offset)
    np.testing.assert_array_equal(commanded, log.commanded[:, 2])
    np.testing.assert_array_equal(actual, log.actual[:, 2])


def test_an_unsolved_sample_is_said_and_no_tail_drawn(viewer_of):
    sol = usrt.run(SWEEP)
    sol.status[100], sol.q[100] = "did_not_converge", np.nan
    v = viewer_of(ViewedRun.of(sol))
    v.show(sol.t[100])
    assert v.pose is None and not v.nodes["/tail/spine"].visible
    assert v.nodes["/unsolved"].visible and "did_not_converge" in v.nodes["/unsolved"].text
    v.show(sol.t[101])
    assert v.pose is not None and v.nodes["/tail/spine"].visible and not v.nodes["/unsolved"].visible
    # the tip's trace breaks at the unsolved sample
    assert len(v.nodes["/trace/past"].points) == 100 - 1


def test_a_long_run_s_tip_path_is_drawn_through_fewer_samples(sweep_folder, viewer_of, monkeypatch):
    monkeypatch.setattr(app, "TRACE_POINTS", 50)
    v = viewer_of(sweep_folder)
    sol = v.run.solution
    whole = v.nodes["/trace/all"].points
    assert len(whole) == len(range(0, 500, 11))  # through every 11th sample (501 / 50, up), then the last
    np.testing.assert_allclose(whole[0, 0], sol.tip[0], atol=2e-7)
    np.testing.assert_allclose(whole[-1, 1], sol.tip[-1], atol=2e-7)
    np.testing.assert_allclose(whole[1:, 0], whole[:-1, 1])  # one unbroken path
    for when in (0.1234, 0.3):
        i = v.show(when)
        past = v.nodes["/trace/past"].points
        assert len(past) == -(-i // 11)  # the samples 0, 11, ... before i, then i itself
        np.testing.assert_allclose(past[-1, 1], sol.tip[i], atol=2e-7)  # up to the tip drawn


def test_playing_moves_the_timeline_at_the_speed(sweep_folder, viewer_of):
    v = viewer_of(sweep_folder, speed=0.5)
    v.show(0.0)
    start = time.monotonic()
    v.play()
    while v.time < 0.1 and time.monotonic() - start < 5:
        time.sleep(0.02)
    v.pause()
    elapsed = time.monotonic() - start
    # 0.1 s of trajectory at half speed takes 0.2 s of wall time at least (a busy machine: more)
    assert v.time >= 0.1 and elapsed >= 0.2 - 1e-3
    assert v.sample == v.run.index_at(v.time)
    assert v.play_button.label == "Play"


def test_frames_of_the_export():
    t = np.linspace(0, 0.5, 501)
    idx, durations, fps = frame_samples(t, speed=0.1, fps=30)
    assert fps == 30 and idx[0] == 0 and idx[-1] == 500
    assert np.all(np.diff(idx) > 0)  # no sample twice in a row
    np.testing.assert_allclose(durations.sum(), 0.5 / 0.1)  # plays over span / speed
    np.testing.assert_allclose(np.median(durations), 1 / 30, rtol=0.1)
    # a long run at a high rate keeps the frame count bounded by lowering the rate
    idx, durations, fps = frame_samples(np.linspace(0, 1000, 100001), speed=1.0, fps=30, max_frames=500)
    assert len(idx) <= 502 and fps == pytest.approx(0.5)


def read_embedded_recording(html):
    data = re.search(r'window.__VISER_EMBED_DATA__="([A-Za-z0-9+/=]+)"', html).group(1)
    raw = zstandard.ZstdDecompressor().decompressobj().decompress(base64.b64decode(data)[8:])
    length = int.from_bytes(raw[:8], "little")
    return msgspec.msgpack.decode(raw[8:8 + length])


def test_export_writes_one_page_holding_the_recording(sweep_folder, tmp_path, capsys):
    out = tmp_path / "tail.html"
    assert main([str(sweep_folder), "--export", str(out), "--speed", "0.25", "--fps", "20"]) == 0
    assert "wrote" in capsys.readouterr().out
    html = out.read_text()
    assert "<html" in html and "ws://" not in html.split("__VISER_EMBED_DATA__")[0][-2000:]
    recording = read_embedded_recording(html)
    assert recording["durationSeconds"] == pytest.approx(0.5 / 0.25)
    names = {m[1].get("name") for m in recording["messages"]}
    assert {"/tail/spine", "/tail/cables/segment2/cable3", "/time"} <= names
    labels = [m[1]["updates"]["text"] for m in recording["messages"]
              if m[1].get("name") == "/time" and "text" in m[1].get("updates", {})]
    assert labels[-1] == "t = 0.500 s" and len(labels) > 30
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]


# --- the command line ---------------------------------------------------------------------


@pytest.fixture
def no_server(monkeypatch):
    """Fail the test if a server is started."""
    def refuse(*a, **k):
        raise AssertionError("a server was started")

    monkeypatch.setattr(app, "start_server", refuse)


def bad_copy(folder, tmp_path, edit):
    out = tmp_path / "bad"
    shutil.copytree(folder, out)
    path = out / "solution.csv"
    path.write_text(edit(path.read_text()))
    return out


@pytest.mark.parametrize("case, message", [
    ("missing", "no such folder"),
    ("empty", "no solution.csv: not a usrt-run output folder"),
    ("bad number", "solution.csv: column theta2, row 3: 'x' is not a number"),
    ("ragged", "solution.csv: row 4 has"),
    ("no column", "solution.csv: no column tip_y"),
    ("no wrench column", "solution.csv: the body wrench lacks column Mb_y (it has Fb_x, Fb_y, Fb_z, Mb_x, Mb_z)"),
    ("time", "solution.csv: column t, row 3: time does not increase"),
    ("bad summary", "summary.json: not JSON"),
])
def test_bad_input_is_named_and_no_server_starts(case, message, sweep_folder, tmp_path, capsys, no_server):
    if case == "missing":
        folder = tmp_path / "nowhere"
    elif case == "empty":
        folder = tmp_path
    elif case == "bad summary":
        folder = tmp_path / "bad"
        shutil.copytree(sweep_folder, folder)
        (folder / "summary.json").write_text("{not json")
    else:
        def edit(text):
            lines = text.splitlines()
            if case == "bad number":
                cells = lines[5].split(",")
                cells[8] = "x"  # theta2 of data row 3
                lines[5] = ",".join(cells)
            elif case == "ragged":
                lines[6] += ",1"
            elif case == "time":
                cells = lines[5].split(",")
                cells[0] = "0"  # data row 3 at the first row's time
                lines[5] = ",".join(cells)
            else:
                header = lines[2].split(",")
                drop = header.index("tip_y" if case == "no column" else "Mb_y")
                lines[1:] = [",".join(c for i, c in enumerate(line.split(",")) if i != drop) for line in lines[1:]]
            return "\n".join(lines) + "\n"

        folder = bad_copy(sweep_folder, tmp_path, edit)
    assert main([str(folder), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usrt-view: error: ") and message in err, err


def test_a_bad_plant_csv_is_named(plant_folder, tmp_path, capsys, no_server):
    folder = tmp_path / "p"
    shutil.copytree(plant_folder, folder)
    text = (folder / "plant.csv").read_text().splitlines()
    cells = text[10].split(",")  # data row 8: phi4
    cells[5] = "oops"
    text[10] = ",".join(cells)
    (folder / "plant.csv").write_text("\n".join(text) + "\n")
    assert main([str(folder), "--no-browser"]) == 2
    assert "plant.csv: column phi4, row 8: 'oops' is not a number" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--speed", "0"], "--speed 0: expected a positive number"),
    (["--fps", "10"], "--fps goes with --export"),
    (["--port", "70000"], "--port 70000: expected 0..65535"),
    (["--time", "9"], "--time 9: outside the run, 0..0.5 s"),
    (["--host", "no-such-host.invalid"], "--host no-such-host.invalid"),
    (["--host", "192.0.2.7"], "--host 192.0.2.7: cannot listen there"),  # TEST-NET: no address here
])
def test_bad_options_are_refused(args, message, sweep_folder, capsys, no_server):
    assert main([str(sweep_folder), "--no-browser", *args]) == 2
    assert message in capsys.readouterr().err


def test_a_taken_port_is_refused(sweep_folder, capsys, no_server):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main([str(sweep_folder), "--no-browser", "--port", str(port)]) == 2
    assert f"--port {port}: in use" in capsys.readouterr().err


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"usrt-view (usrt) {usrt.__version__}"


def test_usrt_view_serves_on_localhost_prints_the_url_and_stops_on_sigterm(sweep_folder):
    """The process itself is what is tested here: its output, its socket, its exit."""
    p = subprocess.Popen([sys.executable, "-m", "usrt.viewer.cli", str(sweep_folder), "--no-browser", "--port", "0"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        url = re.search(r"http://\S+", line).group(0)
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b"<html" in r.read(2000).lower()
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, err
    assert "stopped" in out
    port = int(url.rsplit(":", 1)[1])
    with pytest.raises(OSError), socket.create_connection(("127.0.0.1", port), timeout=2):
        pass


def test_usrt_view_of_a_solution_in_memory(capsys):
    sol = usrt.run(SWEEP, model="kinematic")
    v = usrt.view(sol, port=0, open_browser=False, block=False)
    try:
        assert f"at {v.url}" in capsys.readouterr().out
        assert v.run.solution is sol and v.sample == 0
    finally:
        v.close()
