"""usrt-export (alone and --attach), the README's MJCF attach recipe, and
usrt-run --export-mjcf; bad input exits 2 and writes nothing."""

import os
import shutil

import mujoco
import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, ROOT
from usrt.cli import main as usrt_run
from usrt.export import TailCoordinates, names
from usrt.export.cli import main
from usrt.export.passive import passive_callback

ROBOT = os.path.join(ROOT, "tests", "data", "quadruped", "quadruped.xml")


def tail_sites_in_base_frame(model, data, coords, q):
    """Every site on the tail's bodies in the base body's frame, (count, 3), and the names."""
    coords.set_state(data, q)
    mujoco.mj_forward(model, data)
    R = data.xmat[coords.base].reshape(3, 3)
    origin = data.xpos[coords.base]
    tail_bodies = {b for b in range(model.nbody) if _descends(model, b, coords.base)}
    ours = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)
            if model.site_bodyid[i] in tail_bodies]
    return ours, np.array([R.T @ (data.site(s).xpos - origin) for s in ours])


def _descends(model, body, ancestor):
    while body > 0:
        if body == ancestor:
            return True
        body = model.body_parentid[body]
    return False


def engine_sites(tail, q, prefix="tail_"):
    k = tail.kinematics(q)
    nm = names(prefix, 6, [3, 6])
    table = {nm["tip"]: k["disks"][6]}
    for i in range(7):
        table[nm["disks"][i]] = k["disks"][i]
        for j in range(3):
            table[nm["holes"][i][j]] = k["holes"][i, j]
    for i in range(6):
        table[nm["coms"][i]] = k["coms"][i]
        table[nm["spring_lower"][i]] = k["spring_lower"][i]
        table[nm["spring_upper"][i]] = k["spring_upper"][i]
    return table


def nothing_written(directory):
    return not [p for p in os.listdir(directory) if p != "robot.xml" and not p.startswith("meshes")]


def test_export_writes_a_model_that_compiles(tmp_path, capsys):
    out = tmp_path / "tail.xml"
    params = tmp_path / "p.toml"
    params.write_text("mass = [0.08, 0.08, 0.07, 0.07, 0.06, 0.06]\n")
    assert main(["--mjcf", str(out), "--params", str(params), "--prefix", "t1_"]) == 0
    assert "wrote" in capsys.readouterr().out
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nq == 12 and model.nu == 6 and model.ntendon == 12
    assert list(model.body_mass[2:]) == [0.08, 0.08, 0.07, 0.07, 0.06, 0.06]
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "t1_disk6_hole2") >= 0
    assert main(["--mjcf", str(out), "--actuators", "none"]) == 0
    assert mujoco.MjModel.from_xml_path(str(out)).nu == 0
    assert not list(tmp_path.glob(".*.tmp"))


def test_attach_mounts_the_tail_at_the_site_exactly(tmp_path, tail, rng):
    """The combined file (in another directory than the robot: the mesh must still load)
    has the robot, its keyframe extended by the tail's rest pose, and the tail exactly:
    its sites in the base frame are the engine's to 1e-12, the base frame is the site's."""
    out = tmp_path / "elsewhere" / "go.xml"
    out.parent.mkdir()
    assert main(["--mjcf", str(out), "--attach", ROBOT, "--site", "tail_mount"]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    robot = mujoco.MjModel.from_xml_path(ROBOT)
    assert model.nq == robot.nq + 12 and model.nu == robot.nu + 6
    assert model.body_mass.sum() == pytest.approx(robot.body_mass.sum() + 0.45, rel=1e-14)
    key = model.key("stand")
    assert np.array_equal(key.qpos[:robot.nq], robot.key("stand").qpos) and not key.qpos[robot.nq:].any()
    data = mujoco.MjData(model)
    coords = TailCoordinates(model, 6)
    for q in [rng.uniform(-0.6, 0.6, 12) for _ in range(5)]:
        sites, local = tail_sites_in_base_frame(model, data, coords, q)
        expected = engine_sites(tail, q)
        assert len(sites) == len(expected)
        assert max(np.abs(local[i] - expected[s]).max() for i, s in enumerate(sites)) < 1e-12
    mount = data.site("tail_mount")
    assert np.abs(data.xpos[coords.base] - mount.xpos).max() < 1e-15
    assert np.abs(data.xmat[coords.base] - mount.xmat).max() < 1e-15
    # the robot's default joint armature (0.01) does not reach the tail's hinges
    assert not model.dof_armature[coords.dof].any()


def test_attached_tail_takes_the_exact_callback(tmp_path, tail):
    """The callback on the combined model; exporting again meanwhile (which compiles,
    suspending the callback) leaves it installed."""
    out = tmp_path / "go.xml"
    assert main(["--mjcf", str(out), "--attach", ROBOT, "--site", "tail_mount", "--actuators", "none"]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    data = mujoco.MjData(model)
    coords = TailCoordinates(model, 6)
    q, v = np.radians(np.linspace(-38, 30, 12)), np.linspace(-1, 1, 12)
    with passive_callback(model, usrt.Parameters()):
        assert main(["--mjcf", str(tmp_path / "again.xml"), "--attach", ROBOT, "--site", "tail_mount"]) == 0
        assert main(["--mjcf", str(tmp_path / "alone.xml")]) == 0
        coords.set_state(data, q, v)
        mujoco.mj_forward(model, data)
        assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q) - tail.damping_forces(q, v)).max() < 1e-10


@pytest.mark.parametrize("robot, site, message", [
    ("good", "nowhere", "no site named 'nowhere'"),
    ("<mujoco><worldbody><body>", "tail_mount", "not a MuJoCo model"),
    ("<mujoco><worldbody><body name='tail_base'><site name='tail_mount'/></body></worldbody></mujoco>",
     "tail_mount", "cannot be attached"),
    ("<mujoco><worldbody><body><freejoint/><geom type='mesh' mesh='absent'/><site name='tail_mount'/></body>"
     "</worldbody></mujoco>", "tail_mount", "does not compile"),
])
def test_attach_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, robot, site, message):
    if robot == "good":
        shutil.copy(ROBOT, tmp_path / "robot.xml")
        shutil.copytree(os.path.join(os.path.dirname(ROBOT), "meshes"), tmp_path / "meshes")
    else:
        (tmp_path / "robot.xml").write_text(robot)
    out = tmp_path / "combined.xml"
    assert main(["--mjcf", str(out), "--attach", str(tmp_path / "robot.xml"), "--site", site]) == 2
    err = capsys.readouterr().err
    assert message in err and "usrt-export: error" in err
    assert nothing_written(tmp_path)


def test_other_bad_input_exits_2(tmp_path, capsys):
    out = tmp_path / "tail.xml"
    assert main(["--mjcf", str(out), "--attach", ROBOT]) == 2
    assert "--attach and --site go together" in capsys.readouterr().err
    bad = tmp_path / "p.toml"
    bad.write_text("masses = 1\n")
    assert main(["--mjcf", str(out), "--params", str(bad)]) == 2
    assert "unknown parameter 'masses'" in capsys.readouterr().err
    assert main(["--mjcf", str(out), "--attach", ROBOT, "--site", "tail_mount", "--prefix", ""]) == 2
    assert "non-empty prefix" in capsys.readouterr().err
    assert main(["--mjcf", str(tmp_path / "missing" / "tail.xml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert sorted(os.listdir(tmp_path)) == ["p.toml"]


def test_readme_mjcf_attach_recipe(tmp_path, tail, monkeypatch):
    """The README's recipe: the robot file includes the exported tail as a model asset and
    attaches its base body in a frame at the mount; with --no-option MuJoCo notes no
    conflict (it would write MUJOCO_LOG.TXT into the working directory)."""
    monkeypatch.chdir(tmp_path)
    assert main(["--mjcf", str(tmp_path / "tail.xml"), "--no-option"]) == 0
    (tmp_path / "robot.xml").write_text("""
<mujoco>
  <asset><model name="usrt_tail" file="tail.xml"/></asset>
  <worldbody>
    <body name="torso" pos="0 0 0.4">
      <freejoint/>
      <geom type="box" size="0.3 0.1 0.05"/>
      <frame pos="-0.3 0 0" xyaxes="0 0 1 0 1 0">
        <attach model="usrt_tail" body="tail_base" prefix="rear_"/>
      </frame>
    </body>
  </worldbody>
</mujoco>""")
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "robot.xml"))
    data = mujoco.MjData(model)
    coords = TailCoordinates(model, 6, "rear_tail_")
    q = np.radians(np.linspace(-20, 20, 12))
    sites, local = tail_sites_in_base_frame(model, data, coords, q)
    expected = engine_sites(tail, q, "rear_tail_")
    assert max(np.abs(local[i] - expected[s]).max() for i, s in enumerate(sites)) < 1e-12
    assert model.nu == 6 and model.ntendon == 12
    assert model.opt.gravity[2] == -9.81 and not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_usrt_run_export_mjcf_keyframes_hold_the_solved_shapes(tmp_path, tail):
    out = tmp_path / "sweep"
    argv = ["--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--out", str(out), "--snapshots", "0,0.25,0.5",
            "--export-mjcf", "--quiet"]
    assert usrt_run(argv) == 0
    model = mujoco.MjModel.from_xml_path(str(out / "tail.xml"))
    assert [model.key(i).name for i in range(model.nkey)] == ["t=0s", "t=0.25s", "t=0.5s"]
    rows = np.genfromtxt(out / "solution.csv", delimiter=",", names=True)
    params = usrt.Parameters()
    data = mujoco.MjData(model)
    coords = TailCoordinates(model, 6)
    full = np.zeros((model.nv, model.nv))
    with passive_callback(model, params):
        for i, instant in enumerate([0.0, 0.25, 0.5]):
            s = int(np.argmin(np.abs(rows["t"] - instant)))
            q = np.array([rows[f"phi{j}"][s] for j in range(1, 7)] + [rows[f"theta{j}"][s] for j in range(1, 7)])
            mujoco.mj_resetDataKeyframe(model, data, i)
            assert np.array_equal(coords.q(data), q) and data.time == rows["t"][s]
            mujoco.mj_forward(model, data)
            mujoco.mj_fullM(model, data, full)
            # the keyframe's controls hold the shape: no acceleration beyond the solver's residual
            assert np.abs(coords.matrix(full) @ data.qacc[coords.dof]).max() < 1e-8


def test_usrt_run_export_mjcf_kinematic_model_holds_every_cable(tmp_path):
    """The kinematic model knows no taut cables: each servo holds its cable's length; two
    snapshot times on one sample give one keyframe."""
    out = tmp_path / "nod"
    argv = ["--trajectory", os.path.join(EXAMPLES, "pitch_nod.csv"), "--out", str(out), "--model", "kinematic",
            "--snapshots", "0,0.0001", "--export-mjcf", "--quiet"]
    assert usrt_run(argv) == 0
    model = mujoco.MjModel.from_xml_path(str(out / "tail.xml"))
    assert model.nkey == 1
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    lengths = [data.ten_length[model.actuator_trnid[a, 0]] for a in range(model.nu)]
    assert np.abs(data.ctrl - lengths).max() < 1e-15
