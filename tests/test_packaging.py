"""The project as a user meets it: the README quick start, CI, lint, the public API."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tsmc

ROOT = Path(__file__).resolve().parents[1]


def _quick_start() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start\s+```bash\n(.*?)```", readme, re.S)
    assert block, "README has no Quick start bash block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_readme_quick_start_is_exactly_two_command_lines():
    lines = _quick_start()
    assert len(lines) == 2
    assert "install ." in lines[0]
    assert 'install ".[test]"' in lines[1] and "pytest" in lines[1]


def test_ci_runs_the_readme_test_command():
    assert _quick_start()[1] in (ROOT / ".ci" / "run").read_text()


@pytest.mark.slow
def test_readme_main_job_runs_every_law_on_example_1(tmp_path):
    """The quick start's first line, after its install: the default `tsmc run`, in full."""
    command = _quick_start()[0].split("&&", 1)[1].split()
    assert command[:3] == ["python", "-m", "tsmc"]
    out = subprocess.run(
        [sys.executable, *command[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    metrics = json.loads((tmp_path / "tsmc-out" / "metrics.json").read_text())
    assert metrics["scenario"] == "paper-3dof"
    assert list(metrics["laws"]) == list(tsmc.LAWS)
    for law in tsmc.PAPER_LAWS:
        assert metrics["laws"][law]["status"] == "ok"
        assert max(metrics["laws"][law]["max_error"]) < 0.03, law
    assert (tmp_path / "tsmc-out" / "snapshot.html").stat().st_size > 100_000
    for law in tsmc.LAWS:
        assert law in out.stdout


def test_code_is_ruff_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is part of the test extras: pip install '.[test]'")
    out = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_public_api_is_exported_with_version():
    assert re.fullmatch(r"\d+\.\d+\.\d+(\.dev\d+)?", tsmc.__version__)
    for name in tsmc.__all__:
        assert hasattr(tsmc, name), name
