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

import tsmc.step

ROOT = Path(__file__).resolve().parents[1]

# Imported only by the function that needs them: yourdfpy (and trimesh, scipy, networkx, lxml
# behind it) by the reference URDF generators, matplotlib by tsmc.plots, meshcat by the
# snapshot, numba by the compiled backend, tqdm by the CLI's progress bar, example-robot-data
# by load_robot of one of its robots, pandas, pyarrow and dask (cloudpickle) by tsmc.sweep;
# sympy and hypothesis are test-only.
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
