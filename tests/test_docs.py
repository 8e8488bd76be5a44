"""The scripts that generate docs/ run (quick, into a scratch directory), so they cannot rot."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def generate(script: str, out: Path) -> str:
    done = subprocess.run(
        [sys.executable, str(DOCS / script), "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.slow
def test_reproduce_script_writes_the_report_and_its_figures(tmp_path):
    generate("reproduce.py", tmp_path)
    report = (tmp_path / "reproduction.md").read_text()
    assert "| `theorem2` | tracking |" in report
    assert (tmp_path / "figures" / "paper-3dof_theorem2_tracking.png").stat().st_size > 10_000


@pytest.mark.slow
def test_discretization_script_writes_the_report_and_its_figures(tmp_path):
    generate("discretization.py", tmp_path)
    report = (tmp_path / "discretization.md").read_text()
    assert "| `theorem2` | implicit + TDE |" in report
    assert "encoders: barrier, implicit + TDE, τ = 5 ms, ε = 0.02" in report
    for name in ("accuracy_smoothness", "theorem2_torque", "tau"):
        assert (tmp_path / "figures" / f"discretization_{name}.png").stat().st_size > 10_000


@pytest.mark.slow
def test_hardware_script_writes_the_report(tmp_path):
    generate("hardware.py", tmp_path)
    report = (tmp_path / "hardware.md").read_text()
    assert "## One period of computation delay" in report
    assert "| implicit + TDE, delay=1, 1000 Hz |" in report
    assert "| explicit theorem2, told nothing |" in report
    assert "**panda-hardware**, max\\|e\\| [rad] / HF:" in report


@pytest.mark.slow
def test_sensing_script_writes_the_report_and_its_figures(tmp_path):
    generate("sensing.py", tmp_path)
    report = (tmp_path / "sensing.md").read_text()
    assert "## Every estimator on every sensor (1 kHz)" in report
    assert "| ESO-4, ω = 130 (default) |" in report
    assert "| implicit + ESO, order 4 (default) | `q, None` |" in report
    for law in ("barrier", "theorem2"):
        assert (tmp_path / "figures" / f"sensing_front_{law}.png").stat().st_size > 10_000


@pytest.mark.slow
def test_task_space_script_writes_the_report(tmp_path):
    generate("task_space.py", tmp_path)
    report = (tmp_path / "task_space.md").read_text()
    assert "## Near a singularity: the circle moved to the edge of the workspace" in report
    assert "| `theorem2` | " in report and "| 0.5 (default) | 0 |" in report
    assert "panda-cartesian, 1 kHz, `theorem2` implicit + TDE" in report


def test_models_script_writes_the_report(tmp_path):
    pytest.importorskip("mujoco")
    generate("models.py", tmp_path)
    report = (tmp_path / "models.md").read_text()
    assert "## The model–plant check, and how to read it" in report
    assert "in order, that is {'panda_joint1': 'joint1'," in report
    assert "| `theorem2` | " in report and "| dangers: joint7 damping | yes |" in report
    assert "**no**" not in report  # every target met, even on the quick runs


def test_robustness_script_writes_the_report_and_its_figures(tmp_path):
    # The script runs its studies through tsmc.sweep: the sweep extra (runs.parquet needs pyarrow).
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    generate("robustness.py", tmp_path)
    report = (tmp_path / "robustness.md").read_text()
    assert "## Which law holds up" in report
    assert "| `barrier` | implicit + TDE | 1000 |" in report
    for law in ("theorem2", "computed_torque", "super_twisting"):
        assert f"| `{law}` | 4 |" in report  # 2 rates x 2 draws, quick
    for name in ("scatter", "max_error", "hf"):
        assert (tmp_path / "figures" / f"robustness_{name}.png").stat().st_size > 10_000


# --- every test the docs name exists, by file and name -----------------------------------------

TESTS = Path(__file__).resolve().parent
# The documents whose claims name their tests: the hand-written pages, and the generators of
# the generated ones (their prose lives in the scripts).
NAMING = (
    "errata.md",
    "guarantees.md",
    "reference_robots.md",
    "reproduce.py",
    "discretization.py",
    "robustness.py",
    "hardware.py",
)
REFERENCE = re.compile(r"tests/(test_\w+\.py)::(test_\w+)")


def defined_tests(path: Path) -> set[str]:
    """The names of the test functions a test module defines (at any depth)."""
    tree = ast.parse(path.read_text())
    return {
        node.name
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef) and node.name.startswith("test_")
    }


def test_every_test_the_docs_name_exists_in_the_file_they_name():
    named = 0
    for document in NAMING:
        for module, name in REFERENCE.findall((DOCS / document).read_text()):
            assert (TESTS / module).exists(), f"{document}: no tests/{module}"
            assert name in defined_tests(TESTS / module), f"{document}: {module}::{name}"
            named += 1
    assert named > 80


def test_the_docs_name_each_test_with_its_file():
    """A bare `test_name` cannot be checked (or found): every one carries tests/file.py::."""
    for document in NAMING:
        text = (DOCS / document).read_text()
        bare = re.findall(r"(?<![\w/:])(test_\w+)(?!\w|\.py)", text)
        assert not bare, f"{document}: {sorted(set(bare))}"


def test_every_erratum_and_guarantee_names_its_test_or_says_why_it_has_none():
    """Each E-entry of errata.md, and each paragraph of guarantees.md's guaranteed part."""
    errata = (DOCS / "errata.md").read_text()
    entries = re.split(r"^### (?=E\d+\.)", errata, flags=re.M)[1:]
    assert len(entries) >= 13
    for entry in entries:
        title = entry.splitlines()[0]
        for item in re.split(r"^\* ", entry, flags=re.M)[1:] or [entry]:
            words = " ".join(item.split())
            assert REFERENCE.search(item) or "nothing to compute" in words, (title, item[:80])
    guarantees = (DOCS / "guarantees.md").read_text()
    promised = guarantees.split("## Guaranteed")[1].split("## Not guaranteed")[0]
    paragraphs = [p for p in promised.split("\n\n") if p.startswith("**")]
    assert len(paragraphs) >= 9
    for paragraph in paragraphs:
        assert REFERENCE.search(paragraph), paragraph[:80]


def test_tuning_script_writes_the_report(tmp_path):
    pytest.importorskip("optuna")
    pytest.importorskip("pyarrow")
    generate("tuning.py", tmp_path)
    report = (tmp_path / "tuning.md").read_text()
    assert "## Example 1: what tuning finds for `theorem2`" in report
    assert "| `theorem2` | " in report and "held out: tuned" in report
    assert "200 trials × 8 draws of 4 s of paper-3dof on 2 workers < 20 min" in report
    assert (tmp_path / "figures" / "tuning_paper-explicit.png").stat().st_size > 10_000
