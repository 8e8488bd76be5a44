"""The project as a user meets it: the README quick start, CI, the extras, lint, the public API.

And the habits of the code that keep it readable: short functions, type-hinted parameters.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement

import tsmc

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "tsmc"


def _quick_start() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start\s+```bash\n(.*?)```", readme, re.S)
    assert block, "README has no Quick start bash block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_readme_quick_start_is_exactly_two_command_lines():
    lines = _quick_start()
    assert len(lines) == 2
    assert "install ." in lines[0]
    assert 'install ".[all,test]"' in lines[1] and "pytest" in lines[1]


def test_ci_runs_the_readme_test_command():
    assert _quick_start()[1] in (ROOT / ".ci" / "run").read_text()


def test_ci_runs_the_suite_again_in_a_fresh_venv_with_the_test_tools_only():
    """After the README's run with every extra: a new venv, `.[test]` alone, the same pytest."""
    ci = (ROOT / ".ci" / "run").read_text()
    full = ci.find(_quick_start()[1])
    minimal = ci.find('python -m pip install ".[test]" && python -m pytest', full + 1)
    assert 0 <= full < minimal, "no run with `.[test]` alone after the README's"
    assert re.search(r"python3 -m venv ", ci[full:minimal])
    assert re.search(r"^source .*/bin/activate", ci[full:minimal], re.M)


# --- the extras ----------------------------------------------------------------------------------

# The modules each optional extra brings (dask[distributed]: dask and distributed).
EXTRA_MODULES = {
    "fast": {"numba"},
    "mujoco": {"mujoco"},
    "sweep": {"dask", "distributed", "pandas", "pyarrow"},
    "tune": {"optuna", "dask", "distributed", "pandas", "pyarrow"},
}
TEST_TOOLS = {"pytest", "pytest-xdist", "hypothesis", "sympy", "ruff"}


def _extras() -> dict[str, list[Requirement]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    return {name: [Requirement(r) for r in requirements] for name, requirements in extras.items()}


def _modules(requirements: list[Requirement]) -> set[str]:
    """What the requirements install, by import name (an extra of dask is a module here)."""
    extras = _extras()
    found: set[str] = set()
    for requirement in requirements:
        if requirement.name == "pin-tsmc":  # a self-reference: pin-tsmc[fast,mujoco]
            found |= {m for extra in requirement.extras for m in _modules(extras[extra])}
        else:
            found |= {requirement.name.replace("-", "_"), *requirement.extras}
    return found


def test_each_optional_extra_brings_the_modules_its_tests_skip_without():
    extras = _extras()
    assert set(extras) - {"all", "test"} == set(EXTRA_MODULES)
    for extra, modules in EXTRA_MODULES.items():
        assert _modules(extras[extra]) == modules, extra


def test_the_test_extra_is_the_test_tools_only_and_all_is_every_optional_extra():
    """So that `.[test]` alone runs the suite with the extras' tests skipped (CI's second run)."""
    extras = _extras()
    assert {r.name for r in extras["test"]} == TEST_TOOLS
    assert _modules(extras["all"]) == set().union(*EXTRA_MODULES.values())


def test_every_subpackage_of_tsmc_is_listed_for_the_wheel():
    """The wheel holds the packages pyproject.toml lists: a folder missing there is not installed.

    The suite, run from the checkout, imports tsmc from there and would not notice.
    """
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    found = {".".join(init.parent.relative_to(ROOT).parts) for init in PACKAGE.rglob("__init__.py")}
    assert found - listed == set()


def test_no_test_module_imports_an_optional_extra_unguarded():
    """A module-level `import pandas` fails the whole file's collection without the extra.

    Guard it with `pytest.importorskip("pandas")` (for the module or in the test) or a
    `pytest.mark.skipif(importlib.util.find_spec("pandas") is None, ...)`.
    """
    optional = set().union(*EXTRA_MODULES.values())
    offenders = []
    for path in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            offenders += [f"{path.name}:{node.lineno}: {n}" for n in names if _root(n) in optional]
    if offenders:
        pytest.fail("unguarded imports of an optional extra:\n" + "\n".join(offenders))


def _root(module: str) -> str:
    return module.split(".", 1)[0]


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


# --- the habits of the code: short functions, type-hinted parameters ----------------------------

MAX_FUNCTION_LINES = 100
MIN_HINTED_PARAMETERS = 0.90
_FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef)


def _sources() -> list[tuple[str, ast.Module]]:
    return [
        (str(path.relative_to(ROOT)), ast.parse(path.read_text()))
        for path in sorted(PACKAGE.rglob("*.py"))
    ]


def test_no_function_in_the_package_is_longer_than_100_lines():
    """From its `def` line to the end of its body (docstring included, decorators not).

    Every function and method of tsmc/ and its subpackages; a nested function counts on its
    own and inside the function that holds it.
    """
    offenders = []
    for path, tree in _sources():
        for node in ast.walk(tree):
            if isinstance(node, _FUNCTIONS):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    offenders.append((lines, f"{path}:{node.lineno} {node.name}: {lines} lines"))
    if offenders:
        report = "\n".join(text for _, text in sorted(offenders, reverse=True))
        pytest.fail(f"longer than {MAX_FUNCTION_LINES} lines:\n{report}", pytrace=False)


def _parameters(function: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> list[ast.arg]:
    """Every parameter, *args and **kwargs included, less a method's `self` or `cls`."""
    args = function.args
    positional = [*args.posonlyargs, *args.args]
    static = any(
        isinstance(d, ast.Name) and d.id == "staticmethod" for d in function.decorator_list
    )
    if method and not static and positional and positional[0].arg in {"self", "cls", "mcs"}:
        positional = positional[1:]
    starred = [arg for arg in (args.vararg, args.kwarg) if arg is not None]
    return [*positional, *args.kwonlyargs, *starred]


def _hinted(node: ast.AST, method: bool = False) -> tuple[int, int]:
    """(hinted, all) parameters of the functions in `node`, not those nested in a function."""
    hinted = total = 0
    for child in ast.iter_child_nodes(node):
        if isinstance(child, _FUNCTIONS):
            parameters = _parameters(child, method)
            hinted += sum(p.annotation is not None for p in parameters)
            total += len(parameters)
        elif isinstance(child, ast.ClassDef):
            counts = _hinted(child, method=True)
            hinted, total = hinted + counts[0], total + counts[1]
        else:  # if/try blocks at module or class level
            counts = _hinted(child, method)
            hinted, total = hinted + counts[0], total + counts[1]
    return hinted, total


def test_type_hints_cover_at_least_90_percent_of_the_parameters():
    """Of the functions and methods of tsmc/ and its subpackages, at module or class level.

    Counted: every parameter, positional-only, keyword-only, *args and **kwargs included; not
    `self` or `cls` (the first parameter of a method that is not a staticmethod). Not counted:
    the functions nested in a function (closures and local helpers, whose parameters the
    enclosing function's hints and body already tell) and lambdas. The failure lists the least
    hinted modules.
    """
    per_module = {path: _hinted(tree) for path, tree in _sources()}
    hinted = sum(h for h, _ in per_module.values())
    total = sum(n for _, n in per_module.values())
    least = sorted((h / n, path, h, n) for path, (h, n) in per_module.items() if n and h < n)
    report = "\n".join(f"{path}: {h} of {n} ({share:.0%})" for share, path, h, n in least[:10])
    if hinted < MIN_HINTED_PARAMETERS * total:
        share = f"{hinted} of {total} parameters hinted ({hinted / total:.1%})"
        pytest.fail(f"{share}, under {MIN_HINTED_PARAMETERS:.0%}; least hinted:\n{report}")


def test_the_suite_runs_on_every_core_by_default():
    """Issue 22: the suite took 16 min on 2 busy cores, over the 15-minute budget.

    Measured side by side on 2 cores: 8 min 7 s in one process, 4 min 53 s with one test
    process per core (pytest-xdist). The README's command gets it with no option.
    """
    options = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]
    assert "-n auto" in options["ini_options"]["addopts"]
    assert "pytest-xdist" in {r.name for r in _extras()["test"]}
