"""compute() latency of every law, divided by one bare ``pin.rnea`` call on the same robot.

Both sides are timed as direct calls in a loop, the form a user's loop has (issue 11):
``controller.compute(q, dq, qd, dqd, ddqd, dt)`` against ``pin.rnea(model, data, q, dq, a)``,
every input given, ``dt`` a float. :func:`call_forms` measures the other forms a loop may
use (a numpy-float ``dt``, no ``dt``, a new state every call, read-only arrays, the calls
wrapped in lambdas) on one robot.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

import tsmc

from .timing import Ratio, ratio

ROBOTS = ["ur5", "panda", "kinova", "talos_arm", "z1", "xarm7", "mobayen2021_3dof"]

COMPUTE = "controller.compute(q, dq, qd, dqd, ddqd, dt)"
"""The measured call: every input given, including ``dt``."""

RNEA = "pin.rnea(model, data, q, dq, a)"
"""What it is measured against: one bare inverse-dynamics call on the same state."""


def state(robot: tsmc.Robot, seed: int = 0):
    """A reproducible state and reference inside the joint limits."""
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    qd = robot.random_configuration(rng)
    dq, dqd, ddqd = (rng.uniform(-1, 1, robot.nv) for _ in range(3))
    return q, dq, qd, dqd, ddqd


def namespace(controller, robot: tsmc.Robot, x=None, dt=1e-3) -> dict:
    """What :data:`COMPUTE` and :data:`RNEA` are evaluated in.

    The state ``x`` (default :func:`state`), ``a`` = 0, ``dt``, the robot's own model and a
    data of its own.
    """
    q, dq, qd, dqd, ddqd = state(robot) if x is None else x
    return {
        "controller": controller,
        "pin": pin,
        "model": robot.model,
        "data": robot.data(),
        "q": q,
        "dq": dq,
        "qd": qd,
        "dqd": dqd,
        "ddqd": ddqd,
        "a": np.zeros(robot.nv),
        "dt": dt,
    }


def fully_actuated(
    robots=ROBOTS, laws=tsmc.LAWS, number=2000, repeat=15, backend: str = "python"
) -> dict:
    """``{robot: {law: Ratio}}``: compute() over rnea, every input given (q, dq, qd, dqd, ddqd, dt).

    ``backend`` is the controller's (``"python"``, the step uncompiled, or ``"numba"``).
    """
    table = {}
    for name in robots:
        robot = tsmc.load_robot(name)
        table[name] = {}
        for law in laws:
            controller = tsmc.TSMCController(robot, law, backend=backend)
            table[name][law] = ratio(COMPUTE, RNEA, number, repeat, namespace(controller, robot))
    return table


def underactuated(laws=tsmc.LAWS, number=2000, repeat=15) -> dict[str, Ratio]:
    """The pendulum through partial feedback linearisation, over one rnea on it."""
    robot = tsmc.load_robot("mobayen2021_pendulum")
    x = (np.array([0.3, 0.2]), np.array([0.1, -0.2]), np.zeros(2), np.zeros(2), np.zeros(2))
    out = {}
    for law in laws:
        controller = tsmc.TSMCController(
            robot, law, actuated=["arm_joint"], outputs=["pendulum_joint"]
        )
        out[law] = ratio(COMPUTE, RNEA, number, repeat, namespace(controller, robot, x))
    return out


DISCRETIZATIONS = {
    "explicit": {},
    "implicit": {"discretization": "implicit"},
    "implicit + TDE": {"discretization": "implicit", "estimator": "tde"},
}


def discretized(
    robot_name="panda", laws=("theorem2", "barrier"), number=2000, repeat=15, backends=("python",)
) -> dict:
    """``{(law, discretization, backend): Ratio}``: compute() over rnea, every input and dt."""
    robot = tsmc.load_robot(robot_name)
    table = {}
    for law in laws:
        for name, options in DISCRETIZATIONS.items():
            for backend in backends:
                controller = tsmc.TSMCController(robot, law, backend=backend, **options)
                table[law, name, backend] = ratio(
                    COMPUTE, RNEA, number, repeat, namespace(controller, robot)
                )
    return table


DRIVES = {
    "implicit + TDE": {},
    "+ effort limits (saturate=True)": {"saturate": True},
    "+ rate limit 1000 N m/s": {"saturate": True, "rate_limit": 1000.0},
    "+ delay=1 (panda-hardware's controller)": {
        "saturate": True,
        "rate_limit": 1000.0,
        "delay": 1,
    },
}
"""The controller options :func:`drives` adds one by one to implicit + TDE (issue 24)."""


def drives(
    robot_name="panda", laws=("theorem2", "barrier"), number=2000, repeat=15, backend="numba"
) -> dict:
    """``{(law, options, held): Ratio}``: compute() with effort, rate limits and delay over rnea.

    ``held`` False: the command is within the limits (a state the controller tracks, as it is
    most of the time on panda-hardware); True: held at a limit on every call (the same state
    again and again: TDE's estimate grows every period until the rate limit holds it), which
    adds the solve of M Δv = Δu that tells the step what was applied.
    """
    robot = tsmc.load_robot(robot_name)
    table = {}
    for law in laws:
        for name, options in DRIVES.items():
            for held in (False, True):
                controller = tsmc.TSMCController(
                    robot, law, backend=backend, discretization="implicit", estimator="tde",
                    **options,
                )  # fmt: skip
                ns = namespace(controller, robot)
                if not held:  # far from any limit: a tiny error about a resting reference
                    ns["q"], ns["dq"] = ns["qd"].copy(), ns["dqd"].copy()
                    controller.effort_limit = np.full(controller.n_inputs, 1e9)
                    if "rate_limit" in options:
                        controller.rate_limit = 1e12
                table[law, name, held] = ratio(COMPUTE, RNEA, number, repeat, ns)
    return table


SENSING = {
    "implicit, no estimator": {},
    "implicit + TDE": {"estimator": "tde"},
    "implicit + ESO, order 3": {"estimator": "eso", "eso_order": 3},
    "implicit + ESO, order 4 (default)": {"estimator": "eso"},
    "implicit + Levant differentiator": {"velocity_filter": "levant"},
}
"""The estimators :func:`sensing` measures (issue 25), each with the implicit law."""


def velocity_free(options: dict) -> bool:
    """Whether a controller with these options runs on q alone (its estimator's velocity)."""
    return options.get("estimator") == "eso" or "velocity_filter" in options


def sensing(
    robot_name="panda", laws=("theorem2", "barrier"), number=2000, repeat=15, backend="numba"
) -> dict:
    """``{(law, estimator, form): Ratio}``: compute() with each estimator, over rnea.

    ``form`` is ``"q, dq"`` (every input given) or ``"q, None"`` (no velocity: the ESO's and
    the differentiator's own estimate), the call a loop without a velocity sensor makes.
    """
    robot = tsmc.load_robot(robot_name)
    table = {}
    for law in laws:
        for name, options in SENSING.items():
            forms = ("q, dq", "q, None") if velocity_free(options) else ("q, dq",)
            for form in forms:
                controller = tsmc.TSMCController(
                    robot, law, backend=backend, discretization="implicit", **options
                )
                call = COMPUTE if form == "q, dq" else COMPUTE.replace("q, dq,", "q, None,")
                table[law, name, form] = ratio(
                    call, RNEA, number, repeat, namespace(controller, robot)
                )
    return table


TASK_COMPUTE = "controller.compute(q, dq, xd, dxd, ddxd, dt)"
"""The task-space call: the measured state and the frame's target, velocity, acceleration."""

READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
"""The panda's ready configuration (its hand's pose task well conditioned, σ_min 0.22)."""


def task_space(
    laws=("theorem2", "barrier"), number=2000, repeat=15, backend="numba"
) -> dict[tuple[str, str], Ratio]:
    """``{(law, kind): Ratio}``: TaskSpaceController.compute() on the panda, over one rnea.

    The panda with its fingers locked, the hand's position or pose, implicit + TDE (issue 27's
    target: at most 6x one rnea for a pose task).
    """
    robot = tsmc.load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
    table = {}
    for law in laws:
        for kind in ("position", "pose"):
            task = tsmc.FrameTask(robot, kind=kind)
            controller = tsmc.TaskSpaceController(
                robot, task, law, discretization="implicit", estimator="tde", backend=backend
            )
            dim = task.dim
            target = task.placement(READY) if kind == "pose" else task.position(READY)
            x = (READY, np.full(robot.nv, 0.1), READY, np.zeros(robot.nv), np.zeros(robot.nv))
            names = namespace(controller, robot, x)
            names.update(xd=target, dxd=np.full(dim, 0.01), ddxd=np.zeros(dim))
            table[law, kind] = ratio(TASK_COMPUTE, RNEA, number, repeat, names)
    return table


TASK_PIECES = {
    "the target checked (`as_pose`)": "as_pose(xd)",
    "forward kinematics, J and J̇q̇ (three Pinocchio calls)": "task.kinematics(q, dq)",
    "the pose error (`log3`)": "task.error_at(R, p, target)",
    "ė's J q̇": "J @ dq",
    "the law's step (compiled)": "controller._step.run(e, Jdq, zero, dxd, ddxd, dt)",
    "the posture's PD": "kp * (rest - q) - kd * dq",
    "the damped inverse and the null space (compiled)": "controller._resolved(J, w, qdd0)",
    "the inverse dynamics (`pin.rnea`)": "controller.actuation.rnea(q, dq, qdd0)",
    "the known joint friction": "controller._friction_torque(dq, J, dxd)",
    "the inputs checked (q, dq, ẋ_d, ẍ_d)": (
        "vector('q', q, 7); vector('dq', dq, 7); controller._rate('dxd', dxd); "
        "controller._rate('ddxd', ddxd)"
    ),
    "the limits' pass": "controller._step.finish(u, controller._limits, 0, dt)",
    "the whole `compute()`": TASK_COMPUTE,
}
"""The pieces of one TaskSpaceController.compute() of a pose task, each timed on its own."""


def task_space_pieces(number=2000, repeat=15, backend="numba") -> dict[str, Ratio]:
    """``{piece: Ratio}``: each piece of a pose task's compute() over one rnea (the panda).

    Why the whole call is not within 6x one rnea: what each piece costs from Python.
    """
    from tsmc.control.controller import _vector
    from tsmc.control.task import as_pose

    robot = tsmc.load_robot("panda", locked=["panda_finger_joint1", "panda_finger_joint2"])
    task = tsmc.FrameTask(robot, kind="pose")
    controller = tsmc.TaskSpaceController(
        robot, task, "theorem2", discretization="implicit", estimator="tde", backend=backend
    )
    dq = np.full(robot.nv, 0.1)
    x = (READY, dq, READY, np.zeros(robot.nv), np.zeros(robot.nv))
    names = namespace(controller, robot, x)
    target = task.placement(READY)
    R, p, J, drift = task.kinematics(READY, dq)
    names.update(
        xd=target, dxd=np.full(6, 0.01), ddxd=np.zeros(6), task=task, as_pose=as_pose,
        target=target, R=R, p=p, J=J, e=task.error_at(R, p, target), Jdq=J @ dq,
        zero=np.zeros(6), w=-drift, qdd0=np.zeros(robot.nv), rest=READY.copy(), kp=25.0,
        kd=10.0, vector=_vector, u=np.zeros(robot.nv),
    )  # fmt: skip
    controller.compute(READY, dq, target)  # (the posture taken, the kernels compiled)
    return {piece: ratio(call, RNEA, number, repeat, names) for piece, call in TASK_PIECES.items()}


POOL = 64
"""States a ``"new state every call"`` round cycles through."""

CALL_FORMS = {
    "every input, `dt` a float": (COMPUTE, RNEA),
    "`dt` a numpy float (`np.float64`)": (COMPUTE, RNEA),
    "`dt` omitted (the controller's)": ("controller.compute(q, dq, qd, dqd, ddqd)", RNEA),
    f"a new state every call (a pool of {POOL})": (
        "x = next(states); controller.compute(x[0], x[1], x[2], x[3], x[4], dt)",
        "x = next(states); pin.rnea(model, data, x[0], x[1], x[5])",
    ),
    "read-only input arrays": (COMPUTE, RNEA),
    "both wrapped in lambdas (the benchmark before issue 11)": (None, None),
}
"""Forms of the call :func:`call_forms` measures: ``{name: (compute side, rnea side)}``."""


def call_forms(
    robot_name="panda", laws=("theorem2", "barrier"), number=4000, repeat=21, backend="numba"
) -> dict:
    """``{(law, form): Ratio}``: compute() over rnea in each form of :data:`CALL_FORMS`.

    Issue 11's measurement is the first form: interleaved rounds of 4000 direct calls.
    """
    robot = tsmc.load_robot(robot_name)
    rng = np.random.default_rng(1)
    pool = [(*state(robot, seed), rng.uniform(-1, 1, robot.nv)) for seed in range(POOL)]
    table = {}
    for law in laws:
        for form, (a, b) in CALL_FORMS.items():
            controller = tsmc.TSMCController(robot, law, backend=backend)
            ns = namespace(controller, robot)
            if form.startswith("`dt` a numpy"):
                ns["dt"] = np.float64(ns["dt"])
            elif form.startswith("a new state"):
                ns["states"] = itertools.cycle(pool)
            elif form.startswith("read-only"):
                for key in ("q", "dq", "qd", "dqd", "ddqd", "a"):
                    ns[key] = ns[key].copy()
                    ns[key].flags.writeable = False
            if a is None:  # the former form: lambdas with the arguments bound as a tuple
                x = tuple(ns[k] for k in ("q", "dq", "qd", "dqd", "ddqd", "dt"))
                m, d, r = ns["model"], ns["data"], (ns["q"], ns["dq"], ns["a"])
                a = lambda c=controller, x=x: c.compute(*x)  # noqa: E731
                b = lambda m=m, d=d, x=r: pin.rnea(m, d, *x)  # noqa: E731
            table[law, form] = ratio(a, b, number, repeat, ns)
    return table
