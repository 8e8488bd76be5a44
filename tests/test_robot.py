"""tsmc.load_robot: every kind of source, the facts a Robot reports, and every bad input."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tsmc
from robots import TWO_LINK_CONTINUOUS as TWO_LINK
from tsmc import (
    FloatingBaseError,
    InvalidModelError,
    RobotNotFoundError,
    TsmcError,
    URDFError,
    URDFFileNotFoundError,
    URDFWarning,
    load_robot,
)

ROOT = Path(__file__).resolve().parents[1]

ARMS = ["ur5", "ur10", "panda", "kinova", "talos_arm", "z1", "xarm7"]


def test_urdf_string_gives_model_with_declared_friction_and_limits():
    robot = load_robot(TWO_LINK)
    assert robot.name == "two_link"
    assert robot.source == "<URDF string>"
    assert (robot.nq, robot.nv) == (3, 2)  # the continuous joint has (cos, sin)
    assert robot.joint_names == ("j1", "j2")
    np.testing.assert_array_equal(robot.damping, [0.7, 0.2])
    np.testing.assert_array_equal(robot.friction, [1.5, 0.0])
    np.testing.assert_array_equal(robot.effort_limit, [30.0, 10.0])
    np.testing.assert_array_equal(robot.velocity_limit, [3.0, 4.0])
    np.testing.assert_array_equal(robot.armature, [0.0, 0.0])
    assert robot.lower_limits[0] == -2.0 and robot.upper_limits[0] == 2.0


def test_urdf_file_and_string_give_the_same_dynamics(tmp_path):
    path = tmp_path / "two_link.urdf"
    path.write_text(TWO_LINK)
    from_file = load_robot(path)
    from_text = load_robot(TWO_LINK)
    from_str_path = load_robot(str(path))
    assert from_file.source == str(path) == from_str_path.source
    assert from_file.package_dirs[0] == str(tmp_path.resolve())
    q = from_file.random_configuration(np.random.default_rng(0))
    m_file = pin.crba(from_file.model, from_file.data(), q)
    m_text = pin.crba(from_text.model, from_text.data(), q)
    np.testing.assert_array_equal(m_file, m_text)


def test_inertia_of_two_link_matches_hand_computation():
    """M11 at q2 = 0: I1 + m1 0.5² + I2 + m2 (1 + 0.25)² about the first axis."""
    robot = load_robot(TWO_LINK)
    q = robot.neutral()
    M = pin.crba(robot.model, robot.data(), q)
    expected_m11 = 0.2 + 2 * 0.25 + 0.1 + 1 * 1.25**2
    assert M[0, 0] == pytest.approx(expected_m11, abs=1e-12)
    assert M[1, 1] == pytest.approx(0.1 + 1 * 0.25**2, abs=1e-12)


def test_pin_model_is_accepted_and_copied():
    model = pin.buildModelFromXML(TWO_LINK)
    robot = load_robot(model)
    assert robot.source == "<pin.Model>"
    assert robot.nv == 2
    assert robot.model is not model
    assert load_robot(robot) is robot


def test_armature_is_written_into_the_model_whatever_the_source():
    base = load_robot(TWO_LINK)
    robot = load_robot(TWO_LINK, armature=[0.3, 0.1])
    np.testing.assert_array_equal(robot.armature, [0.3, 0.1])
    q = robot.neutral()
    diff = pin.crba(robot.model, robot.data(), q) - pin.crba(base.model, base.data(), q)
    np.testing.assert_allclose(np.diag(diff), [0.3, 0.1], atol=1e-12)
    np.testing.assert_array_equal(base.armature, [0.0, 0.0])  # the original is untouched
    with pytest.raises(ValueError, match="armature"):
        load_robot(TWO_LINK, armature=-1.0)


@pytest.mark.parametrize("name", ["mobayen2021_3dof", "mobayen2021_pendulum"])
def test_reference_robots_load_by_name(name):
    robot = load_robot(name)
    assert robot.name == name
    assert robot.source == f"tsmc:{name}"
    assert robot.urdf is not None and f'name="{name}"' in robot.urdf
    assert robot.nq == robot.nv == (3 if name.endswith("3dof") else 2)


@pytest.mark.parametrize("name", ARMS)
def test_example_robot_data_arms_load_by_name(name):
    robot = load_robot(name)
    assert robot.name == name
    assert robot.source == f"example-robot-data:{name}"
    assert robot.nv >= 6
    assert any(Path(d, "example-robot-data").is_dir() for d in robot.package_dirs)
    q = robot.random_configuration(np.random.default_rng(1))
    assert np.all(q >= robot.lower_limits - 1e-12) or robot.nq != robot.nv
    tau = pin.rnea(robot.model, robot.data(), q, np.zeros(robot.nv), np.zeros(robot.nv))
    assert np.all(np.isfinite(tau)) and np.linalg.norm(tau) > 0  # gravity acts on the arm


def test_kinova_continuous_joints_make_nq_differ_from_nv():
    robot = load_robot("kinova")
    assert (robot.nq, robot.nv) == (9, 6)
    assert "(continuous)" in str(robot)


def test_panda_mimic_finger_is_reported_and_loaded_independent():
    robot = load_robot("panda")
    assert robot.mimic_joints == {"panda_finger_joint2": ("panda_finger_joint1", 1.0, 0.0)}
    assert robot.nv == 9
    q, v = robot.neutral(), np.zeros(robot.nv)
    ddq = pin.aba(robot.model, robot.data(), q, v, np.zeros(robot.nv))  # aba works
    assert np.all(np.isfinite(ddq))


def test_ur3_is_the_ur3_not_the_ur5():
    """example-robot-data's own "ur3" loader loads ur5_robot.urdf; tsmc loads the UR3."""
    ur3, ur5 = load_robot("ur3"), load_robot("ur5")
    mass = [sum(i.mass for i in r.model.inertias) for r in (ur3, ur5)]
    assert mass[0] < mass[1] - 5.0  # UR3 ~ 11 kg of links, UR5 ~ 18 kg


def test_summary_is_one_line_with_name_dimensions_and_limits():
    text = str(load_robot("panda"))
    assert "\n" not in text
    assert text.startswith("Robot 'panda': nq=9, nv=9, joints: panda_joint1 [-2.9, 2.9]")


def test_available_robots_lists_reference_and_fixed_base_arms_only():
    names = tsmc.available_robots()
    assert list(names)[:2] == ["mobayen2021_3dof", "mobayen2021_pendulum"]
    for arm in [*ARMS, "ur3", "so100"]:
        assert arm in names
    for floating in ["talos", "anymal", "solo12", "go1"]:
        assert floating not in names


def test_random_configuration_is_inside_the_limits_and_seeded():
    robot = load_robot("panda")
    a = robot.random_configuration(np.random.default_rng(7))
    b = robot.random_configuration(np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    assert np.all(a >= robot.lower_limits) and np.all(a <= robot.upper_limits)


def test_readme_one_liner_prints_a_summary():
    out = subprocess.run(
        [sys.executable, "-c", "import tsmc; r = tsmc.load_robot('panda'); print(r)"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.startswith("Robot 'panda': nq=9, nv=9")
    assert out.stderr == ""


# --- bad input --------------------------------------------------------------------------------

MISSING_PARENT = TWO_LINK.replace('<parent link="l1"/>', "")
NEGATIVE_MASS = TWO_LINK.replace('<mass value="1"/>', '<mass value="-1"/>')
NEGATIVE_INERTIA = TWO_LINK.replace('iyy="0.1"', 'iyy="-0.1"')
BAD_MASS = TWO_LINK.replace('<mass value="1"/>', '<mass value="heavy"/>')
FLOATING = TWO_LINK.replace('type="revolute"', 'type="floating"')
NO_JOINTS = '<robot name="rock"><link name="rock"/></robot>'
NO_LIMIT_RANGE = TWO_LINK.replace('lower="-2" upper="2" ', "")


@pytest.mark.parametrize(
    ("source", "error", "fragment"),
    [
        (MISSING_PARENT, URDFError, "Joint [j2] is missing a parent"),
        (TWO_LINK[: len(TWO_LINK) // 2], URDFError, "not well-formed XML"),
        ("<config><a/></config>", URDFError, "root element is <config>, expected <robot>"),
        ("   ", URDFError, "empty string"),
        (NEGATIVE_MASS, URDFError, "link 'l2' has mass -1 kg"),
        (NEGATIVE_INERTIA, URDFError, "link 'l2' has iyy = -0.1"),
        (BAD_MASS, URDFError, "<mass value> is 'heavy', not a number"),
        (FLOATING, FloatingBaseError, "joint 'j1' is of type 'floating'"),
        (NO_JOINTS, InvalidModelError, "no movable joint"),
        ("not_a_robot", RobotNotFoundError, "unknown robot 'not_a_robot'; available robots:"),
        ("talos", FloatingBaseError, "'talos' is a floating-base robot"),
        ("/nonexistent/arm.urdf", URDFFileNotFoundError, "URDF file not found"),
        ("arm.urdf", URDFFileNotFoundError, "URDF file not found: arm.urdf"),
    ],
)
def test_bad_source_raises_a_tsmc_error_that_says_what_and_where(source, error, fragment):
    with pytest.raises(error) as info:
        load_robot(source)
    assert fragment in str(info.value)
    assert isinstance(info.value, TsmcError)


def test_unknown_robot_error_lists_the_valid_names():
    with pytest.raises(RobotNotFoundError) as info:
        load_robot("pandaa")
    assert "panda" in info.value.available
    assert "mobayen2021_3dof" in str(info.value)


def test_malformed_urdf_file_names_the_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text(MISSING_PARENT)
    with pytest.raises(URDFError, match=r"broken\.urdf.*missing a parent"):
        load_robot(path)


def test_binary_and_directory_sources_are_refused(tmp_path):
    binary = tmp_path / "arm.urdf"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(URDFError, match="not a text file"):
        load_robot(binary)
    with pytest.raises(URDFError, match="directory"):
        load_robot(tmp_path)


def test_floating_base_pin_model_is_refused():
    model = pin.buildModelFromXML(TWO_LINK, pin.JointModelFreeFlyer())
    with pytest.raises(FloatingBaseError, match="JointModelFreeFlyer"):
        load_robot(model)


def test_negative_mass_pin_model_is_refused():
    model = pin.buildModelFromXML(TWO_LINK)
    model.inertias[2].mass = -3.0
    with pytest.raises(InvalidModelError, match=r"mass -3\.0"):
        load_robot(model)


def test_wrong_source_type_is_a_type_error():
    with pytest.raises(TypeError, match="source: expected a URDF path"):
        load_robot(42)  # type: ignore[arg-type]


def test_limit_without_range_warns_and_keeps_urdf_default():
    with pytest.warns(URDFWarning, match="joint 'j1' has a <limit> without lower and upper"):
        robot = load_robot(NO_LIMIT_RANGE)
    assert robot.lower_limits[0] == 0.0 and robot.upper_limits[0] == 0.0


def test_valid_urdf_loads_without_any_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_robot(TWO_LINK)
        load_robot("mobayen2021_3dof")


def test_reference_urdfs_are_found_from_a_source_checkout(monkeypatch):
    """Regression: the URDFs were looked up only as the installed `tsmc.urdf` package.

    `python -m tsmc run` at the repository root after a non-editable install imports tsmc
    from the checkout, which has no `tsmc.urdf`: ModuleNotFoundError.
    """
    import tsmc.robot as robot_module

    def no_package_data(name):
        raise ModuleNotFoundError(f"No module named {name!r}")

    monkeypatch.setattr(robot_module.resources, "files", no_package_data)
    assert robot_module.reference_urdf_dir() == ROOT / "urdf"
    assert load_robot("mobayen2021_3dof").nv == 3


# --- a singular inertia matrix (links without mass or inertia) -------------------------------

DATA = Path(__file__).resolve().parent / "data"
MASSLESS_WRIST = DATA / "arm3_massless_wrist.urdf"  # the wrist link has no <inertial>
TINY_WRIST = DATA / "arm3_tiny_wrist.urdf"  # its wrist: 1e-9 kg, 1e-12 kg m² (placeholders)
MASSLESS_FOREARM = DATA / "arm3_massless_forearm.urdf"  # a massless link with a massive child
COAXIAL = DATA / "arm3_coaxial_massless.urdf"  # a massless link between two coaxial joints


def test_a_link_without_inertia_is_refused_naming_the_joint_the_link_and_the_eigenvalue():
    """Regression: such a URDF loaded silently (issue 11).

    compute() then gave no torque for the joint, and simulate died with numpy's bare
    LinAlgError.
    """
    with pytest.raises(tsmc.SingularInertiaError) as info:
        load_robot(MASSLESS_WRIST)
    error = info.value
    assert isinstance(error, InvalidModelError) and isinstance(error, TsmcError)
    assert error.joints == ("wrist_joint",) and error.links == ("wrist",)
    assert error.smallest == pytest.approx(0.0, abs=1e-15)
    model = pin.buildModelFromUrdf(str(MASSLESS_WRIST))
    M = pin.crba(model, model.createData(), np.zeros(3))
    assert error.largest == pytest.approx(np.linalg.eigvalsh(np.triu(M) + np.triu(M, 1).T)[-1])
    message = str(error)
    assert message.startswith(f"{MASSLESS_WRIST}: the joint-space inertia matrix M is singular")
    for fragment in (
        "at the neutral configuration",
        "smallest eigenvalue is 0 against a largest of 0.0457",
        "'wrist_joint'",
        "links of (almost) no mass that they move: wrist (0 kg)",
        "<inertial>",
        "armature=",
        "allow_singular=True",
    ):
        assert fragment in message, fragment


def test_a_placeholder_inertia_is_refused_with_its_eigenvalue():
    # The wrist presents I + m d² = 1e-12 + 1e-9 · 0.05² = 3.5e-12 kg m² about its joint:
    # 7.6e-11 times the arm's largest eigenvalue (0.046), below the threshold of 1e-10.
    with pytest.raises(tsmc.SingularInertiaError) as info:
        load_robot(TINY_WRIST)
    assert info.value.smallest == pytest.approx(3.5e-12, rel=0.01)
    assert info.value.smallest / info.value.largest < tsmc.robot.SINGULAR_INERTIA_RTOL
    assert info.value.links == ("wrist",) and "wrist (1e-09 kg)" in str(info.value)


def test_a_singular_m_without_a_zero_row_is_found_and_both_joints_named():
    """A massless link between coaxial joints: M has no zero row, yet it is singular.

    Turning the elbow against the roll moves nothing with inertia: M's smallest eigenvalue is
    of rounding size, and its eigenvector moves both joints.
    """
    with pytest.raises(tsmc.SingularInertiaError) as info:
        load_robot(COAXIAL)
    error = info.value
    assert error.smallest / error.largest < 1e-15  # measured 1.4e-17
    assert error.joints == ("elbow", "roll") and error.links == ("collar",)
    assert "links of (almost) no mass that they move: collar (0 kg)" in str(error)


def test_a_massless_link_whose_child_has_mass_loads_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot(MASSLESS_FOREARM)
    assert robot.model.inertias[2].mass == 0.0  # the forearm's own body


def test_allow_singular_loads_with_a_warning_and_the_controller_commands_nothing_there():
    with pytest.warns(tsmc.TsmcWarning, match=r"'wrist_joint'.*Loaded anyway") as record:
        robot = load_robot(MASSLESS_WRIST, allow_singular=True)
    assert "pass allow_singular=True" not in str(record[0].message)
    assert record[0].filename == __file__  # attributed to the caller
    controller = tsmc.TSMCController(robot, "theorem2")
    tau = controller.compute(np.array([0.1, 0.2, 0.3]), np.zeros(3), np.zeros(3))
    assert np.all(np.isfinite(tau)) and tau[2] == 0.0  # no inertia, no gravity: no torque
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_robot(robot) is robot  # checked (and warned) when it was loaded


def test_armature_makes_a_massless_link_loadable():
    robot = load_robot(MASSLESS_WRIST, armature=[0.0, 0.0, 0.01])
    M = pin.crba(robot.model, robot.data(), robot.neutral())
    assert M[2, 2] == pytest.approx(0.01)
    with pytest.warns(tsmc.TsmcWarning, match="Loaded anyway"):
        allowed = load_robot(MASSLESS_WRIST, allow_singular=True)
    with pytest.raises(tsmc.SingularInertiaError):
        load_robot(allowed, armature=0.0)  # a new model is checked again


def test_a_singular_pin_model_is_refused_too():
    model = pin.buildModelFromUrdf(str(MASSLESS_WRIST))
    with pytest.raises(tsmc.SingularInertiaError, match=r"<pin\.Model>: the joint-space"):
        load_robot(model)
    with pytest.raises(tsmc.SingularInertiaError):
        tsmc.TSMCController(model)


def test_every_tiny_test_robot_and_reference_robot_is_regular():
    from robots import TINY

    for urdf in TINY.values():
        tsmc.robot.check_inertia(load_robot(urdf).model)
    for name in tsmc.REFERENCE_ROBOTS:
        tsmc.robot.check_inertia(load_robot(name).model)


def test_only_example_robot_data_robots_with_massless_links_are_refused():
    """The threshold (1e-10 of M's largest eigenvalue) refuses no real model.

    example-robot-data's arms, hands and mobile manipulators reach 1.3e-7 (tiago_pro); what is
    refused must be exactly singular, with a link of zero mass (bravo7_gripper's fingers).
    """
    refused = {}
    for name in tsmc.available_robots():
        try:
            load_robot(name)
        except tsmc.SingularInertiaError as exc:
            refused[name] = exc
    for name, exc in refused.items():
        assert exc.smallest <= 1e-14 * exc.largest, name
        with pytest.warns(tsmc.TsmcWarning, match="Loaded anyway"):
            model = load_robot(name, allow_singular=True).model
        assert any(model.inertias[j].mass == 0.0 for j in range(1, model.njoints)), name
    assert set(refused) <= {"bravo7_gripper"}  # the release installed here has this one


# --- where package:// meshes resolve ------------------------------------------------------------


def _mesh_path(robot: tsmc.Robot) -> Path:
    """Where Pinocchio finds the robot's (one) visual mesh, searching robot.package_dirs only."""
    geom = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf, pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs)
    )
    return Path(geom.geometryObjects[0].meshPath).resolve()


def _arm_with_mesh(urdf: Path, uri: str, mesh: Path | None = None) -> Path:
    """Write the tiny arm whose visual is ``uri`` at ``urdf`` (and a mesh at ``mesh``)."""
    from robots import TETRAHEDRON_STL, mesh_arm

    urdf.parent.mkdir(parents=True, exist_ok=True)
    urdf.write_text(mesh_arm(uri))
    if mesh is not None:
        mesh.parent.mkdir(parents=True, exist_ok=True)
        mesh.write_text(TETRAHEDRON_STL)
    return urdf


@pytest.fixture
def no_ros_paths(monkeypatch):
    """No ROS environment: Pinocchio itself searches ROS_PACKAGE_PATH and AMENT_PREFIX_PATH."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


@pytest.mark.parametrize(
    ("urdf_at", "uri", "mesh_at"),
    [
        (
            "share/example-robot-data/robots/arm_description/urdf/arm.urdf",
            "package://example-robot-data/robots/arm_description/meshes/m.stl",
            "share/example-robot-data/robots/arm_description/meshes/m.stl",
        ),
        (
            "ws/src/arm_description/urdf/v2/arm.urdf",
            "package://arm_description/meshes/m.stl",
            "ws/src/arm_description/meshes/m.stl",
        ),
    ],
    ids=["an ancestor holds the package (example-robot-data)", "an ancestor is the package"],
)
def test_package_uris_resolve_through_every_ancestor_of_the_urdf(
    tmp_path, no_ros_paths, urdf_at, uri, mesh_at
):
    """Regression (issue 22): only the URDF's folder and its parent were searched.

    example-robot-data's UR5 loaded by path (share/example-robot-data/robots/ur_description/
    urdf/ur5_robot.urdf, meshes at package://example-robot-data/robots/...) lost its meshes:
    the folder that holds example-robot-data is four levels up.
    """
    robot = load_robot(_arm_with_mesh(tmp_path / urdf_at, uri, tmp_path / mesh_at))
    assert _mesh_path(robot) == (tmp_path / mesh_at).resolve()
    urdf = (tmp_path / urdf_at).resolve()
    assert robot.package_dirs[: len(urdf.parents)] == tuple(str(p) for p in urdf.parents)


def test_package_uris_resolve_through_ros_package_path_which_the_robot_keeps(
    tmp_path, monkeypatch, no_ros_paths
):
    mesh = tmp_path / "ros" / "arm_description" / "meshes" / "m.stl"
    urdf = _arm_with_mesh(
        tmp_path / "elsewhere" / "arm.urdf", "package://arm_description/meshes/m.stl", mesh
    )
    ros = os.pathsep.join([str(tmp_path / "nothing"), "", str(tmp_path / "ros")])
    monkeypatch.setenv("ROS_PACKAGE_PATH", ros)
    robot = load_robot(urdf)
    monkeypatch.delenv("ROS_PACKAGE_PATH")  # (Pinocchio reads it too): the robot kept it
    assert str(tmp_path / "ros") in robot.package_dirs
    assert str(tmp_path / "nothing") in robot.package_dirs
    assert _mesh_path(robot) == mesh.resolve()


def test_package_dirs_given_are_searched_first_and_extend_the_defaults(tmp_path, no_ros_paths):
    """The folders given go first, and the URDF's own ones still follow (they replaced them)."""
    uri = "package://arm_description/meshes/m.stl"
    project = tmp_path / "project" / "arm_description"
    urdf = _arm_with_mesh(project / "urdf" / "arm.urdf", uri, project / "meshes" / "m.stl")
    mine = tmp_path / "mine" / "arm_description" / "meshes" / "m.stl"
    _arm_with_mesh(tmp_path / "mine" / "unused.urdf", uri, mine)
    robot = load_robot(urdf, package_dirs=[tmp_path / "mine"])
    assert robot.package_dirs[0] == str(tmp_path / "mine")
    assert _mesh_path(robot) == mine.resolve()  # the copy given wins
    elsewhere = load_robot(urdf, package_dirs=[tmp_path / "empty"])
    assert elsewhere.package_dirs[0] == str(tmp_path / "empty")
    assert _mesh_path(elsewhere) == (project / "meshes" / "m.stl").resolve()  # not replaced
    one = load_robot(urdf, package_dirs=str(tmp_path / "mine"))  # one folder, not characters
    assert one.package_dirs == robot.package_dirs


def test_robots_by_name_keep_their_meshes_and_take_package_dirs_first(tmp_path):
    robot = load_robot("ur5", package_dirs=[tmp_path])
    assert robot.package_dirs[0] == str(tmp_path)
    geom = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf, pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs)
    )
    assert all(Path(g.meshPath).is_file() for g in geom.geometryObjects)


@pytest.mark.parametrize(
    "prefix",
    ["package://example-robot-data/robots/ur_description/", "package://ur_description/"],
    ids=["from its share folder", "from its model folder"],
)
def test_a_urdf_string_finds_example_robot_data_meshes(no_ros_paths, prefix):
    """A URDF string has no ancestors: example-robot-data's folders are still searched."""
    text = load_robot("ur5").urdf.replace(
        "package://example-robot-data/robots/ur_description/", prefix
    )
    robot = load_robot(text)
    geom = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf, pin.GeometryType.COLLISION, package_dirs=list(robot.package_dirs)
    )
    meshes = [Path(g.meshPath) for g in geom.geometryObjects if g.meshPath.endswith(".stl")]
    assert len(meshes) == 7 and all(mesh.is_file() for mesh in meshes)
