"""The README's Python snippets run as pasted: each ```python block, on its own, in a
fresh namespace and an empty working folder."""

import math
import os
import re

import pytest

from helpers import ROOT

README = os.path.join(ROOT, "README.md")


def python_blocks():
    with open(README, encoding="utf-8") as f:
        text = f.read()
    blocks = []
    for m in re.finditer(r"^```python\n(.*?)^```", text, flags=re.S | re.M):
        line = text.count("\n", 0, m.start()) + 2
        blocks.append(pytest.param(m.group(1), id=f"README.md:{line}"))
    return blocks


def test_the_readme_has_python_snippets():
    assert len(python_blocks()) >= 4


@pytest.mark.parametrize("code", python_blocks())
def test_snippet_runs_as_pasted(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, README, "exec"), {"__name__": "__readme__"})


def test_the_readme_points_at_the_project_s_own_model_document():
    with open(README, encoding="utf-8") as f:
        text = f.read()
    assert "shared/spec" not in text
    assert "docs/model.md" in text and os.path.exists(os.path.join(ROOT, "docs", "model.md"))


def toml_blocks():
    with open(README, encoding="utf-8") as f:
        text = f.read()
    return [pytest.param(m.group(1), id=f"README.md:{text.count(chr(10), 0, m.start()) + 2}")
            for m in re.finditer(r"^```toml\n(.*?)^```", text, flags=re.S | re.M)]


@pytest.mark.parametrize("text", toml_blocks())
def test_module_file_examples_load(text, tmp_path):
    """Every TOML example is a module file usrt-run accepts as it stands, a body file, or a
    design file usrt-sweep does (beside the example trajectories it names)."""
    from usrt.control import ActuationModule

    if text.startswith("model") or "trajectories" in text:
        import shutil

        from usrt.design_sweep import load_design

        for name in re.findall(r'"([^"]+\.csv)"', text):
            shutil.copy(os.path.join(ROOT, "examples", name), tmp_path / name)
        (tmp_path / "design.toml").write_text(text)
        assert load_design(str(tmp_path / "design.toml")).designs()
        return
    if text.startswith("mass"):  # a floating body (usrt-run --body)
        from usrt.body_file import read_body

        (tmp_path / "body.toml").write_text(text)
        body, state = read_body(str(tmp_path / "body.toml"))
        assert body.mass > 0 and state.rpy[0] == pytest.approx(math.radians(45.0))
        return
    path = tmp_path / "module.toml"
    path.write_text(text)
    module = ActuationModule.from_toml(str(path))
    assert len(module.motors) == 6
