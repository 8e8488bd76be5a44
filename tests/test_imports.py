"""What ``import tsmc`` loads: only Pinocchio and numpy, the heavy optional parts on first use.

Every check runs in a fresh interpreter (this one has imported everything long ago) and looks
at ``sys.modules``, never at the clock: benchmarks/imports.py measures the time.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import tsmc
import tsmc.step

ROOT = Path(__file__).resolve().parents[1]

# Imported only by the function that needs them: yourdfpy (and trimesh, scipy, networkx, lxml
# behind it) by the reference URDF generators, matplotlib by tsmc.plots, meshcat by the
# snapshot, numba by the compiled backend, tqdm by the CLI's progress bar, example-robot-data
# by load_robot of one of its robots, pandas, pyarrow and dask (cloudpickle) by tsmc.sweep,
# optuna (sqlalchemy, alembic behind it) by tsmc.tune; sympy and hypothesis are test-only.
HEAVY = [
    "yourdfpy",
    "trimesh",
    "scipy",
    "networkx",
    "lxml",
    "matplotlib",
    "PIL",
    "meshcat",
    "numba",
    "llvmlite",
    "tqdm",
    "example_robot_data",
    "sympy",
    "hypothesis",
    "pandas",
    "pyarrow",
    "dask",
    "distributed",
    "cloudpickle",
    "optuna",
    "sqlalchemy",
    "alembic",
]


def _loaded_after(code: str) -> set[str]:
    """Top-level packages in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    script = textwrap.dedent(code) + textwrap.dedent(
        """
        import json, sys, tsmc
        print(json.dumps({"tsmc": tsmc.__file__, "modules": sorted(sys.modules)}))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, check=True
    )
    report = json.loads(out.stdout.splitlines()[-1])
    assert Path(report["tsmc"]).resolve().is_relative_to(ROOT)  # this checkout's tsmc
    return {name.split(".")[0] for name in report["modules"]}


@pytest.mark.parametrize("module", ["tsmc", "tsmc.cli", "tsmc.reference", "tsmc.snapshot"])
def test_importing_loads_none_of_the_heavy_packages(module):
    loaded = _loaded_after(f"import {module}")
    assert {"pinocchio", "numpy"} <= loaded
    assert sorted(loaded & set(HEAVY)) == []


def test_reference_urdf_generator_imports_yourdfpy_when_called():
    loaded = _loaded_after(
        """
        from tsmc.reference import three_link_arm_urdf
        assert three_link_arm_urdf().startswith('<?xml')
        """
    )
    assert {"yourdfpy", "lxml"} <= loaded


def test_loading_a_robot_by_name_imports_example_robot_data_only_then():
    assert "example_robot_data" not in _loaded_after(
        "import tsmc; tsmc.load_robot('mobayen2021_3dof')"
    )
    assert "example_robot_data" in _loaded_after("import tsmc; tsmc.load_robot('panda')")


def test_plots_import_matplotlib():
    assert "matplotlib" in _loaded_after("import tsmc.plots")


@pytest.mark.skipif(not tsmc.step.available(), reason="numba is not installed")
def test_compiled_backend_imports_numba_when_asked_for():
    loaded = _loaded_after(
        "import tsmc; tsmc.TSMCController('mobayen2021_3dof', 'theorem2', backend='numba')"
    )
    assert "numba" in loaded
    assert "numba" not in _loaded_after(
        "import tsmc; tsmc.TSMCController('mobayen2021_3dof', 'theorem2', backend='python')"
    )


def test_import_benchmark_reports_median_and_quartiles_of_interleaved_runs():
    sys.path.insert(0, str(ROOT))
    from benchmarks import imports

    r, python = imports.import_ratio(repeat=3)
    assert r.q1 <= r.median <= r.q3
    assert all(math.isfinite(x) and x > 0 for x in (r.median, r.a_us, r.b_us, python))


# --- the module paths of 0.1.0.dev0 (tsmc/_moved.py) ---------------------------------------------


def fresh(code: str) -> str:
    """The last line ``code`` prints, run in a fresh interpreter on this checkout's tsmc."""
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return out.stdout.splitlines()[-1]


def test_every_old_module_path_imports_as_the_same_module_at_its_new_path():
    """``import tsmc.plots`` is ``tsmc.views.plots``; the module keeps its own name and spec.

    Regression: the alias once replaced the real module's ``__spec__`` with its own, and the
    module's relative imports then failed in forked study workers.
    """
    script = """
        import importlib, json
        from tsmc._moved import MOVED
        out = {}
        for old, new in MOVED.items():
            if old == "mujoco":
                continue  # needs the mujoco extra (below)
            before = importlib.import_module(f"tsmc.{new}")
            aliased = importlib.import_module(f"tsmc.{old}")
            out[old] = [aliased is before, before.__spec__.name, before.__name__]
        print(json.dumps(out))
    """
    out = json.loads(fresh(script))
    for old, (same, spec, name) in out.items():
        new = f"tsmc.{tsmc._moved.MOVED[old]}"
        assert same and spec == new and name == new, (old, same, spec, name)


def test_old_module_paths_are_attributes_of_tsmc_imported_on_first_use():
    out = json.loads(
        fresh(
            """
            import json, sys, tsmc
            before = "tsmc.views.plots" in sys.modules
            plots, laws = tsmc.plots, tsmc.laws
            print(json.dumps([before, plots.__name__, laws.__name__, hasattr(laws, "REGISTRY")]))
            """
        )
    )
    assert out == [False, "tsmc.views.plots", "tsmc.control.laws", True]
    with pytest.raises(AttributeError, match=r"module 'tsmc' has no attribute 'plotz'"):
        tsmc.plotz  # noqa: B018


def test_every_error_and_gains_dataclass_imports_from_tsmc_though_not_in_all():
    from tsmc import exceptions
    from tsmc.control import laws

    for name in exceptions.__all__:
        assert getattr(tsmc, name) is getattr(exceptions, name), name
    for name in ("Theorem2Gains", "BarrierGains", "SignGains"):
        assert getattr(tsmc, name) is getattr(laws, name)
    assert {"TsmcError", "TsmcWarning", "InvalidInputError"} <= set(tsmc.__all__)
    assert "URDFError" not in tsmc.__all__ and "URDFError" in dir(tsmc)
    assert len(tsmc.__all__) < 46  # what a user reaches for (63 names before; task space: 2;
    # tuning: 2)


def test_the_mujoco_module_keeps_its_old_path():
    pytest.importorskip("mujoco")
    from tsmc.mujoco import attach
    from tsmc.simulation.plants import mujoco

    assert attach is mujoco.attach
