"""The control step run compiled (backend="numba") and uncompiled ("python"), and its selection.

Both backends run the one source of tsmc.step; the rest of the suite checks the torques against
independent derivations (tests/closed_forms.py, the by-hand laws of test_laws.py,
test_controller.py and test_barrier.py). Here the two are fed the same inputs, step by step,
and must give the same torques and the same state (D̂, the barrier latch and switch times,
guard events, the super-twisting integral): numba compiles the source under its own typing and
float semantics, which must not change a result. Then: how a backend is chosen, laws of one's
own (which run uncompiled), copies, and rejected steps.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tsmc
from tsmc import InvalidInputError, TSMCController
from tsmc.control import step as step_module

pytestmark = pytest.mark.skipif(not step_module.available(), reason="numba not installed")

RTOL, ATOL = 1e-12, 1e-9  # torques of up to ~1e4 N m (in practice the two agree to the bit)


def pair(robot, law, **options):
    """The same controller on each backend."""
    return tuple(TSMCController(robot, law, backend=b, **options) for b in ("python", "numba"))


def assert_same_state(a: TSMCController, b: TSMCController) -> None:
    sa, sb = a.state, b.state
    assert sa.steps == sb.steps and sa.t == sb.t
    for name in ("s", "e", "v", "dhat", "dhat_adaptive", "z", "switch_time", "disturbance"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-12, err_msg=name)
    for name in ("switched", "guard_events", "saturated", "rate_limited"):
        x, y = getattr(sa, name), getattr(sb, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(y, x, err_msg=name)


def replay(a: TSMCController, b: TSMCController, rows, dt: float) -> int:
    """Feed both controllers the same (q, dq, qd, dqd, ddqd) rows; compare every output.

    Returns the number of steps at which an output was saturated.
    """
    saturated = 0
    for q, dq, qd, dqd, ddqd in rows:
        ua = a.compute(q, dq, qd, dqd, ddqd, dt=dt)
        ub = b.compute(q, dq, qd, dqd, ddqd, dt=dt)
        np.testing.assert_allclose(ub, ua, rtol=RTOL, atol=ATOL)
        np.testing.assert_array_equal(b.state.saturated, a.state.saturated)
        np.testing.assert_array_equal(b.state.rate_limited, a.state.rate_limited)
        saturated += bool(a.state.saturated.any())
    assert_same_state(a, b)
    return saturated


def rows_of(result: tsmc.SimulationResult):
    return zip(result.q, result.dq, result.qd, result.dqd, result.ddqd, strict=True)


@pytest.fixture(scope="module")
def paper_runs():
    """Two seconds of every law on the paper's Example 1 (friction, gravity unknown)."""
    sc = tsmc.scenario("paper-3dof")
    runs = {}
    for law in tsmc.LAWS:
        python_controller = TSMCController(
            sc.robot, law, known=sc.known, backend="python", **sc.gains_for(law)
        )
        runs[law] = tsmc.simulate(sc, law, duration=2.0, controller=python_controller)
    return sc, runs


@pytest.mark.parametrize("law", tsmc.LAWS)
def test_backends_agree_step_by_step_along_a_closed_loop_run_of_example1(law, paper_runs):
    sc, runs = paper_runs
    a, b = pair(sc.robot, law, known=sc.known, **sc.gains_for(law))
    replay(a, b, rows_of(runs[law]), dt=1.0 / sc.control_rate)
    if law.startswith("barrier"):
        assert a.state.switched.all()  # the run exercised both phases


@pytest.mark.parametrize("law", ["theorem2", "barrier", "barrier_tsmc", "super_twisting"])
def test_backends_agree_through_latch_guard_events_and_saturation(law):
    # Errors shrink geometrically (every joint latches at its own sample), then jump out of
    # the barrier every 40 samples (guard events); large reference accelerations hit the
    # 2000 N m effort limits. On the 3-DOF arm, with friction.
    robot = tsmc.load_robot("mobayen2021_3dof")
    gains = {"eps": 0.05} if law.startswith("barrier") else {}
    a, b = pair(robot, law, saturate=True, coulomb_from="reference", **gains)
    rng = np.random.default_rng(3)
    rows = []
    for k in range(400):
        scale = 0.5 * 0.97**k * (1 + 40 * (k % 40 == 39)) * np.array([1.0, 3.0, 9.0])
        q = rng.uniform(-1, 1, 3)
        qd = q - scale * rng.uniform(-1, 1, 3)
        dq = rng.uniform(-2, 2, 3)
        ddqd = rng.uniform(-5, 5, 3) * (1 + 200 * (k % 25 == 0))
        rows.append((q, dq, qd, dq - scale * rng.uniform(-1, 1, 3), ddqd))
    saturated = replay(a, b, rows, dt=1e-3)
    if law.startswith("barrier"):
        assert a.state.switched.all() and a.state.guard_events.sum() > 0
    assert saturated > 0


@pytest.mark.parametrize("robot", ["kinova", "panda", "ur5"])
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_backends_agree_on_example_robot_data_arms_including_continuous_joints(robot, law):
    r = tsmc.load_robot(robot)
    a, b = pair(r, law)
    rng = np.random.default_rng(0)
    rows = [
        (
            r.random_configuration(rng),
            rng.uniform(-1, 1, r.nv),
            r.random_configuration(rng),
            rng.uniform(-1, 1, r.nv),
            rng.uniform(-1, 1, r.nv),
        )
        for _ in range(50)
    ]
    replay(a, b, rows, dt=1e-3)


@pytest.mark.parametrize(
    "options",
    [
        {"printed_lambda": True},
        {"known": {"coriolis"}},
        {"known": {"gravity", "friction"}},
        {"coulomb_from": "reference"},
        {"delay": 2, "discretization": "implicit", "estimator": "tde"},
        {"delay": 1, "saturate": True, "effort_limit": 50.0, "rate_limit": 2e4},
        {
            "delay": 1,
            "saturate": True,
            "effort_limit": 50.0,
            "rate_limit": 2e4,
            "discretization": "implicit",
            "estimator": "tde",
        },
    ],
    ids=[
        "printed_lambda",
        "coriolis-only",
        "no-coriolis",
        "coulomb-from-reference",
        "delay-2-implicit-tde",
        "delay-1-limits",
        "delay-1-limits-implicit-tde",
    ],
)
@pytest.mark.parametrize("law", ["theorem2", "theorem2_printed", "barrier", "smc"])
def test_backends_agree_under_every_controller_option(law, options):
    robot = tsmc.load_robot("mobayen2021_3dof")
    a, b = pair(robot, law, **options)
    rng = np.random.default_rng(7)
    rows = [tuple(rng.uniform(-1, 1, 3) for _ in range(5)) for _ in range(100)]
    replay(a, b, rows, dt=2e-3)


@settings(max_examples=60, deadline=None)
@given(
    law=st.sampled_from(tsmc.LAWS),
    lam=st.floats(0.1, 50),
    scale=st.floats(1e-6, 10),
    seed=st.integers(0, 2**32 - 1),
)
def test_backends_agree_for_random_gains_and_states(law, lam, scale, seed):
    robot = tsmc.load_robot("mobayen2021_3dof")
    gains = {} if law == "computed_torque" else {"lam": lam}
    a, b = pair(robot, law, **gains)
    rng = np.random.default_rng(seed)
    rows = [tuple(scale * rng.standard_normal(3) for _ in range(5)) for _ in range(5)]
    replay(a, b, rows, dt=1e-3)


def test_readonly_and_strided_inputs_give_the_uncompiled_torque():
    a, b = pair("panda", "theorem2")
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (5, 18))
    strided = [row[::2] for row in x]  # views with a stride of two
    readonly = [row.copy() for row in strided]
    for row in readonly:
        row.flags.writeable = False
    np.testing.assert_allclose(b.compute(*strided), a.compute(*strided), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(b.compute(*readonly), a.compute(*readonly), rtol=RTOL, atol=ATOL)
    assert_same_state(a, b)


@pytest.mark.skipif(not step_module.available(), reason="numba is not installed")
def test_the_compiled_step_takes_read_only_inputs_as_they_are():
    """Read-only arrays go to the compiled step as they are (issue 11).

    Regression: read-only arrays (np.frombuffer, a ROS message, a JAX array) did not match the
    compiled signature; numba's TypeError before the copy cost ~250 µs, compute() ~100 times
    its usual cost. The signature takes them read-only: no TypeError.
    """
    controller = TSMCController("panda", "theorem2", backend="numba")
    S = controller._step
    rows = [np.random.default_rng(i).uniform(-1, 1, 9) for i in range(5)]
    for row in rows:
        row.flags.writeable = False
    kernel = step_module.specialise(S.spec.kernels, "numba")[0]
    status = kernel(*rows, S.P, S.G, S.B, S.mode, 1e-3, -1, 0.0)  # a TypeError before
    assert not status & step_module.NON_FINITE
    strided = [np.repeat(row, 2)[::2] for row in rows]
    assert kernel(*strided, S.P, S.G, S.B, S.mode, 1e-3, -1, 0.0) == status


@pytest.mark.parametrize("backend", ["python", "numba"])
@pytest.mark.parametrize("argument", ["q", "dq", "qd", "dqd", "ddqd"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_each_backend_names_the_non_finite_argument_and_advances_nothing(argument, bad, backend):
    controller = TSMCController("mobayen2021_3dof", "barrier", backend=backend)
    inputs = dict.fromkeys(["q", "dq", "qd", "dqd", "ddqd"], np.full(3, 0.1))
    controller.compute(**inputs)
    before = controller.state
    inputs[argument] = np.array([0.1, bad, 0.1])
    with pytest.raises(InvalidInputError, match=rf"^{argument}: contains NaN or inf at index 1"):
        controller.compute(**inputs)
    after = controller.state
    assert after.steps == before.steps
    np.testing.assert_array_equal(after.dhat, before.dhat)


PENDULUM = {"actuated": ["arm_joint"], "outputs": ["pendulum_joint"]}


def test_auto_backend_is_numba_when_installed_fully_actuated_or_not():
    assert TSMCController("panda", "theorem2").backend == "numba"
    assert TSMCController("mobayen2021_pendulum", "theorem2", **PENDULUM).backend == "numba"


@pytest.mark.parametrize("law", tsmc.LAWS)
def test_backends_agree_on_the_underactuated_pendulum(law):
    a, b = pair("mobayen2021_pendulum", law, **PENDULUM)
    rng = np.random.default_rng(2)
    rows = [tuple(0.3 * rng.standard_normal(2) for _ in range(5)) for _ in range(60)]
    replay(a, b, rows, dt=1e-3)


def test_numpy_is_accepted_as_the_former_name_of_the_python_backend():
    assert TSMCController("panda", "theorem2", backend="numpy").backend == "python"


def test_unknown_backend_is_refused_with_the_choices():
    with pytest.raises(InvalidInputError, match=r"^backend: expected one of \['auto', 'python'"):
        TSMCController("panda", backend="cuda")


def test_without_numba_auto_falls_back_to_python_and_numba_says_how_to_install(monkeypatch):
    monkeypatch.setattr(step_module, "available", lambda: False)
    assert TSMCController("panda", "theorem2").backend == "python"
    with pytest.raises(InvalidInputError, match=r"pip install 'pin-tsmc\[fast\]'"):
        TSMCController("panda", "theorem2", backend="numba")


def test_a_numba_that_cannot_compile_falls_back_to_python_with_a_warning(monkeypatch):
    def broken(kernels, backend):
        raise RuntimeError("LLVM says no")

    monkeypatch.setattr(step_module, "specialise", broken)
    with pytest.warns(tsmc.TsmcWarning, match=r"runs uncompiled.*numba cannot compile the kernels "
                      r"of PowerRate and AdaptiveGain: LLVM says no"):  # fmt: skip
        assert TSMCController("panda", "theorem2").backend == "python"
    with pytest.raises(InvalidInputError, match=r"^backend: .*numba cannot compile.*LLVM says no"):
        TSMCController("panda", "theorem2", backend="numba")


@pytest.mark.parametrize("law", ["barrier", "super_twisting", "theorem2"])
def test_reset_on_the_compiled_path_gives_the_steps_of_a_new_controller(law):
    rng = np.random.default_rng(5)
    rows = [tuple(0.01 * rng.standard_normal(3) for _ in range(5)) for _ in range(30)]
    used = TSMCController("mobayen2021_3dof", law, backend="numba")
    for row in rows:
        used.compute(*row)
    used.reset()
    fresh = TSMCController("mobayen2021_3dof", law, backend="numba")
    for row in rows:
        np.testing.assert_array_equal(used.compute(*row), fresh.compute(*row))
    assert_same_state(used, fresh)
    if law == "barrier":
        assert fresh.state.switched.any()  # the rows reached the barrier phase


class Cubic(tsmc.ReachingTerm):
    """A reaching term of one's own: ρ(s) = c s³."""

    def __init__(self, c):
        self.c = c

    def value(self, s, i):
        return self.c * s**3


def test_a_law_with_a_reaching_term_of_ones_own_runs_uncompiled_under_auto():
    law = tsmc.SlidingModeLaw(lam=2.0, reaching=Cubic(0.5), name="cubic")
    with pytest.warns(tsmc.TsmcWarning, match=r"runs uncompiled.*Cubic is given by its method "
                      r"value\(s, i\), which numba cannot compile"):  # fmt: skip
        controller = TSMCController("mobayen2021_3dof", law)
    assert controller.backend == "python" and controller.law_name == "cubic"
    e = np.array([0.1, -0.2, 0.3])
    controller.compute(np.zeros(3), np.zeros(3), -e)
    np.testing.assert_allclose(controller.state.v, -0.5 * (2.0 * e) ** 3)  # v = −ρ(λe), ė = 0
    with pytest.raises(InvalidInputError, match=r"^backend: the step cannot run compiled: Cubic"):
        TSMCController("mobayen2021_3dof", law, backend="numba")


@pytest.mark.parametrize("copy", ["pickle", "deepcopy"])
@pytest.mark.parametrize("backend", ["python", "numba"])
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_a_copied_controller_continues_exactly_as_the_original(law, backend, copy):
    import copy as copy_module
    import pickle

    rng = np.random.default_rng(11)
    rows = [tuple(0.05 * rng.standard_normal(3) for _ in range(5)) for _ in range(60)]
    original = TSMCController("mobayen2021_3dof", law, backend=backend)
    for row in rows[:30]:
        original.compute(*row)
    if copy == "pickle":
        twin = pickle.loads(pickle.dumps(original))
    else:
        twin = copy_module.deepcopy(original)
    assert twin.backend == backend
    for row in rows[30:]:
        np.testing.assert_array_equal(twin.compute(*row), original.compute(*row))
        assert_same_state(twin, original)
    reference = TSMCController("mobayen2021_3dof", law, backend="python")
    for row in rows:
        reference.compute(*row)
    np.testing.assert_allclose(twin.state.v, reference.state.v, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("copy", ["pickle", "deepcopy"])
def test_a_copied_underactuated_controller_continues_exactly_as_the_original(copy):
    import copy as copy_module
    import pickle

    options = {"actuated": ["arm_joint"], "outputs": ["pendulum_joint"]}
    original = TSMCController("mobayen2021_pendulum", "theorem2", **options)
    assert original.backend == "numba"
    q, dq, qd = np.array([0.1, 0.2]), np.array([0.0, 0.1]), np.zeros(2)
    for _ in range(10):
        original.compute(q, dq, qd)
    twin = (
        pickle.loads(pickle.dumps(original)) if copy == "pickle" else copy_module.deepcopy(original)
    )
    for k in range(10):
        x = q * (1 + 0.1 * k)
        np.testing.assert_array_equal(twin.compute(x, dq, qd), original.compute(x, dq, qd))
    assert_same_state(twin, original)


@pytest.mark.parametrize("law", ["smc", "theorem1", "barrier", "theorem2"])
def test_a_rejected_step_leaves_the_same_scratch_values_on_both_backends(law):
    a, b = pair("mobayen2021_3dof", law)
    z = np.zeros(3)
    for c in (a, b):
        with pytest.raises(InvalidInputError, match=r"^q: contains NaN"):
            c.compute(np.array([np.nan, 0.1, 0.2]), z, z)
    np.testing.assert_array_equal(b.state.v, a.state.v)  # NaN where sgn(s) is NaN
    np.testing.assert_array_equal(b.state.s, a.state.s)
    assert a.state.steps == b.state.steps == 0


@pytest.mark.parametrize("estimator", [None, "tde"])
@pytest.mark.parametrize("discretization", ["explicit", "implicit"])
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_backends_agree_for_every_discretization_and_estimator(law, discretization, estimator):
    options = dict(discretization=discretization, estimator=estimator)
    if estimator:
        options["tde_tau"] = 0.003
    gains = {"eps": 0.05} if law.startswith("barrier") else {}
    a, b = pair("mobayen2021_3dof", law, **options, **gains)
    rng = np.random.default_rng(9)
    rows = []
    for k in range(300):
        scale = 0.5 * 0.98**k * np.array([1.0, 3.0, 9.0])
        q = rng.uniform(-1, 1, 3)
        rows.append(
            (
                q,
                rng.uniform(-1, 1, 3),
                q - scale * rng.uniform(-1, 1, 3),
                *rng.uniform(-1, 1, (2, 3)),
            )
        )
    replay(a, b, rows, dt=1e-3)
    u, w = pair("mobayen2021_pendulum", law, **PENDULUM, **options)
    replay(u, w, [tuple(0.3 * rng.standard_normal(2) for _ in range(5)) for _ in range(60)], 2e-3)


def test_a_compiled_controller_pickled_here_runs_in_a_fresh_process(tmp_path):
    """Regression: unpickled in another process, its step found no compiled functions."""
    import pickle
    import subprocess
    import sys

    ctrl = TSMCController("mobayen2021_3dof", "barrier", backend="numba")
    q = np.array([0.1, -0.2, 0.3])
    ctrl.compute(q, np.zeros(3), np.zeros(3))
    expected = ctrl.compute(q, np.ones(3), np.zeros(3)).tolist()
    ctrl.reset()
    ctrl.compute(q, np.zeros(3), np.zeros(3))
    path = tmp_path / "controller.pkl"
    path.write_bytes(pickle.dumps(ctrl))
    code = (
        "import pickle, sys, numpy as np; c = pickle.loads(open(sys.argv[1], 'rb').read()); "
        "print(c.backend, c.compute(np.array([0.1, -0.2, 0.3]), np.ones(3), np.zeros(3)).tolist())"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"numba {expected}"
