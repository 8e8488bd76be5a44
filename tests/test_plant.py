"""The plant's two backends (tsmc.simulation.plants.rk4): one source, compiled or run as numpy.

The physics itself (friction, stiction, springs, disturbance, ZOH, RK4's order, divergence) is
checked against closed forms in test_simulation.py; here, that the compiled plant computes the
same numbers as the uncompiled one on runs that use every plant term, and the plant's own
contract (states are copies, the disturbance cannot move the plant, a failed compilation
falls back).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import tsmc
import tsmc.step
from robots import TOOL_ARM, robot, with_scaled_links
from tsmc.compiling import Once
from tsmc.simulation.plants import base, rk4
from tsmc.simulation.plants.rk4 import RK4Plant

numba = pytest.mark.skipif(not tsmc.step.available(), reason="numba is not installed")
FIELDS = ("q", "dq", "qd", "dqd", "ddqd", "u", "tau", "e", "s", "v", "dhat")


def _push(t, q, dq):
    """A disturbance of time and state: a sinusoid and a viscous drag [N m]."""
    return 0.2 * math.sin(5.0 * t) - 0.1 * dq


def every_term(reference: bool, substeps: int = 2) -> tsmc.Scenario:
    """The 4-link chain (Coulomb friction on every joint) under every plant term.

    Tracking sinusoids under ``theorem2``, its joints stop and stick now and then at the
    reversals; holding its start, they stick most of the time. The torque limits are reached
    in both.
    """
    r = robot("chain4")
    n = r.nv
    sinusoid = tsmc.JointSinusoid(r.model, np.zeros(n), np.full(n, 0.3), np.linspace(1, 2, n))
    return tsmc.Scenario(
        "every-term",
        r,
        reference=sinusoid if reference else None,
        q0=np.full(n, 0.1),
        duration=1.0,
        stiffness=np.linspace(1.0, 2.0, n),
        disturbance=_push,
        torque_limit=True,
        noise_q=1e-4,
        noise_dq=1e-3,
        substeps=substeps,
    )


def _assert_same_run(a: tsmc.SimulationResult, b: tsmc.SimulationResult) -> None:
    assert a.status == b.status and len(a.t) == len(b.t)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-12)


@numba
@pytest.mark.parametrize("substeps", [1, 2])
@pytest.mark.parametrize("reference", [True, False], ids=["tracking", "holding"])
def test_compiled_and_plain_plants_agree_on_a_run_with_every_plant_term(reference, substeps):
    sc = every_term(reference, substeps)
    compiled = tsmc.simulate(sc, "theorem2", backend="numba")
    plain = tsmc.simulate(sc, "theorem2", backend="python")
    assert compiled.ok and compiled.controller_options["backend"] == "numba"
    _assert_same_run(compiled, plain)
    # The run did use what it is meant to test: stuck joints, clipped torques.
    assert np.any(compiled.dq[1:] == 0.0)
    assert np.any(np.isclose(np.abs(compiled.tau), robot("chain4").effort_limit))


@numba
def test_compiled_and_plain_plants_agree_on_a_robot_with_a_continuous_joint():
    r = robot("two_link_continuous")  # j1 revolute with Coulomb friction, j2 continuous
    sc = tsmc.Scenario(
        "wheel",
        r,
        duration=1.0,
        dq0=np.array([0.5, 3.0]),
        disturbance=lambda t, q, dq: 0.1 * np.sin(3.0 * t) - 0.05 * dq,
        torque_limit=True,
        substeps=3,
    )
    _assert_same_run(
        tsmc.simulate(sc, "theorem2", backend="numba"),
        tsmc.simulate(sc, "theorem2", backend="python"),
    )


@numba
def test_compiled_and_plain_plants_agree_step_by_step_from_random_states():
    """RK4 steps of both backends from random states, a third of the velocities at zero."""
    sc = every_term(True)
    r = robot("chain4")
    compiled = RK4Plant(sc, r, np.arange(r.nv), backend="numba")
    plain = RK4Plant(sc, r, np.arange(r.nv), backend="python")
    assert (compiled.backend, plain.backend) == ("numba", "python")
    rng = np.random.default_rng(11)
    for k in range(200):
        q = rng.uniform(-1, 1, r.nv)
        dq = rng.uniform(-1, 1, r.nv) * (rng.uniform(size=r.nv) > 0.3)
        tau = rng.uniform(-150, 150, r.nv)  # beyond the limits, at times
        substeps = 1 + k % 3
        a = compiled.rk4(0.1 * k, q, dq, tau, 1e-3, substeps)
        b = plain.rk4(0.1 * k, q, dq, tau, 1e-3, substeps)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


def test_states_the_plant_returns_are_copies():
    r = robot("chain4")
    plant = RK4Plant(every_term(True), r, np.arange(r.nv))
    q0, dq0 = np.full(r.nv, 0.1), np.zeros(r.nv)
    plant.start(q0, dq0)
    plant.hold(np.ones(r.nv))
    q, dq, _ = plant.advance(0.0, 1e-3, 1)
    q[:], dq[:] = np.nan, np.nan
    assert np.all(np.isfinite(plant.q)) and np.all(np.isfinite(plant.dq))
    q_again, _ = plant.rk4(0.0, q0, dq0, np.ones(r.nv), 1e-3, 1)
    np.testing.assert_array_equal(q_again, plant.q)
    assert np.array_equal(q0, np.full(r.nv, 0.1)) and not np.any(dq0)  # inputs untouched


def test_advance_without_a_new_hold_keeps_the_torque_held():
    """Two advance() after one hold() are two periods of the same torque, as rk4 twice."""
    r = robot("chain4")
    sc = every_term(True)
    plant, twin = RK4Plant(sc, r, np.arange(r.nv)), RK4Plant(sc, r, np.arange(r.nv))
    q, dq, tau = np.full(r.nv, 0.1), np.full(r.nv, 0.2), np.full(r.nv, 3.0)
    plant.start(q, dq)
    plant.hold(tau, clip=False)
    plant.advance(0.0, 1e-3, 2)
    q2, dq2, _ = plant.advance(1e-3, 1e-3, 2)
    q1, dq1 = twin.rk4(0.0, q, dq, tau, 1e-3, 2)
    np.testing.assert_array_equal((q2, dq2), twin.rk4(1e-3, q1, dq1, tau, 1e-3, 2))


def test_the_disturbance_sees_the_stage_state_read_only():
    """It cannot move the plant: writing into its q or dq raises, the state is untouched."""
    seen = []

    def meddling(t, q, dq):
        seen.append((q.flags.writeable, dq.flags.writeable))
        q[0] = 100.0
        return np.zeros(1)

    sc = tsmc.Scenario("meddling", robot("one_joint"), disturbance=meddling, duration=0.01)
    with pytest.raises(ValueError, match="read-only"):
        tsmc.simulate(sc, "theorem2")
    assert seen == [(False, False)]


def test_a_plant_numba_cannot_compile_falls_back_to_python_with_a_warning(monkeypatch):
    def broken():
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(rk4, "compiled", Once(broken))
    r = robot("chain4")
    with pytest.warns(tsmc.TsmcWarning, match="numba cannot compile the plant.*no LLVM"):
        plant = RK4Plant(every_term(True), r, np.arange(r.nv), backend="numba")
    assert plant.backend == "python"
    q, dq = plant.rk4(0.0, np.full(r.nv, 0.1), np.zeros(r.nv), np.ones(r.nv), 1e-3, 1)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(dq))


def test_link_mass_scale_gives_the_mass_matrix_of_the_urdf_with_that_link_scaled():
    """l2 x 1.7 (the tool welded to it too) is the URDF whose l2 and tool are 1.7x heavier."""
    nominal = robot("tool_arm")
    sc = tsmc.Scenario(name="t", robot=nominal, link_mass_scale={"l2": 1.7, "l1": 0.6})
    plant = RK4Plant(sc, nominal, np.arange(nominal.nv))
    edited = tsmc.load_robot(with_scaled_links(TOOL_ARM, {"l1": 0.6, "l2": 1.7, "tool": 1.7}))
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-2, 2, nominal.nq)
        M = pin.crba(plant.model, plant.data, q)
        expected = pin.crba(edited.model, edited.model.createData(), q)
        assert np.allclose(np.triu(M), np.triu(expected), rtol=1e-12, atol=1e-12)
        unscaled = pin.crba(nominal.model, nominal.model.createData(), q)
        assert not np.allclose(np.triu(M), np.triu(unscaled))  # the controller's model kept


def test_link_mass_scale_of_a_body_that_does_not_move_on_its_own_is_refused():
    nominal = robot("tool_arm")
    assert base.moving_bodies(nominal.model) == ("l1", "l2")
    sc = tsmc.Scenario(name="t", robot=nominal, link_mass_scale={"tool": 2.0})
    with pytest.raises(tsmc.InvalidInputError, match=r"'tool' is not a moving body.*l1, l2"):
        RK4Plant(sc, nominal, np.arange(nominal.nv))
    with pytest.raises(tsmc.InvalidInputError, match="must be > 0"):
        RK4Plant(sc.with_options(link_mass_scale={"l1": -1.0}), nominal, np.arange(nominal.nv))
