"""Hardening: every bad input gets tsmc's documented error, and the edges keep the promises.

* One battery of bad inputs (shapes, values, types, gains, names, URDFs, models): each must
  raise its exact documented exception class, a :class:`tsmc.TsmcError`, with a message that
  says what is wrong, raised by tsmc itself (not escaping from Pinocchio or numpy).
* Accepted conversions (lists, tuples, integer and float32 arrays, numpy scalars) give the
  float64 result bit for bit.
* The barrier guard of Remark 3 at and beyond |s| = ε, and with ε far below what a 1 kHz
  loop can resolve, on a robot where τ = v.
* The rotary pendulum's singularity (H ∝ cos α = 0) for every law.
* 10⁶-step runs of the paper's Example 1 (slow).
* A rejected step (NaN input) changes no state, for every law.
"""

from __future__ import annotations

import dataclasses
import math
import traceback
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import TWO_LINK_VERTICAL as TWO_LINK
from robots import robot
from tsmc import (
    ActuationError,
    FloatingBaseError,
    InvalidGainError,
    InvalidInputError,
    InvalidModelError,
    RobotNotFoundError,
    TSMCController,
    TsmcError,
    UnknownJointError,
    UnknownLawError,
    URDFError,
    URDFFileNotFoundError,
)
from tsmc.exceptions import NumericalError  # not re-exported by tsmc (see the report)

TSMC_DIR = Path(tsmc.__file__).resolve().parent

# One revolute joint about z, its centre of mass on the axis: M = 1, no gravity torque, no
# friction, so τ = v exactly.
UNIT_ROBOT = robot("unit")
ARM = robot("mobayen2021_3dof")
PENDULUM = robot("mobayen2021_pendulum")
UNDER = dict(actuated=["arm_joint"], outputs=["pendulum_joint"])
ADAPTIVE = {"theorem1", "theorem2", "theorem2_printed", "barrier", "barrier_tsmc"}
BARRIERS = ["barrier", "barrier_tsmc"]


def kinova() -> tsmc.Robot:
    return robot("kinova")


def raised_inside_tsmc(exc: BaseException) -> bool:
    """Whether the frame that raised ``exc`` is a tsmc module's (not Pinocchio's, numpy's)."""
    last = traceback.extract_tb(exc.__traceback__)[-1]
    return Path(last.filename).resolve().is_relative_to(TSMC_DIR)


def assert_states_equal(a: tsmc.ControllerState, b: tsmc.ControllerState, names=None) -> None:
    for field in dataclasses.fields(a):
        if names is not None and field.name not in names:
            continue
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=field.name)
        else:
            assert x == y, field.name


# --- 1. the battery of bad inputs -------------------------------------------------------------

Z3 = np.zeros(3)
ARGS = ("q", "dq", "qd", "dqd", "ddqd")


def arm_step(argument: str, value, law: str = "barrier"):
    """A step of a fresh 3-DOF controller with ``argument`` replaced by ``value``."""

    def run(tmp: Path):
        args = dict(zip(ARGS, (np.full(3, 0.1), np.full(3, -0.2), Z3, Z3, Z3), strict=True))
        args[argument] = value
        return TSMCController(ARM, law).compute(**args)

    return run


def with_value_at_1(value: float) -> np.ndarray:
    x = np.zeros(3)
    x[1] = value
    return x


def gains(law: str, **values):
    return lambda tmp: TSMCController(ARM, law, **values)


def load(source):
    return lambda tmp: tsmc.load_robot(source)


def write(name: str, content: str | bytes):
    """A callable that writes ``content`` to ``tmp/name`` and loads it as a URDF file."""

    def run(tmp: Path):
        path = tmp / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
        return tsmc.load_robot(path)

    return run


def free_flyer_model(tmp: Path):
    return TSMCController(pin.buildModelFromXML(TWO_LINK, pin.JointModelFreeFlyer()))


def negative_mass_model(tmp: Path):
    model = pin.buildModelFromXML(TWO_LINK)
    model.inertias[2].mass = -3.0
    return tsmc.load_robot(model)


def nan_mass_model(tmp: Path):
    model = pin.buildModelFromXML(TWO_LINK)
    model.inertias[1].mass = float("nan")
    return tsmc.load_robot(model)


def kinova_q_of_size_nv(tmp: Path):
    rob = kinova()
    return TSMCController(rob).compute(np.zeros(rob.nv), np.zeros(rob.nv), rob.neutral())


def kinova_dq_of_size_nq(tmp: Path):
    rob = kinova()
    return TSMCController(rob).compute(rob.neutral(), np.zeros(rob.nq), rob.neutral())


def step_dt(dt):
    return lambda tmp: TSMCController(ARM).compute(Z3, Z3, Z3, dt=dt)


def underactuated_nan_q(robot, actuated, outputs, index):
    def run(tmp: Path):
        ctrl = TSMCController(robot, "smc", actuated=actuated, outputs=outputs)
        q = np.zeros(robot.nq)
        q[index] = np.nan
        return ctrl.compute(q, np.zeros(robot.nv), np.zeros(robot.nq))

    return run


MISSING_PARENT = TWO_LINK.replace('<parent link="l1"/>', "")
NEGATIVE_MASS = TWO_LINK.replace('<mass value="1"/>', '<mass value="-1"/>')
FLOATING = TWO_LINK.replace('type="revolute"', 'type="floating"', 1)
PLANAR = TWO_LINK.replace('type="revolute"', 'type="planar"', 1)
NOT_XML = '<robot name="x"><link name="a"></robot>'
NO_JOINTS = '<robot name="rock"><link name="rock"/></robot>'
ARM_JOINTS = list(ARM.joint_names)

# (kind, wrong value for a 3-vector, message)
SHAPES = [
    ("too-short", np.zeros(2), "expected shape (3,), got (2,)"),
    ("too-long", np.zeros(4), "expected shape (3,), got (4,)"),
    ("2d-row", np.zeros((1, 3)), "expected shape (3,), got (1, 3)"),
    ("2d-column", np.zeros((3, 1)), "expected shape (3,), got (3, 1)"),
    ("scalar", 0.5, "expected shape (3,), got ()"),
]
NON_FINITE = [("nan", np.nan, "nan"), ("plus-inf", np.inf, "inf"), ("minus-inf", -np.inf, "-inf")]

BAD = [
    (f"{arg}-{kind}", arm_step(arg, value), InvalidInputError, f"{arg}: {message}")
    for arg in ARGS
    for kind, value, message in SHAPES
]
BAD += [
    (
        f"{arg}-{kind}",
        arm_step(arg, with_value_at_1(value)),
        InvalidInputError,
        f"{arg}: contains NaN or inf at index 1 ({shown})",
    )
    for arg in ARGS
    for kind, value, shown in NON_FINITE
]
BAD += [
    pytest.param(
        f"qd-{label}-{law}",
        arm_step("qd", with_value_at_1(value), law),
        InvalidInputError,
        f"qd: contains NaN or inf at index 1 ({shown})",
        id=f"qd-{label}-{law}",
    )
    for label, value, shown, law in [
        ("plus-inf", np.inf, "inf", "theorem1"),
        ("minus-inf", -np.inf, "-inf", "smc"),
        ("plus-inf", np.inf, "inf", "boundary_layer"),
    ]
]
BAD += [
    # types of a step's inputs
    ("q-string", arm_step("q", "abc"), InvalidInputError, "q: expected a vector of 3 numbers"),
    ("dq-bytes", arm_step("dq", b"abc"), InvalidInputError, "dq: expected a vector of 3"),
    ("qd-None", arm_step("qd", None), InvalidInputError, "qd: expected a vector of 3 numbers"),
    ("q-None", arm_step("q", None), InvalidInputError, "q: expected a vector of 3 numbers"),
    ("dq-None", arm_step("dq", None), InvalidInputError, "dq: expected the measured velocity"),
    (
        "dqd-strings",
        arm_step("dqd", ["a", "b", "c"]),
        InvalidInputError,
        "dqd: expected real numbers, got an array of dtype <U1",
    ),
    (
        "ddqd-complex",
        arm_step("ddqd", np.array([1j, 0, 0])),
        InvalidInputError,
        "ddqd: expected real numbers, got an array of dtype complex128",
    ),
    (
        "q-complex-list",
        arm_step("q", [0.0, 1 + 0j, 0.0]),
        InvalidInputError,
        "q: expected real numbers",
    ),
    (
        "dq-object-array",
        arm_step("dq", np.array([1.0, None, 2.0], dtype=object)),
        InvalidInputError,
        "dq: expected real numbers, got an array of dtype object",
    ),
    (
        "qd-object-of-floats",
        arm_step("qd", np.array([1.0, 2.0, 3.0], dtype=object)),
        InvalidInputError,
        "qd: expected real numbers, got an array of dtype object",
    ),
    (
        "dqd-bool-array",
        arm_step("dqd", np.ones(3, dtype=bool)),
        InvalidInputError,
        "dqd: expected real numbers, got an array of dtype bool",
    ),
    (
        "ddqd-ragged",
        arm_step("ddqd", [[1.0, 2.0], [3.0]]),
        InvalidInputError,
        "ddqd: expected a vector of 3 numbers",
    ),
    (
        "dqd-overflowing",
        arm_step("dqd", np.array([1e308, 1e308, 0.0])),
        InvalidInputError,
        "dqd: values are finite but too large",
    ),
    # nq != nv
    (
        "kinova-q-of-size-nv",
        kinova_q_of_size_nv,
        InvalidInputError,
        "q: expected shape (9,), got (6,)",
    ),
    (
        "kinova-dq-of-size-nq",
        kinova_dq_of_size_nq,
        InvalidInputError,
        "dq: expected shape (6,), got (9,)",
    ),
    # NaN configurations of underactuated robots reach an SVD (multi-DoF) or a division (1-DoF)
    (
        "pendulum-nan-alpha",
        underactuated_nan_q(PENDULUM, ["arm_joint"], ["pendulum_joint"], 1),
        InvalidInputError,
        "q: contains NaN or inf at index 1 (nan)",
    ),
    pytest.param(
        "underactuated-2dof-nan-q",
        underactuated_nan_q(ARM, ARM_JOINTS[:2], ARM_JOINTS[1:], 1),
        InvalidInputError,
        "q: contains NaN or inf at index 1 (nan)",
        id="underactuated-2dof-nan-q",
    ),
    # gains: exponents
    ("gain-m-even", gains("continuous", m=4), InvalidGainError, "gain 'm': must be a positive odd"),
    ("gain-n-even", gains("theorem2", n=2), InvalidGainError, "gain 'n': must be a positive odd"),
    ("gain-m-5.5", gains("barrier", m=5.5), InvalidGainError, "gain 'm': must be a positive odd"),
    (
        "gain-n-1.5",
        gains("continuous", n=1.5),
        InvalidGainError,
        "gain 'n': must be a positive odd integer, got 1.5",
    ),
    (
        "gain-b-5.5",
        gains("theorem2", b=5.5),
        InvalidGainError,
        "gain 'b': must be a positive odd integer, got 5.5",
    ),
    ("gain-m-negative", gains("continuous", m=-5), InvalidGainError, "got -5"),
    ("gain-m-equals-n", gains("continuous", m=3, n=3), InvalidGainError, "gain 'm': must be > n"),
    ("gain-m-below-n", gains("barrier", m=3, n=5), InvalidGainError, "m = 3, n = 5"),
    (
        "gain-b+1-m/n-below-0",
        gains("theorem2", m=7, n=3, b=1),
        InvalidGainError,
        "gain 'b': b + 1 - m/n must be > 0",
    ),
    (
        "gain-b+1-m/n-minus-1",
        gains("continuous", m=9, n=3, b=1),
        InvalidGainError,
        "gain 'b': b + 1 - m/n must be > 0",
    ),
    (
        "gain-m-per-joint-mismatch",
        gains("continuous", m=[5, 7], n=[3, 3, 3]),
        InvalidGainError,
        "m, n and b must be scalars or have the same length",
    ),
    # gains: positivity
    ("gain-lam-0", gains("theorem2", lam=0.0), InvalidGainError, "gain 'lam': must be > 0"),
    ("gain-lam-negative", gains("smc", lam=-1), InvalidGainError, "gain 'lam': must be > 0"),
    ("gain-mu-0", gains("continuous", mu=0), InvalidGainError, "gain 'mu': must be > 0"),
    ("gain-eta-negative", gains("theorem2", eta=-0.1), InvalidGainError, "gain 'eta': must be > 0"),
    ("gain-psi-0", gains("theorem1", psi=0), InvalidGainError, "gain 'psi': must be > 0"),
    ("gain-psi-negative", gains("barrier", psi=-1.0), InvalidGainError, "gain 'psi': must be > 0"),
    ("gain-eps-0", gains("barrier", eps=0.0), InvalidGainError, "gain 'eps': must be > 0"),
    (
        "gain-eps-one-negative",
        gains("barrier_tsmc", eps=[0.1, -0.1, 0.1]),
        InvalidGainError,
        "gain 'eps': must be > 0, got [0.1, -0.1, 0.1]",
    ),
    ("gain-K-0", gains("smc", K=0.0), InvalidGainError, "gain 'K': must be > 0"),
    ("gain-K-negative", gains("boundary_layer", K=-3), InvalidGainError, "gain 'K': must be > 0"),
    ("gain-phi-0", gains("boundary_layer", phi=0.0), InvalidGainError, "gain 'phi': must be > 0"),
    ("gain-kp-0", gains("computed_torque", kp=0), InvalidGainError, "gain 'kp': must be > 0"),
    ("gain-kd-negative", gains("computed_torque", kd=-1.0), InvalidGainError, "gain 'kd': must"),
    ("gain-k1-0", gains("super_twisting", k1=0.0), InvalidGainError, "gain 'k1': must be > 0"),
    ("gain-k2-negative", gains("super_twisting", k2=-1.0), InvalidGainError, "gain 'k2': must"),
    ("gain-dhat0-negative", gains("theorem2", dhat0=-0.1), InvalidGainError, "must be >= 0"),
    # gains: delta
    ("gain-delta-0", gains("barrier", delta=0.0), InvalidGainError, "gain 'delta': must be a"),
    ("gain-delta-1", gains("barrier", delta=1.0), InvalidGainError, "in (0, 1), got 1.0"),
    ("gain-delta-negative", gains("barrier_tsmc", delta=-0.5), InvalidGainError, "in (0, 1)"),
    ("gain-delta-2", gains("barrier", delta=2.0), InvalidGainError, "in (0, 1), got 2.0"),
    (
        "gain-delta-per-joint",
        gains("barrier", delta=[0.1, 0.1, 0.1]),
        InvalidGainError,
        "gain 'delta': must be a number in (0, 1)",
    ),
    # gains: shapes and types
    (
        "gain-lam-2-of-3",
        gains("continuous", lam=[1.0, 2.0]),
        InvalidGainError,
        "gain 'lam': has 2 values, expected 1 or 3",
    ),
    (
        "gain-psi-4-of-3",
        gains("theorem2", psi=[1.0, 2.0, 3.0, 4.0]),
        InvalidGainError,
        "gain 'psi': has 4 values, expected 1 or 3",
    ),
    (
        "gain-lam-2d",
        gains("smc", lam=[[1.0, 2.0, 3.0]]),
        InvalidGainError,
        "must be a scalar or a 1-D sequence",
    ),
    ("gain-mu-nan", gains("theorem2", mu=float("nan")), InvalidGainError, "must be finite"),
    ("gain-K-inf", gains("smc", K=float("inf")), InvalidGainError, "gain 'K': must be finite"),
    ("gain-lam-True", gains("continuous", lam=True), InvalidGainError, "must be a number, got"),
    ("gain-eps-np-bool", gains("barrier", eps=np.True_), InvalidGainError, "must be a number"),
    ("gain-lam-string", gains("smc", lam="8"), InvalidGainError, "gain 'lam': must be a number"),
    ("gain-eta-complex", gains("continuous", eta=1j), InvalidGainError, "must be a number or"),
    ("gain-K-None", gains("smc", K=None), InvalidGainError, "gain 'K': must be a number"),
    # gains: names
    (
        "gain-unknown-name",
        gains("barrier", lamda=3.0),
        InvalidGainError,
        "gain 'lamda': law 'barrier' has no such gain; its gains: lam, mu",
    ),
    (
        "gain-of-another-law",
        gains("theorem1", eps=0.1),
        InvalidGainError,
        "gain 'eps': law 'theorem1' has no such gain",
    ),
    ("gain-kp-on-smc", gains("smc", kp=1.0), InvalidGainError, "gain 'kp': law 'smc' has no"),
    # laws, robots, joints, actuation
    (
        "unknown-law",
        gains("tsmc"),
        UnknownLawError,
        "unknown law 'tsmc' (did you mean 'smc'?); available laws: ",
    ),
    ("law-None", gains(None), UnknownLawError, "unknown law 'None'"),
    (
        "law-wrong-case",
        gains("Barrier"),
        UnknownLawError,
        "unknown law 'Barrier' (did you mean 'barrier'?)",
    ),
    (
        "unknown-robot",
        lambda tmp: TSMCController("not_a_robot"),
        RobotNotFoundError,
        "unknown robot 'not_a_robot'; available robots: mobayen2021_3dof",
    ),
    (
        "floating-base-erd-robot",
        lambda tmp: TSMCController("talos"),
        FloatingBaseError,
        "'talos' is a floating-base robot",
    ),
    (
        "actuated-unknown-joint",
        lambda tmp: TSMCController(PENDULUM, actuated=["motor"], outputs=["pendulum_joint"]),
        UnknownJointError,
        "actuated: the robot has no joint 'motor'; its joints: arm_joint, pendulum_joint",
    ),
    (
        "outputs-unknown-joint",
        lambda tmp: TSMCController(PENDULUM, actuated=["arm_joint"], outputs=["tip"]),
        UnknownJointError,
        "outputs: the robot has no joint 'tip'",
    ),
    (
        "outputs-universe",
        lambda tmp: TSMCController(PENDULUM, actuated=["arm_joint"], outputs=["universe"]),
        UnknownJointError,
        "outputs: the robot has no joint 'universe'",
    ),
    (
        "actuated-without-outputs",
        lambda tmp: TSMCController(PENDULUM, actuated=["arm_joint"]),
        ActuationError,
        "actuated and outputs go together",
    ),
    (
        "outputs-without-actuated",
        lambda tmp: TSMCController(PENDULUM, outputs=["pendulum_joint"]),
        ActuationError,
        "actuated and outputs go together",
    ),
    (
        "outputs-empty",
        lambda tmp: TSMCController(PENDULUM, actuated=["arm_joint"], outputs=[]),
        ActuationError,
        "outputs: expected at least one joint name",
    ),
    (
        "outputs-bigger-than-actuated",
        lambda tmp: TSMCController(ARM, actuated=ARM_JOINTS[:1], outputs=ARM_JOINTS[1:]),
        ActuationError,
        "outputs have 2 DoF(s) but actuated joints 1",
    ),
    (
        "actuated-joint-twice",
        lambda tmp: TSMCController(ARM, actuated=["joint1", "joint1"], outputs=ARM_JOINTS[1:]),
        ActuationError,
        "actuated: a joint is listed twice",
    ),
    # periods
    (
        "dt-0-at-construction",
        lambda tmp: TSMCController(ARM, dt=0.0),
        InvalidInputError,
        "dt: expected a finite period > 0 in seconds, got 0.0",
    ),
    (
        "dt-negative-at-construction",
        lambda tmp: TSMCController(ARM, dt=-1e-3),
        InvalidInputError,
        "dt: expected a finite period > 0 in seconds, got -0.001",
    ),
    (
        "dt-nan-at-construction",
        lambda tmp: TSMCController(ARM, dt=math.nan),
        InvalidInputError,
        "nan",
    ),
    (
        "dt-string-at-construction",
        lambda tmp: TSMCController(ARM, dt="0.001"),
        InvalidInputError,
        "dt: expected a period > 0 in seconds, got '0.001'",
    ),
    ("dt-0-in-step", step_dt(0.0), InvalidInputError, "dt: expected a finite period > 0"),
    ("dt-negative-in-step", step_dt(-0.5), InvalidInputError, "got -0.5"),
    ("dt-nan-in-step", step_dt(float("nan")), InvalidInputError, "dt: expected a finite period"),
    ("dt-inf-in-step", step_dt(float("inf")), InvalidInputError, "got inf"),
    ("dt-string-in-step", step_dt("1ms"), InvalidInputError, "dt: expected a period > 0"),
    ("dt-bool-in-step", step_dt(True), InvalidInputError, "got True"),
    ("dt-list-in-step", step_dt([1e-3]), InvalidInputError, "got [0.001]"),
    # known terms and other options
    (
        "known-unknown-term",
        lambda tmp: TSMCController(ARM, known={"coriolis", "inertia"}),
        InvalidInputError,
        "known: unknown term(s) ['inertia']; choose from ['coriolis', 'friction', 'gravity']",
    ),
    (
        "known-misspelt-string",
        lambda tmp: TSMCController(ARM, known="gravty"),
        InvalidInputError,
        "known: unknown term(s) ['gravty']",
    ),
    (
        "known-not-iterable",
        lambda tmp: TSMCController(ARM, known=3),
        InvalidInputError,
        "known: expected a set drawn from",
    ),
    pytest.param(
        "known-mixed-types",
        lambda tmp: TSMCController(ARM, known={"gravty", 1}),
        InvalidInputError,
        "known: unknown term(s)",
        id="known-mixed-types",
    ),
    (
        "coulomb-from-unknown",
        lambda tmp: TSMCController(ARM, coulomb_from="desired"),
        InvalidInputError,
        "coulomb_from: expected one of ['measured', 'reference'], got 'desired'",
    ),
    (
        "printed-lambda-with-computed-torque",
        lambda tmp: TSMCController(ARM, "computed_torque", printed_lambda=True),
        InvalidInputError,
        "printed_lambda: computed_torque has no λ term",
    ),
    # a finite state whose torque overflows: the gains are to blame
    (
        "huge-gain-overflows",
        # λ ė = 1e300 · 1e10 overflows to inf (a finite 1e301 torque would be returned)
        lambda tmp: TSMCController(ARM, "smc", lam=1e300).compute(Z3, np.full(3, 1e10), Z3),
        NumericalError,
        "non-finite output from finite inputs",
    ),
    # URDF strings
    (
        "urdf-missing-parent",
        load(MISSING_PARENT),
        URDFError,
        ("invalid URDF (<URDF string>): ", "Joint [j2] is missing a parent"),
    ),
    ("urdf-truncated", load(TWO_LINK[: len(TWO_LINK) // 2]), URDFError, "not well-formed XML"),
    ("urdf-not-xml", load(NOT_XML), URDFError, "not well-formed XML: mismatched tag"),
    ("urdf-angle-brackets", load("<<>>"), URDFError, "not well-formed XML"),
    ("urdf-empty", load(""), URDFError, "invalid URDF (<URDF string>): the source is an empty"),
    ("urdf-blank", load(" \n\t "), URDFError, "the source is an empty string"),
    (
        "urdf-non-urdf-root",
        load("<config><a/></config>"),
        URDFError,
        "not a URDF: the root element is <config>, expected <robot>",
    ),
    ("urdf-negative-mass", load(NEGATIVE_MASS), URDFError, "link 'l2' has mass -1 kg"),
    ("urdf-no-joints", load(NO_JOINTS), InvalidModelError, "no movable joint"),
    ("urdf-floating", load(FLOATING), FloatingBaseError, "joint 'j1' is of type 'floating'"),
    ("urdf-planar", load(PLANAR), FloatingBaseError, "joint 'j1' is of type 'planar'"),
    # URDF files
    (
        "file-missing-parent",
        write("broken.urdf", MISSING_PARENT),
        URDFError,
        ("broken.urdf): ", "Joint [j2] is missing a parent"),
    ),
    ("file-truncated", write("cut.urdf", TWO_LINK[:200]), URDFError, "not well-formed XML"),
    ("file-empty", write("empty.urdf", ""), URDFError, "empty.urdf): the URDF is empty"),
    ("file-negative-mass", write("neg.urdf", NEGATIVE_MASS), URDFError, "has mass -1 kg"),
    (
        "file-binary",
        write("arm.urdf", b"\x89PNG\r\n\x1a\n\xff\xfe\x00"),
        URDFError,
        "arm.urdf): not a text file",
    ),
    ("file-directory", lambda tmp: tsmc.load_robot(tmp), URDFError, "this is a directory"),
    (
        "file-directory-as-string",
        lambda tmp: TSMCController(str(tmp) + "/"),
        URDFError,
        "this is a directory, not a URDF file",
    ),
    (
        "file-missing",
        lambda tmp: tsmc.load_robot(tmp / "nowhere.urdf"),
        URDFFileNotFoundError,
        "URDF file not found: ",
    ),
    (
        "file-missing-by-name",
        lambda tmp: TSMCController("arm.urdf"),
        URDFFileNotFoundError,
        "URDF file not found: arm.urdf",
    ),
    # pin.Model sources
    ("model-free-flyer", free_flyer_model, FloatingBaseError, "is a JointModelFreeFlyer"),
    ("model-negative-mass", negative_mass_model, InvalidModelError, "has mass -3.0 kg"),
    ("model-nan-mass", nan_mass_model, InvalidModelError, "has mass nan kg"),
]


def _case_id(case) -> str:
    return case.id if hasattr(case, "marks") else case[0]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize(("name", "trigger", "error", "fragment"), BAD, ids=map(_case_id, BAD))
def test_bad_input_raises_the_documented_error(name, trigger, error, fragment, tmp_path):
    with pytest.raises(Exception) as info:  # the exact class is checked below
        trigger(tmp_path)
    exc = info.value
    assert type(exc) is error, f"{name}: {type(exc).__name__}: {exc}"
    assert isinstance(exc, TsmcError)
    for part in (fragment,) if isinstance(fragment, str) else fragment:
        assert part in str(exc), str(exc)
    assert raised_inside_tsmc(exc), traceback.extract_tb(exc.__traceback__)[-1]


def test_the_battery_is_large_and_its_ids_are_unique():
    ids = [_case_id(case) for case in BAD]
    assert len(ids) >= 45 and len(set(ids)) == len(ids)


# --- 2. accepted conversions -------------------------------------------------------------------

# Values exact in int, float32 and float64: the conversions must not change a single bit.
ARM_INTS = ([0, 1, -1], [1, 0, -2], [2, -1, 0], [0, 0, 1], [1, -1, 1])


def _as(kind: str, values: list[int]):
    if kind == "list":
        return list(values)
    if kind == "tuple":
        return tuple(values)
    if kind == "list-of-floats":
        return [float(x) for x in values]
    if kind == "int64-array":
        return np.array(values, dtype=np.int64)
    if kind == "int32-array":
        return np.array(values, dtype=np.int32)
    if kind == "float32-array":
        return np.array(values, dtype=np.float32)
    if kind == "float16-array":
        return np.array(values, dtype=np.float16)
    if kind == "numpy-float64-scalars-in-a-list":
        return [np.float64(x) for x in values]
    if kind == "numpy-float32-scalars-in-a-list":
        return [np.float32(x) for x in values]
    if kind == "numpy-int-scalars-in-a-list":
        return [np.int16(x) for x in values]
    if kind == "big-endian-float64-array":
        return np.array(values, dtype=">f8")
    if kind == "strided-float64-view":
        return np.repeat(np.array(values, dtype=float), 2)[::2]
    if kind == "read-only-float64-array":
        array = np.array(values, dtype=float)
        array.flags.writeable = False
        return array
    raise AssertionError(kind)


CONVERSIONS = [
    "list",
    "tuple",
    "list-of-floats",
    "int64-array",
    "int32-array",
    "float32-array",
    "float16-array",
    "numpy-float64-scalars-in-a-list",
    "numpy-float32-scalars-in-a-list",
    "numpy-int-scalars-in-a-list",
    "big-endian-float64-array",
    "strided-float64-view",
    "read-only-float64-array",
]


@pytest.mark.parametrize("kind", CONVERSIONS)
def test_accepted_input_kinds_give_exactly_the_float64_torques(kind):
    floats = [np.array(x, dtype=np.float64) for x in ARM_INTS]
    for law in ["barrier", "theorem2", "super_twisting"]:
        expected = TSMCController(ARM, law).compute(*floats)
        got = TSMCController(ARM, law).compute(*[_as(kind, x) for x in ARM_INTS])
        assert got.dtype == np.float64 and got.shape == (3,)
        np.testing.assert_array_equal(got, expected)
    # nq != nv: kinova's continuous joints are (cos, sin) = (1, 0) or (0, 1), exact everywhere
    rob = kinova()
    q = rob.neutral().astype(int)
    q_float = q.astype(float)
    dq = [1, -1, 0, 2, 0, -1][: rob.nv]
    expected = TSMCController(rob, "theorem2").compute(q_float, np.array(dq, float), q_float)
    got = TSMCController(rob, "theorem2").compute(
        _as(kind, q.tolist()), _as(kind, dq), _as(kind, q.tolist())
    )
    np.testing.assert_array_equal(got, expected)


# --- 3. the barrier guard through the controller, τ = v -------------------------------------

LAM, EPS, DELTA = 2.0, 0.25, 1e-3  # exact in binary: s = λ q below is exact
CAP = (1 - DELTA) / DELTA


def unit_step(ctrl: TSMCController, s: float, dt: float = 1e-3) -> float:
    """One step at dq = 0, q = s/λ (so ė = 0 and v = -(terms in s) exactly); τ = v."""
    z = np.zeros(1)
    with np.errstate(all="raise"):  # a division by zero or an invalid value would raise here
        tau = ctrl.compute(np.array([s / LAM]), z, z, z, z, dt=dt)
    assert np.isfinite(tau).all()
    assert ctrl.state.s[0] == s
    return float(tau[0])


@pytest.mark.parametrize("law", BARRIERS)
def test_barrier_guard_at_and_beyond_eps_gives_the_cap_opposing_s_and_counts_each_event(law):
    """At and beyond ε the gain is min(|s|/T, (1 − δ)/δ): 250 at |s| = ε, 500 at 2ε, the cap."""
    ctrl = TSMCController(UNIT_ROBOT, law, lam=LAM, eps=EPS, delta=DELTA, dhat0=0.5)
    assert unit_step(ctrl, 0.0) == 0.0  # s = 0: the switching sample (still phase 1)
    assert ctrl.state.switched[0] and ctrl.state.guard_events[0] == 0
    k, r = float(ctrl.gains.k), float(ctrl.gains.r)
    events = 0
    for s in [EPS, -EPS, 2 * EPS, -2 * EPS, 1e6 * EPS, -1e6 * EPS, EPS, 0.0, 0.5 * EPS]:
        tau = unit_step(ctrl, s)
        st = ctrl.state
        reaching = k * abs(s) ** r * np.sign(s) if law == "barrier_tsmc" else 0.0
        barrier = -(tau + reaching)  # τ = v = -ρ(s) - D̂_psd sgn(s) at ė = 0
        if abs(s) >= EPS:
            events += 1
            gain = min(abs(s) / 1e-3, CAP)
            assert st.dhat[0] == pytest.approx(gain, rel=1e-12)
            assert barrier == pytest.approx(gain * np.sign(s), rel=1e-12)
            assert np.sign(tau) == -np.sign(s)  # the push opposes s
        elif s == 0.0:
            assert tau == 0.0 and st.dhat[0] == 0.0  # zero barrier term on the surface
        else:
            assert st.dhat[0] == pytest.approx(abs(s) / (EPS - abs(s)), rel=1e-12)
        assert st.guard_events[0] == events, s
    assert events == 7


def test_barrier_with_eps_far_below_the_sampling_resolution_stays_finite_and_bounded():
    """ε = 1e-12 at dt = 1 ms: every sample after the switch is a guard event."""
    eps, dt, n = 1e-12, 1e-3, 2000
    with pytest.warns(tsmc.TsmcWarning, match="unstable even without a disturbance"):
        ctrl = TSMCController(UNIT_ROBOT, "barrier", lam=LAM, eps=eps, delta=DELTA, dt=dt)
    q, dq = 0.1, -LAM * 0.1  # s = 0 exactly (qd = dqd = 0 at t = 0): the first sample switches
    s_log, tau_log = [], []
    for k in range(n):
        t = k * dt
        qd, dqd, ddqd = 0.05 * (1 - math.cos(t)), 0.05 * math.sin(t), 0.05 * math.cos(t)
        with np.errstate(all="raise"):
            tau = ctrl.compute(
                np.array([q]), np.array([dq]), np.array([qd]), np.array([dqd]), np.array([ddqd])
            )[0]
        s_log.append(ctrl.state.s[0])
        tau_log.append(tau)
        acc = tau + 0.5 * math.sin(3 * t)  # the plant q̈ = τ + d, d held over the period
        q, dq = q + dq * dt + 0.5 * acc * dt**2, dq + acc * dt  # exact ZOH integration
    s_log, tau_log = np.array(s_log), np.array(tau_log)
    st = ctrl.state
    assert np.isfinite(s_log).all() and np.isfinite(tau_log).all()
    assert st.switched[0] and st.switch_time[0] == 0.0
    assert st.guard_events[0] == np.count_nonzero(np.abs(s_log[1:]) >= eps)
    assert st.guard_events[0] > 0.9 * n  # s cannot be held within 1e-12 by a 1 kHz loop
    # The guarded gain min(|s|/T, (1 − δ)/δ) brings s to the surface in one period on the
    # nominal model, so s is what one period of d leaves: |s| <= T max|d| = 5e-4 (the
    # within-period drift of λė adds O(λT²)); with the fixed cap (1 − δ)/δ of earlier
    # versions it chattered at CAP dt = 1 rad/s instead.
    assert np.max(np.abs(s_log[1:])) <= 1.1 * 0.5 * dt
    # |v| <= |q̈_d| + λ|ė| + |s|/T <= 0.05 + 2 · 0.2 (ė at the start) + 0.55
    assert np.max(np.abs(tau_log)) <= 1.0, np.max(np.abs(tau_log))
    # e' = −λe + s from e(0) = 0.1 (s = 0 at the start): |e| <= 0.1 exp(−λt) + max|s|/λ
    bound = 0.1 * math.exp(-LAM * n * dt) + 1.1 * 0.5 * dt / LAM
    assert abs(q - 0.05 * (1 - math.cos(n * dt))) < bound  # measured 1.70e-3 of 2.1e-3


def test_barrier_guard_holds_for_every_accepted_delta():
    delta = 1e-17
    ctrl = TSMCController(UNIT_ROBOT, "barrier", lam=LAM, eps=EPS, delta=delta)
    unit_step(ctrl, 0.0)
    with np.errstate(divide="ignore"):
        tau = ctrl.compute(np.array([EPS / LAM]), np.zeros(1), np.zeros(1))
        assert np.isfinite(tau).all() and tau[0] == pytest.approx(-EPS / 1e-3, rel=1e-12)
        # at T = 1e-300 s, |s|/T overflows past (1 − δ)/δ = 1e17: that cap, still finite
        tau = ctrl.compute(np.array([EPS / LAM]), np.zeros(1), np.zeros(1), dt=1e-300)
    assert np.isfinite(tau).all() and tau[0] == pytest.approx(-(1 - delta) / delta, rel=1e-6)


# --- 4. the rotary pendulum's singularity ------------------------------------------------------


def pendulum_rhs(q, dq, v) -> float:
    """The v - g of the controller's nominal model (everything known): v + C M⁻¹ n_k."""
    model = PENDULUM.model
    data = model.createData()
    n_k = pin.rnea(model, data, q, dq, np.zeros(2))
    n_k += PENDULUM.damping * dq + PENDULUM.friction * np.sign(dq)
    Minv = pin.computeMinverse(model, data, q)
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    return float(v[0] + Minv[1] @ n_k)


@pytest.mark.parametrize("law", tsmc.LAWS)
def test_pendulum_at_and_around_the_horizontal_singularity_gives_bounded_inputs(law):
    ctrl = TSMCController(PENDULUM, law, **UNDER)
    tol = ctrl.actuation.tol
    assert tol > 0
    dq, dqd, ddqd = np.array([0.4, -0.7]), np.array([0.0, 0.3]), np.array([0.0, -1.0])
    alphas = [math.pi / 2, -math.pi / 2]
    alphas += list(math.pi / 2 + np.linspace(-1e-3, 1e-3, 201))
    alphas += list(-math.pi / 2 + np.linspace(-1e-3, 1e-3, 201))
    events = 0
    for k, alpha in enumerate(alphas):
        q = np.array([0.3, alpha])
        qd = np.array([0.0, alpha + (0.05 if k % 2 else -0.05)])
        with np.errstate(all="raise"):
            u = ctrl.compute(q, dq, qd, dqd, ddqd)
        st = ctrl.state
        assert u.shape == (1,) and np.isfinite(u).all()
        assert st.singular, alpha  # |H| ~ |cos α| |H(0)| < 1e-3 |H(0)| < tol = 1 % of |H(0)|
        events += 1
        assert st.singular_events == events
        bound = abs(pendulum_rhs(q, dq, st.v)) / tol
        assert abs(u[0]) <= bound * (1 + 1e-9) + 1e-12
    # away from it: exact inversion, no event
    u = ctrl.compute(np.array([0.3, 0.2]), dq, np.array([0.0, 0.25]), dqd, ddqd)
    assert np.isfinite(u).all() and not ctrl.state.singular
    assert ctrl.state.singular_events == events


def test_pendulum_input_at_exactly_cos_alpha_zero_is_zero_gain_not_inf():
    """At α = π/2 (H ≈ 0) the damped inverse gives u ≈ 0 · (v - g): the weak direction is cut."""
    ctrl = TSMCController(PENDULUM, "smc", **UNDER)
    u_singular = ctrl.compute(np.array([0.0, math.pi / 2]), np.zeros(2), np.zeros(2))
    u_near = TSMCController(PENDULUM, "smc", **UNDER).compute(
        np.array([0.0, math.pi / 2 - 0.5 * ctrl.actuation.tol]), np.zeros(2), np.zeros(2)
    )
    assert abs(u_singular[0]) < 1e-9 * max(1.0, abs(u_near[0]))
    assert abs(u_near[0]) > 0


# --- 5. 10⁶ control steps (slow) ---------------------------------------------------------------

LONG = 1000.0  # s at 1 kHz: 10⁶ steps


def long_run(law: str) -> tsmc.SimulationResult:
    result = tsmc.simulate(tsmc.scenario("paper-3dof").with_options(duration=LONG), law)
    assert result.ok, result.message
    assert len(result.t) == 1_000_000
    for name in ("t", "q", "dq", "qd", "dqd", "ddqd", "e", "s", "v", "u", "tau", "dhat"):
        assert np.isfinite(getattr(result, name)).all(), name
    return result


@pytest.mark.slow
def test_theorem2_runs_a_million_steps_with_bounded_error_and_at_most_linear_dhat_drift():
    """D̂ of eq. (23) only grows: sampled at 1 kHz, |s| never reaches 0, so it drifts.

    The sampled sliding variable chatters at a floor set by one period of the switching term,
    and D̂' = ψ|s|^(2/3) integrates that floor for ever: a linear drift (measured: about
    0.01 rad/s² per second on every joint, D̂ ≈ 1.3-1.5 at 100 s and 8.9-11.2 at 1000 s).
    What must hold: the error stays small, and the drift does not run away — a larger D̂
    makes the chattering larger, which would feed the drift; the rate over the last 500 s
    stays within 1.5 times the rate over 100-500 s, and D̂(1000 s) stays below 15 (the
    measured linear drift, 0.012/s at most over 900 s from D̂(100 s) < 2, with a 25 % margin).
    """
    result = long_run("theorem2")
    max_error = result.max_error(2.0)
    dhat = result.dhat
    monotone = bool(np.all(np.diff(dhat, axis=0) >= 0))
    at = {T: dhat[round(T * 1000)].copy() for T in (0.0, 20.0, 100.0, 500.0)} | {LONG: dhat[-1]}
    print(f"\ntheorem2 1e6 steps: max|e| (t >= 2 s) = {max_error}")
    for T, value in at.items():
        print(f"  D̂({T:g} s) = {value}")
    del result, dhat
    assert np.all(max_error < 0.03)
    assert monotone  # D̂ only grows
    assert np.all(at[100.0] < 2.0)
    mid_rate = (at[500.0] - at[100.0]) / 400.0
    late_rate = (at[LONG] - at[500.0]) / 500.0
    print(f"  drift 100-500 s: {mid_rate} /s, 500-1000 s: {late_rate} /s")
    assert np.all(late_rate <= 1.5 * mid_rate)
    assert np.all(at[LONG] < 15.0)


@pytest.mark.slow
def test_barrier_runs_a_million_steps_inside_eps_over_lambda():
    result = long_run("barrier")
    lam, eps = 8.0, 0.2  # the scenario's gains
    max_error = result.max_error(2.0)
    guard = result.guard_events
    switched = result.switched[-1]
    switch_index = np.argmax(result.switched, axis=0)
    # guard events are the samples after the switching one with |s| >= ε
    counted = [
        int(np.count_nonzero(np.abs(result.s[switch_index[i] + 1 :, i]) >= eps)) for i in range(3)
    ]
    after = [float(np.abs(result.s[switch_index[i] + 1 :, i]).max()) for i in range(3)]
    print(
        f"\nbarrier 1e6 steps: max|e| (t >= 2 s) = {max_error}, guard events = {guard}, "
        f"switch times = {result.t[switch_index]}, max|s| after the switch = {after}, "
        f"final D̂_psd = {result.dhat[-1]}"
    )
    del result
    assert switched.all()
    assert np.all(max_error < 1.1 * eps / lam)
    assert guard is not None and guard.tolist() == counted


# --- 6. a rejected step changes nothing --------------------------------------------------------

LATCHED = (
    "t",
    "steps",
    "dhat",
    "switched",
    "switch_time",
    "guard_events",
    "z",
    "saturated",
    "singular",
    "singular_events",
)


def rejected_step_setup(setup: str, law: str):
    """A controller with a history that leaves every piece of state non-trivial."""
    gains = dict(dhat0=0.5, psi=5.0) if law in ADAPTIVE else {}
    if setup == "arm":
        make = lambda: TSMCController(ARM, law, saturate=True, **gains)  # noqa: E731
        rng = np.random.default_rng(4)
        q = ARM.random_configuration(rng)
        history = [
            (q, np.full(3, 1.0), q + 0.05, Z3, Z3),  # D̂ grows where the command is not held
            (q, np.full(3, 30.0), q + 0.5, np.full(3, -30.0), Z3),  # big s: saturates
            (q, Z3, q, Z3, Z3),  # s = 0: the barrier switches
            (q, np.full(3, 0.5), q, Z3, Z3),  # |s| > ε: guard events
            (q + 0.01, np.full(3, 0.01), q, Z3, Z3),
        ]
        base = (q, np.full(3, 0.1), q, np.full(3, 0.1), np.ones(3))  # zero error
        return make, history, base
    make = lambda: TSMCController(PENDULUM, law, **UNDER, **gains)  # noqa: E731
    z2 = np.zeros(2)
    history = [
        (np.array([0.1, 0.6]), np.array([0.0, 2.0]), z2, z2, z2),
        (np.array([0.1, 0.0]), z2, z2, z2, z2),
        (np.array([0.2, 0.1]), np.array([0.3, 0.5]), z2, z2, z2),
    ]
    base = (
        np.array([0.2, 0.3]),
        np.array([0.1, 0.2]),
        np.array([0.0, 0.3]),
        np.array([0.0, 0.2]),
        z2,
    )
    return make, history, base


def adaptive_estimate(ctrl: TSMCController) -> np.ndarray | None:
    """The adaptive D̂_a itself (state.dhat reports D̂_psd instead where the barrier switched)."""
    return ctrl.state.dhat_adaptive


def assert_unchanged(ctrl: TSMCController, before: tsmc.ControllerState, dhat_a) -> None:
    names = LATCHED if ctrl.law.barrier is None else tuple(n for n in LATCHED if n != "dhat")
    assert_states_equal(ctrl.state, before, names)
    if dhat_a is not None:
        np.testing.assert_array_equal(adaptive_estimate(ctrl), dhat_a, err_msg="D̂_a")


def non_finite_inputs(base, arguments=ARGS):
    """(argument, inputs) with a NaN, +inf or -inf in the last coordinate of one argument."""
    for index, argument in enumerate(ARGS):
        if argument not in arguments:
            continue
        for bad in (np.nan, np.inf, -np.inf):
            args = [x.copy() for x in base]
            args[index][-1] = bad
            yield argument, args


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("setup", ["arm", "pendulum"])
@pytest.mark.parametrize("law", tsmc.LAWS)
def test_step_with_a_nan_input_raises_and_leaves_the_state_as_it_was(law, setup):
    """A NaN in any argument: rejected, and D̂, the latch, z, t, steps... do not move."""
    make, history, base = rejected_step_setup(setup, law)
    ctrl, twin = make(), make()
    for state in history:
        np.testing.assert_array_equal(ctrl.compute(*state), twin.compute(*state))
    before, dhat_a = ctrl.state, adaptive_estimate(ctrl)
    if law in ADAPTIVE:
        # it has adapted (not where its command was held at the effort limit: conditional
        # integration)
        assert np.any(dhat_a > 0.5)
    if law in BARRIERS:
        assert before.switched.any() and before.guard_events.any()
    if law == "super_twisting":
        assert np.all(before.z != 0)
    rejected = 0
    for argument, args in non_finite_inputs(base):
        if not np.isnan(args[ARGS.index(argument)][-1]):
            continue  # ±inf: see the next tests
        with pytest.raises(InvalidInputError) as info:
            ctrl.compute(*args, dt=0.01)
        assert info.value.argument == argument
        assert_unchanged(ctrl, before, dhat_a)
        rejected += 1
    assert rejected == 5
    # the next valid step is the one the controller would have made without the errors
    np.testing.assert_array_equal(ctrl.compute(*base), twin.compute(*base))
    assert_states_equal(ctrl.state, twin.state)
    ctrl.reset()
    fresh = make()
    assert_states_equal(ctrl.state, fresh.state)
    for state in history:
        np.testing.assert_array_equal(ctrl.compute(*state), fresh.compute(*state))


def infinite_input_case(law: str, bounded_in_s: set[str]):
    """Regression (once xfail): bounded-in-s laws accepted an infinite qd.

    Guard events were also counted on rejected steps.
    """
    return law


def assert_infinite_inputs_rejected(law: str, arguments) -> None:
    make, history, base = rejected_step_setup("arm", law)
    ctrl = make()
    for state in history:
        ctrl.compute(*state)
    before, dhat_a = ctrl.state, adaptive_estimate(ctrl)
    rejected = 0
    for argument, args in non_finite_inputs(base, arguments):
        if np.isnan(args[ARGS.index(argument)][-1]):
            continue
        with pytest.raises(InvalidInputError) as info:
            ctrl.compute(*args)
        assert info.value.argument == argument
        assert_unchanged(ctrl, before, dhat_a)
        rejected += 1
    assert rejected == 2 * len(arguments)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("law", [infinite_input_case(law, set()) for law in tsmc.LAWS])
def test_infinite_state_or_reference_derivative_is_rejected_and_changes_no_state(law):
    assert_infinite_inputs_rejected(law, ("q", "dq", "dqd", "ddqd"))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize(
    "law",
    [
        infinite_input_case(law, {"theorem1", "smc", "boundary_layer", "barrier"})
        for law in tsmc.LAWS
    ],
)
def test_infinite_reference_configuration_is_rejected_and_changes_no_state(law):
    assert_infinite_inputs_rejected(law, ("qd",))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("law", BARRIERS)
def test_rejected_step_leaves_the_reported_barrier_gain_unchanged(law):
    make, history, base = rejected_step_setup("arm", law)
    ctrl = make()
    for state in history:
        ctrl.compute(*state)
    before = ctrl.state.dhat
    args = [x.copy() for x in base]
    args[0][-1] = np.nan
    with pytest.raises(InvalidInputError):
        ctrl.compute(*args)
    np.testing.assert_array_equal(ctrl.state.dhat, before)


@pytest.mark.parametrize("law", BARRIERS)
def test_rejected_step_counts_no_guard_event(law):
    ctrl = TSMCController(ARM, law, eps=0.2)
    ctrl.compute(Z3, Z3, Z3)  # s = 0: every joint switches
    before = ctrl.state.guard_events
    with pytest.raises(InvalidInputError):
        ctrl.compute(np.array([np.nan, 0.0, 0.0]), np.ones(3), Z3)  # |s| = 1 > ε on 2 and 3
    np.testing.assert_array_equal(ctrl.state.guard_events, before)


def test_rejected_step_near_the_singularity_counts_no_singular_event():
    ctrl = TSMCController(PENDULUM, "smc", **UNDER)
    ctrl.compute(np.array([0.0, 0.2]), np.zeros(2), np.zeros(2))  # regular
    with pytest.raises(InvalidInputError):
        ctrl.compute(np.array([0.0, math.pi / 2]), np.array([np.nan, 0.0]), np.zeros(2))
    assert not ctrl.state.singular and ctrl.state.singular_events == 0


@pytest.mark.parametrize("tol", [-1.0, float("nan"), "small"])
def test_invalid_singular_tolerance_is_refused_at_construction(tol):
    with pytest.raises(InvalidInputError, match="singular_tol"):
        TSMCController(PENDULUM, "smc", singular_tol=tol, **UNDER)
