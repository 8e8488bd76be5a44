"""write_snapshot: a self-contained meshcat replay, animated last, true to the trajectory."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import tsmc
import tsmc.snapshot
from tsmc import Scenario, load_robot, scenario, simulate
from tsmc.scenarios import robot_tracking
from tsmc.snapshot import (
    AUTO_VISUAL_LIMIT,
    GEOMETRY_CHOICES,
    SnapshotError,
    geometry_size,
    write_snapshot,
)
from tsmc.views import stl
from tsmc.views.scene import _ghost_configurations

# The shipped 3-DOF arm's links: URDF rgba 0.95 0.5 0.1.
ORANGE = 0xF27F19


def commands(html: str) -> list[dict]:
    """The meshcat commands of a snapshot, decoded, in the order the page runs them."""
    payloads = re.findall(r'tsmcCommand\("([A-Za-z0-9+/=]*)"\);', html)
    return [umsgpack.unpackb(base64.b64decode(p)) for p in payloads]


def objects(cmds: list[dict], root: str = "") -> dict[str, dict]:
    """The set_object commands by path (those under /meshcat/root if given)."""
    prefix = f"/meshcat/{root}/" if root else "/meshcat/"
    return {
        c["path"]: c for c in cmds if c["type"] == "set_object" and c["path"].startswith(prefix)
    }


def tracks(cmds: list[dict]) -> dict[str, dict]:
    """The animation, path -> {"fps", "times", "position": (F, 3), "quaternion": (F, 4)}."""
    (animation,) = [c for c in cmds if c["type"] == "set_animation"]
    out = {}
    for entry in animation["animations"]:
        clip = entry["clip"]
        item = {"fps": clip["fps"]}
        for track in clip["tracks"]:
            item["times"] = [k["time"] for k in track["keys"]]
            item[track["name"].lstrip(".")] = np.array([k["value"] for k in track["keys"]])
        out[entry["path"]] = item
    return out


def rotation(js_quaternion) -> np.ndarray:
    x, y, z, w = js_quaternion
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


@pytest.fixture(scope="module")
def arm_result():
    """One second of the paper's Example 1 under the barrier law."""
    return simulate(scenario("paper-3dof"), "barrier", duration=1.0)


@pytest.fixture(scope="module")
def arm_html(arm_result, tmp_path_factory):
    path = tmp_path_factory.mktemp("snap") / "snapshot.html"
    assert write_snapshot(arm_result, path) == path
    return path.read_text()


@pytest.fixture(scope="module")
def bare_robot():
    """A two-link arm given as a pin.Model: no URDF, no geometry."""
    model = pin.Model()
    inertia = pin.Inertia(1.0, np.array([0.25, 0.0, 0.0]), np.diag([0.01, 0.05, 0.05]))
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, 0.2])), "j1")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.5, 0, 0])), "j2")
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    return load_robot(model)


@pytest.fixture(scope="module")
def bare_result(bare_robot):
    sc = Scenario(name="bare", robot=bare_robot, q0=np.array([0.3, -0.2]), duration=0.5)
    return simulate(sc, "theorem2")


# --- a self-contained file, animated last ---------------------------------------------------


def test_snapshot_loads_no_resource_from_the_network(arm_html):
    assert re.search(r"<script[^>]*\bsrc\s*=", arm_html) is None
    assert re.search(r"<link\b", arm_html) is None
    assert re.search(r"""\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", arm_html) is None
    assert re.search(r"""url\(\s*["']?\s*(?:https?:)?//""", arm_html) is None
    assert "@import" not in arm_html
    # The only absolute URL is the XHTML namespace name inside the viewer's code.
    assert set(re.findall(r"https?://[^\s\"'<>)]*", arm_html)) <= {"http://www.w3.org/1999/xhtml"}


def test_snapshot_embeds_the_meshcat_viewer_javascript(arm_html):
    import meshcat

    viewer = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    assert viewer.replace("</script>", "<\\/script>") in arm_html
    assert "new MeshCat.Viewer(" in arm_html


def test_animation_is_the_single_last_command_after_every_object(arm_html):
    types = [c["type"] for c in commands(arm_html)]
    assert types.count("set_animation") == 1
    assert types[-1] == "set_animation"
    last_object = max(i for i, t in enumerate(types) if t == "set_object")
    assert last_object < len(types) - 1
    assert types.count("set_object") >= 7  # the arm's visuals (and the ghost's, and traces)


def test_every_drawn_robot_object_is_animated(arm_html):
    cmds = commands(arm_html)
    drawn = set(objects(cmds, "robot")) | set(objects(cmds, "reference"))
    assert len(drawn) == 14  # 7 visuals each: base, and a bar and a motor per link
    assert set(tracks(cmds)) == drawn


def test_animation_is_played_and_repeated(arm_html):
    animation = commands(arm_html)[-1]
    assert animation["options"]["play"] is True
    assert animation["options"]["repetitions"] > 1


# --- the animation follows the trajectory ---------------------------------------------------


@pytest.mark.parametrize("fps", [30.0, 12.0])
def test_animation_has_one_frame_per_frame_period_of_simulated_time(arm_result, tmp_path, fps):
    path = write_snapshot(arm_result, tmp_path / "s.html", fps=fps, geometry="collision")
    n_frames = int(np.floor(arm_result.t[-1] * fps)) + 1  # t[-1] = 0.999 s
    assert n_frames == (30 if fps == 30 else 12)
    for item in tracks(commands(path.read_text())).values():
        assert item["fps"] == fps
        assert item["times"] == list(range(n_frames))
        assert item["position"].shape == (n_frames, 3)
        assert item["quaternion"].shape == (n_frames, 4)


def _placements(robot, q_all, name):
    """Placements (oMg) of the visual geometry ``name`` at every configuration of q_all."""
    geom = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf, pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs)
    )
    data, gdata = robot.model.createData(), geom.createData()
    gid = geom.getGeometryId(name)
    out = []
    for q in q_all:
        pin.forwardKinematics(robot.model, data, q)
        pin.updateGeometryPlacements(robot.model, data, geom, gdata)
        out.append(gdata.oMg[gid].copy())
    return out


@pytest.mark.parametrize(("actor", "trajectory"), [("robot", "q"), ("reference", "qd")])
def test_animated_link_follows_forward_kinematics_at_the_frame_times(
    arm_result, arm_html, actor, trajectory
):
    """The tip link of the arm (and of the ghost) is where FK puts it at t = k / fps."""
    robot = load_robot("mobayen2021_3dof")
    item = tracks(commands(arm_html))[f"/meshcat/{actor}/visuals/link3_0"]
    fps, rate = item["fps"], arm_result.control_rate
    q_all = getattr(arm_result, trajectory)
    placements = _placements(robot, q_all, "link3_0")
    for k in item["times"]:
        # the sample at the frame's time (within one control period)
        near = np.flatnonzero(np.abs(arm_result.t - k / fps) <= 1.0 / rate + 1e-12)
        errors = [
            np.linalg.norm(placements[i].translation - item["position"][k])
            + np.linalg.norm(placements[i].rotation - rotation(item["quaternion"][k]))
            for i in near
        ]
        assert min(errors) < 1e-9, (k, min(errors))
    # and it moves: the tip link travels over the second
    assert np.ptp(item["position"], axis=0).max() > 0.1


def test_animated_link_is_not_frozen_at_the_initial_pose(arm_result, arm_html):
    item = tracks(commands(arm_html))["/meshcat/robot/visuals/link3_0"]
    robot = load_robot("mobayen2021_3dof")
    (initial,) = _placements(robot, arm_result.q[:1], "link3_0")
    assert np.linalg.norm(item["position"][-1] - initial.translation) > 0.1


# --- geometry choices -----------------------------------------------------------------------


def _caption_geometry(html: str) -> str:
    return re.search(r"geometry: (\w+)", html).group(1)


@pytest.mark.parametrize(
    ("geometry", "n_drawn", "kind"),
    [("visual", 7, "BoxGeometry"), ("collision", 3, "BoxGeometry")],
)
def test_visual_and_collision_draw_their_own_urdf_geometry(
    arm_result, tmp_path, geometry, n_drawn, kind
):
    html = write_snapshot(arm_result, tmp_path / "s.html", geometry=geometry).read_text()
    cmds = commands(html)
    drawn = objects(cmds, "robot")
    assert len(drawn) == n_drawn  # visual: base, bars and motors; collision: the three bars
    assert all(p.startswith("/meshcat/robot/visuals/") for p in drawn)
    kinds = {c["object"]["geometries"][0]["type"] for c in drawn.values()}
    assert kind in kinds and ("CylinderGeometry" in kinds) == (geometry == "visual")
    assert _caption_geometry(html) == geometry


def test_visual_geometry_keeps_the_urdf_colours_and_the_ghost_is_translucent(arm_html):
    cmds = commands(arm_html)
    bar = objects(cmds, "robot")["/meshcat/robot/visuals/link1_0"]["object"]["materials"][0]
    assert bar["color"] == ORANGE
    ghost = objects(cmds, "reference")["/meshcat/reference/visuals/link1_0"]
    material = ghost["object"]["materials"][0]
    assert material["color"] != ORANGE
    assert material["transparent"] and material["opacity"] == pytest.approx(0.3)


def test_skeleton_draws_a_sphere_per_joint_and_a_bar_per_link(arm_result, tmp_path):
    html = write_snapshot(arm_result, tmp_path / "s.html", geometry="skeleton").read_text()
    cmds = commands(html)
    drawn = objects(cmds, "robot")
    kinds = [c["object"]["geometries"][0]["type"] for c in drawn.values()]
    spheres, bars = kinds.count("SphereGeometry"), kinds.count("CylinderGeometry")
    assert spheres == 4 and bars == 3  # universe + 3 joints, 3 links
    assert len(drawn) == 7
    assert _caption_geometry(html) == "skeleton"
    assert set(tracks(cmds)) == set(drawn) | set(objects(cmds, "reference"))


def test_skeleton_of_a_robot_without_urdf_follows_its_joints(bare_robot, bare_result, tmp_path):
    assert bare_robot.urdf is None and bare_result.ok
    path = write_snapshot(bare_result, tmp_path / "s.html", robot=bare_robot, geometry="skeleton")
    item = tracks(commands(path.read_text()))
    model, data = bare_robot.model, bare_robot.model.createData()
    joint2 = item["/meshcat/robot/joint2"]
    for k in joint2["times"]:
        i = int(np.searchsorted(bare_result.t, k / joint2["fps"]))
        pin.forwardKinematics(model, data, bare_result.q[i])
        np.testing.assert_allclose(joint2["position"][k], data.oMi[2].translation, atol=1e-12)
        # the bar of link 2 runs from joint 1 to joint 2: its centre is their midpoint
        middle = (data.oMi[1].translation + data.oMi[2].translation) / 2
        np.testing.assert_allclose(item["/meshcat/robot/link2"]["position"][k], middle, atol=1e-12)
        # and it is along the segment (the cylinder's axis is its y axis)
        axis = rotation(item["/meshcat/robot/link2"]["quaternion"][k])[:, 1]
        segment = data.oMi[2].translation - data.oMi[1].translation
        assert abs(axis @ segment) == pytest.approx(np.linalg.norm(segment), abs=1e-9)


def test_result_of_a_robot_without_urdf_needs_the_robot_argument(bare_result, tmp_path):
    with pytest.raises(SnapshotError, match="robot="):
        write_snapshot(bare_result, tmp_path / "s.html")
    assert list(tmp_path.iterdir()) == []


def test_unknown_geometry_is_a_snapshot_error_naming_the_choices(arm_result, tmp_path):
    with pytest.raises(SnapshotError) as info:
        write_snapshot(arm_result, tmp_path / "s.html", geometry="wireframe")
    assert isinstance(info.value, tsmc.TsmcError)
    for choice in GEOMETRY_CHOICES:
        assert choice in str(info.value)
    assert "wireframe" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_panda_auto_embeds_the_collision_meshes_and_visual_is_larger(tmp_path):
    robot = load_robot("panda")
    assert geometry_size(robot, "visual") > AUTO_VISUAL_LIMIT > geometry_size(robot, "collision")
    result = simulate(robot_tracking(robot), "theorem2", duration=0.05)
    auto = write_snapshot(result, tmp_path / "auto.html", robot=robot)
    visual = write_snapshot(result, tmp_path / "visual.html", robot=robot, geometry="visual")
    assert auto.stat().st_size < 4_000_000
    assert visual.stat().st_size > 10_000_000
    auto_html, visual_html = auto.read_text(), visual.read_text()
    assert _caption_geometry(auto_html) == "collision"
    assert _caption_geometry(visual_html) == "visual"
    # the large visual meshes are embedded once: no ghost
    assert objects(commands(auto_html), "reference")
    assert not objects(commands(visual_html), "reference")
    assert "translucent blue" in auto_html and "translucent blue" not in visual_html


def test_ghost_false_draws_no_reference_robot_but_both_traces(arm_result, tmp_path):
    html = write_snapshot(arm_result, tmp_path / "s.html", ghost=False).read_text()
    cmds = commands(html)
    assert not objects(cmds, "reference")
    assert set(objects(cmds, "traces")) == {"/meshcat/traces/actual", "/meshcat/traces/reference"}
    assert all(p.startswith("/meshcat/robot/") for p in tracks(cmds))


def test_traces_are_the_tool_paths_of_the_run_and_of_the_reference(arm_result, arm_html):
    robot = load_robot("mobayen2021_3dof")
    data, tool = robot.model.createData(), robot.model.getFrameId("tool")
    traces = objects(commands(arm_html), "traces")
    assert set(traces) == {"/meshcat/traces/actual", "/meshcat/traces/reference"}
    for name, q_all in (("actual", arm_result.q), ("reference", arm_result.qd)):
        geometry = traces[f"/meshcat/traces/{name}"]["object"]["geometries"][0]
        array = geometry["data"]["attributes"]["position"]["array"]
        points = np.frombuffer(array.data, "<f4").reshape(-1, 3)
        assert len(points) == len(q_all)
        for i in (0, len(q_all) // 2, len(q_all) - 1):
            pin.framesForwardKinematics(robot.model, data, q_all[i])
            np.testing.assert_allclose(points[i], data.oMf[tool].translation, atol=1e-5)


# --- caption, clock and camera --------------------------------------------------------------


def _caption(html: str) -> str:
    return re.search(r'<div id="caption">(.*?)</div>', html, re.S).group(1)


def test_caption_shows_the_verdict_and_the_effort(tmp_path):
    result = simulate(scenario("paper-3dof"), "smc", duration=2.2)
    caption = _caption(write_snapshot(result, tmp_path / "s.html", geometry="skeleton").read_text())
    assert f"verdict: <b>{result.verdict_text()}</b>" in caption
    worst = int(np.argmax(result.max_error()))
    assert f"max |e| after 2 s: {result.max_error()[worst]:.3g} rad on joint{worst + 1}" in caption
    peak = result.peak_abs_u()
    i = int(np.argmax(peak))
    assert f"effort: peak |u| {peak[i]:.3g} N m on joint{i + 1} (no rated effort limits)" in caption


def test_caption_gives_the_effort_against_a_rated_limit(tmp_path):
    from robots import robot

    result = simulate(robot_tracking(robot("xy")), "theorem2", duration=0.2)
    assert result.input_limit == (3.0, np.inf)
    ratio = result.limit_ratio()[0]
    caption = _caption(write_snapshot(result, tmp_path / "s.html", geometry="skeleton").read_text())
    assert f"on x, {ratio:.2g}x its limit 3 N" in caption
    assert "max |e| over the run: " in caption and " m on " in caption  # prismatic: metres


def test_page_has_a_clock_of_the_animation_time(arm_html):
    assert '<div id="clock">' in arm_html
    assert "var tsmcDuration = 0.999;" in arm_html  # the last sample's time, t[-1]


def _view(html: str) -> dict:
    return json.loads(re.search(r"var tsmcView = (\{.*?\});", html).group(1))


def test_camera_aims_at_the_centre_of_the_motion_and_frames_all_of_it(arm_result, arm_html):
    """The camera looked at the world origin, from a distance set by the farthest point.

    And the joints' positions it framed were all the last pose's (Pinocchio's translation is
    a view into data, which every forwardKinematics overwrites) and only every 50th sample's.
    """
    view = _view(arm_html)
    robot = load_robot("mobayen2021_3dof")
    data = robot.model.createData()
    points = []
    for q in np.vstack([arm_result.q, arm_result.qd]):
        pin.framesForwardKinematics(robot.model, data, q)
        points.append(data.oMf[robot.model.getFrameId("tool")].translation.copy())
        points.extend(data.oMi[j].translation.copy() for j in range(robot.model.njoints))
    points = np.array(points)
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    x, y, z = centre
    np.testing.assert_allclose(view["target"], [x, z, -y], atol=1e-6)  # three.js: y up
    three = points[:, [0, 2, 1]] * [1, 1, -1]
    distances = np.linalg.norm(three - view["target"], axis=1)
    assert distances.max() < view["radius"] < 1.5 * distances.max() + 0.1
    direction = np.array(view["direction"])
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    assert direction[1] > 0 and direction[2] > 0  # from above, in front (-y world: +z three)


# --- STL meshes without normals -------------------------------------------------------------


def _binary_stl(triangles: np.ndarray, normals: np.ndarray) -> bytes:
    header = b"binary".ljust(80, b" ") + len(triangles).to_bytes(4, "little")
    body = b"".join(
        n.astype("<f4").tobytes() + t.astype("<f4").tobytes() + b"\0\0"
        for n, t in zip(normals, triangles, strict=True)
    )
    return header + body


def _stl_normals(data: bytes) -> np.ndarray:
    count = int.from_bytes(data[80:84], "little")
    assert len(data) == 84 + 50 * count
    facets = np.frombuffer(data, dtype=stl._STL_FACET, count=count, offset=84)
    return facets["normal"].astype(float), facets["vertices"].astype(float)


TRIANGLES = np.array(
    [[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [0, 0, 1], [1, 0, 0]], [[0, 0, 0]] * 3],
    dtype=float,
)


def test_zero_stl_normals_are_computed_from_the_facets_and_given_ones_kept():
    given = np.array([[0, 0, 0], [0.0, 0.6, 0.8], [0, 0, 0]])
    normals, vertices = _stl_normals(stl._stl_with_normals(_binary_stl(TRIANGLES, given)))
    np.testing.assert_allclose(vertices, TRIANGLES)
    np.testing.assert_allclose(normals[0], [0, 0, 1], atol=1e-7)  # right-handed: +z
    np.testing.assert_allclose(normals[1], [0.0, 0.6, 0.8], atol=1e-7)  # given: kept
    np.testing.assert_array_equal(normals[2], [0, 0, 0])  # degenerate: nothing to compute


def test_ascii_stl_becomes_binary_with_its_normals():
    facets = "".join(
        "facet normal 0 0 0\nouter loop\n"
        + "".join(f"vertex {x:g} {y:g} {z:g}\n" for x, y, z in t)
        + "endloop\nendfacet\n"
        for t in TRIANGLES[:2]
    )
    text = f"solid s\n{facets}endsolid s\n".encode()
    normals, vertices = _stl_normals(stl._stl_with_normals(text))
    np.testing.assert_allclose(vertices, TRIANGLES[:2])
    np.testing.assert_allclose(normals, [[0, 0, 1], [0, 1, 0]], atol=1e-7)


@pytest.fixture(scope="module")
def ur5():
    robot = load_robot("ur5")
    return robot, simulate(robot_tracking(robot), "theorem2", duration=0.5)


def test_ur5_collision_meshes_are_embedded_with_unit_normals(ur5, tmp_path):
    """Its STL files have zero normals: the replay drew the UR5 as a black silhouette."""
    robot, result = ur5
    assert geometry_size(robot, "visual") > AUTO_VISUAL_LIMIT  # auto draws the collision meshes
    html = write_snapshot(result, tmp_path / "s.html", robot=robot).read_text()
    assert _caption_geometry(html) == "collision"
    meshes = [
        c["object"]["geometries"][0]
        for c in objects(commands(html), "robot").values()
        if c["object"]["geometries"][0].get("format") == "stl"
    ]
    assert len(meshes) == 7
    for mesh in meshes:
        normals, _ = _stl_normals(bytes(mesh["data"].data))
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)


# --- nothing started, nothing left behind ---------------------------------------------------


def _children() -> set[int]:
    """The live child processes of this process."""
    children = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path("/proc", entry, "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[1]) == os.getpid() and fields[0] != "Z":
            children.add(int(entry))
    return children


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_write_snapshot_starts_no_process_and_no_server(arm_result, tmp_path, monkeypatch):
    import meshcat.visualizer

    def forbidden(*args, **kwargs):
        raise AssertionError("write_snapshot must not start a process or a server")

    monkeypatch.setattr(subprocess, "Popen", forbidden)
    monkeypatch.setattr(meshcat.visualizer, "ViewerWindow", forbidden)
    before = _children()
    path = write_snapshot(arm_result, tmp_path / "s.html")
    assert _children() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.html"]  # no temp file
    assert path.stat().st_size > 100_000


def test_location_under_a_regular_file_is_a_snapshot_error_leaving_nothing(arm_result, tmp_path):
    (tmp_path / "file").write_text("a regular file")
    with pytest.raises(SnapshotError, match="cannot write"):
        write_snapshot(arm_result, tmp_path / "file" / "s.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    assert (tmp_path / "file").read_text() == "a regular file"


def test_failure_while_building_leaves_no_file_and_keeps_an_earlier_one(
    arm_result, tmp_path, monkeypatch
):
    (tmp_path / "s.html").write_text("earlier")

    def broken(*args):
        raise RuntimeError("out of memory")

    monkeypatch.setattr(tsmc.snapshot, "_html", broken)
    with pytest.raises(RuntimeError, match="out of memory"):
        write_snapshot(arm_result, tmp_path / "s.html")
    with pytest.raises(RuntimeError):
        write_snapshot(arm_result, tmp_path / "new.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.html"]
    assert (tmp_path / "s.html").read_text() == "earlier"


def test_failure_in_the_middle_of_writing_leaves_no_temp_file_and_keeps_an_earlier_one(
    arm_result, tmp_path, monkeypatch
):
    (tmp_path / "s.html").write_text("earlier")
    # Half a megabyte of page, then a character UTF-8 cannot encode: the write fails midway.
    monkeypatch.setattr(tsmc.snapshot, "_html", lambda *args: "x" * 500_000 + "\ud800")
    with pytest.raises((UnicodeError, SnapshotError)):
        write_snapshot(arm_result, tmp_path / "s.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.html"]
    assert (tmp_path / "s.html").read_text() == "earlier"


def test_path_that_is_a_directory_is_a_snapshot_error_leaving_no_temp_file(arm_result, tmp_path):
    """The whole page is written, then cannot be put in place: the temporary file goes."""
    (tmp_path / "adir").mkdir()
    with pytest.raises(SnapshotError, match="cannot write"):
        write_snapshot(arm_result, tmp_path / "adir", geometry="collision")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]
    assert list((tmp_path / "adir").iterdir()) == []


def test_snapshot_file_permissions_follow_the_umask(arm_result, tmp_path):
    path = write_snapshot(arm_result, tmp_path / "s.html", geometry="collision")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_path_may_be_a_string_and_parents_are_created(arm_result, tmp_path):
    path = write_snapshot(arm_result, str(tmp_path / "a" / "b" / "s.html"), geometry="collision")
    assert path == tmp_path / "a" / "b" / "s.html"
    assert path.read_text().startswith("<!DOCTYPE html>")


# --- the ghost of an underactuated run ------------------------------------------------------


@pytest.fixture(scope="module")
def pendulum_result():
    return simulate(scenario("paper-pendulum-hanging"), "barrier", duration=0.5)


def test_ghost_of_an_underactuated_run_has_the_actual_arm_and_the_pendulum_reference(
    pendulum_result,
):
    robot = load_robot("mobayen2021_pendulum")
    arm, pendulum = (robot.model.getJointId(n) - 1 for n in ("arm_joint", "pendulum_joint"))
    ghost = _ghost_configurations(pendulum_result, robot.model)
    assert ghost.shape == pendulum_result.q.shape
    np.testing.assert_array_equal(ghost[:, arm], pendulum_result.q[:, arm])
    np.testing.assert_array_equal(ghost[:, pendulum], pendulum_result.qd[:, pendulum])
    # the arm has no reference (qd's arm entry is a placeholder): the ghost does not use it
    assert np.abs(pendulum_result.q[:, arm] - pendulum_result.qd[:, arm]).max() > 1.0
    assert np.abs(ghost[:, pendulum] - pendulum_result.q[:, pendulum]).max() > 1e-3


def test_ghost_of_a_fully_actuated_run_is_the_reference(arm_result):
    robot = load_robot("mobayen2021_3dof")
    np.testing.assert_array_equal(_ghost_configurations(arm_result, robot.model), arm_result.qd)


def test_pendulum_ghost_swings_its_pendulum_on_the_robots_arm(pendulum_result, tmp_path):
    html = write_snapshot(pendulum_result, tmp_path / "s.html").read_text()
    item = tracks(commands(html))
    np.testing.assert_allclose(
        item["/meshcat/reference/visuals/arm_0"]["position"],
        item["/meshcat/robot/visuals/arm_0"]["position"],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        item["/meshcat/reference/visuals/arm_0"]["quaternion"],
        item["/meshcat/robot/visuals/arm_0"]["quaternion"],
        atol=1e-12,
    )
    ghost = item["/meshcat/reference/visuals/pendulum_0"]["quaternion"]
    actual = item["/meshcat/robot/visuals/pendulum_0"]["quaternion"]
    assert np.abs(ghost - actual).max() > 1e-3


# --- in a real browser ----------------------------------------------------------------------


def _chromium() -> str:
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("Chromium not installed: apt-get install chromium (CI installs it)")
    return chromium


def _screenshot(chromium: str, html: Path, t: float, tmp_path: Path, name: str) -> np.ndarray:
    from matplotlib.image import imread

    png = tmp_path / f"{name}.png"
    profile = tmp_path / f"profile-{name}"
    profile.mkdir()
    proc = subprocess.run(
        [
            chromium,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            "--window-size=800,600",
            "--virtual-time-budget=4000",
            f"--screenshot={png}",
            f"{html.resolve().as_uri()}#t={t}",
        ],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert png.is_file(), proc.stderr[-2000:]
    return imread(png)[..., :3]


def _orange(image: np.ndarray) -> np.ndarray:
    """Pixels of the arm's orange, under the viewer's lighting."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 0.6) & (g > 0.25) & (g < 0.65) & (b < 0.3)


@pytest.mark.slow
def test_chromium_draws_the_arm_and_it_moves_between_two_times(tmp_path):
    chromium = _chromium()
    result = simulate(scenario("paper-3dof"), "barrier", duration=4.0)
    html = write_snapshot(result, tmp_path / "snapshot.html")
    early = _orange(_screenshot(chromium, html, 0.5, tmp_path, "early"))
    late = _orange(_screenshot(chromium, html, 3.0, tmp_path, "late"))
    assert early.sum() > 200 and late.sum() > 200, (early.sum(), late.sum())
    moved = (early ^ late).sum() / (early | late).sum()
    assert moved > 0.3, moved


@pytest.mark.slow
def test_chromium_draws_the_skeleton_of_a_robot_without_urdf(bare_robot, bare_result, tmp_path):
    chromium = _chromium()
    html = write_snapshot(
        bare_result, tmp_path / "s.html", robot=bare_robot, geometry="skeleton", ghost=False
    )
    drawn = _orange(_screenshot(chromium, html, 0.2, tmp_path, "skeleton"))
    # the same page without its scene: only the viewer (grid, background, caption, and the
    # world axes, whose x axis shades from red to orange: a thin line, up close)
    blank = _orange(_screenshot(chromium, _blank(html, tmp_path), 0.2, tmp_path, "blank"))
    assert blank.sum() < 400, blank.sum()
    assert (drawn & ~blank).sum() > 5000, drawn.sum()  # (the ghost would tint it: ghost=False)


def _blank(html: Path, tmp_path: Path) -> Path:
    """The same page without its scene: only the viewer (grid, background, caption, clock)."""
    empty = tmp_path / f"empty-{html.name}"
    empty.write_text(re.sub(r'tsmcCommand\("[^"]*"\);', "", html.read_text()))
    return empty


@pytest.mark.slow
def test_chromium_draws_the_ur5_lit_and_framed(ur5, tmp_path):
    """Its collision STLs have zero normals: the UR5 was a black silhouette, off centre."""
    chromium = _chromium()
    robot, result = ur5
    html = write_snapshot(result, tmp_path / "ur5.html", robot=robot, ghost=False)
    image = _screenshot(chromium, html, 0.3, tmp_path, "ur5")
    blank = _screenshot(chromium, _blank(html, tmp_path), 0.3, tmp_path, "blank")
    drawn = np.abs(image - blank).max(axis=2) > 0.1
    drawn[450:, :] = False  # the caption
    drawn[:45, :260] = False  # the clock (the blank page's is at 0 s)
    assert drawn.sum() > 5000, drawn.sum()
    # lit: the robot's light grey, not black (the tool path's thin lines are a few pixels)
    assert np.median(image[drawn].mean(axis=1)) > 0.45, np.median(image[drawn].mean(axis=1))
    rows, cols = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    # framed: the robot inside the window, not at an edge, and not a speck
    assert rows.min() > 20 and cols.min() > 20 and cols.max() < 780, (rows, cols)
    assert cols.max() - cols.min() > 250 or rows.max() - rows.min() > 200
    centre = (cols.min() + cols.max()) / 2
    assert 250 < centre < 550, centre


def _dom(chromium: str, html: Path, t: float, tmp_path: Path) -> str:
    profile = tmp_path / "profile-dom"
    profile.mkdir(exist_ok=True)
    proc = subprocess.run(
        [
            chromium,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--no-first-run",
            "--disable-background-networking",
            f"--user-data-dir={profile}",
            "--window-size=800,600",
            "--virtual-time-budget=3000",
            "--dump-dom",
            f"{html.resolve().as_uri()}#t={t}",
        ],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


@pytest.mark.slow
def test_chromium_shows_the_time_of_the_pose_shown(arm_html, tmp_path):
    chromium = _chromium()
    html = tmp_path / "s.html"
    html.write_text(arm_html)
    dom = _dom(chromium, html, 0.5, tmp_path)
    assert '<div id="clock">t = 0.50 s / 1.00 s</div>' in dom


# --- meshes that cannot be found: the replay is drawn as a skeleton --------------------------


@pytest.fixture(scope="module")
def lost_mesh(tmp_path_factory):
    """A result of the tiny arm from a URDF file whose visual is package://nowhere/mesh.stl.

    Also a folder, ``packages``, that holds nowhere/mesh.stl.
    """
    from robots import TETRAHEDRON_STL, mesh_arm

    folder = tmp_path_factory.mktemp("lost")
    (folder / "arm.urdf").write_text(mesh_arm("package://nowhere/mesh.stl"))
    (folder / "packages" / "nowhere").mkdir(parents=True)
    (folder / "packages" / "nowhere" / "mesh.stl").write_text(TETRAHEDRON_STL)
    robot = load_robot(folder / "arm.urdf")
    return folder, robot, simulate(robot_tracking(robot), "computed_torque", duration=0.05)


def _mesh_formats(html: str) -> list[str]:
    """The file type of each mesh the robot is drawn with ("stl", "dae"...)."""
    geometries = [c["object"]["geometries"][0] for c in objects(commands(html), "robot").values()]
    return [g["format"] for g in geometries if "format" in g]


@pytest.mark.parametrize("geometry", ["auto", "visual"])
def test_a_mesh_that_cannot_be_found_draws_a_skeleton_with_a_warning_naming_it(
    lost_mesh, tmp_path, geometry
):
    """Regression (issue 22): Pinocchio's ValueError "Mesh ... could not be found" escaped."""
    _, robot, result = lost_mesh
    with pytest.warns(tsmc.TsmcWarning) as caught:
        path = write_snapshot(result, tmp_path / "s.html", robot=robot, geometry=geometry)
    (warning,) = [w for w in caught if "package://nowhere/mesh.stl" in str(w.message)]
    message = str(warning.message)
    assert "\n" not in message
    assert "skeleton" in message and "--package-dir" in message and "package_dirs" in message
    html = path.read_text()
    assert _caption_geometry(html) == "skeleton"
    kinds = [
        c["object"]["geometries"][0]["type"] for c in objects(commands(html), "robot").values()
    ]
    assert sorted(kinds) == ["CylinderGeometry", "SphereGeometry", "SphereGeometry"]


def test_geometry_size_of_a_mesh_that_cannot_be_found_is_a_snapshot_error(lost_mesh):
    _, robot, _ = lost_mesh
    with pytest.raises(SnapshotError, match=r"package://nowhere/mesh\.stl was not found"):
        geometry_size(robot, "visual")


def test_a_mesh_that_cannot_be_read_draws_a_skeleton_with_a_warning_naming_it(lost_mesh, tmp_path):
    from robots import mesh_arm

    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "mesh.stl").write_text("not an STL file")
    robot = load_robot(mesh_arm("package://broken/mesh.stl"), package_dirs=[tmp_path])
    with pytest.warns(tsmc.TsmcWarning, match=r"broken/mesh\.stl cannot be read"):
        path = write_snapshot(lost_mesh[2], tmp_path / "s.html", robot=robot)
    assert _caption_geometry(path.read_text()) == "skeleton"


def test_package_dirs_reload_the_robot_of_a_result_with_its_meshes(lost_mesh, tmp_path):
    folder, robot, result = lost_mesh
    path = write_snapshot(result, tmp_path / "s.html", package_dirs=[folder / "packages"])
    html = path.read_text()
    assert _caption_geometry(html) == "visual"
    assert _mesh_formats(html) == ["stl"]
    with pytest.raises(SnapshotError, match="package_dirs"):
        write_snapshot(result, tmp_path / "t.html", robot=robot, package_dirs=[folder])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.html"]


def test_auto_draws_the_collision_geometry_when_the_visual_meshes_are_missing(lost_mesh, tmp_path):
    """Review of issue 22: ``auto`` went to a skeleton though the collision geometry loads."""
    from robots import mesh_arm

    box = '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>\n  </link>'
    urdf = mesh_arm("package://nowhere/mesh.stl").replace(
        "</visual>\n  </link>", f"</visual>\n    {box}", 1
    )
    robot = load_robot(urdf)
    with pytest.warns(
        tsmc.TsmcWarning, match=r"drawn with the collision geometry: .*was not found"
    ):
        path = write_snapshot(lost_mesh[2], tmp_path / "s.html", robot=robot)
    assert _caption_geometry(path.read_text()) == "collision"


def test_an_unreadable_mesh_is_not_told_to_add_a_package_folder(lost_mesh, tmp_path):
    from robots import mesh_arm

    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "mesh.stl").write_text("not an STL file")
    robot = load_robot(mesh_arm("package://broken/mesh.stl"), package_dirs=[tmp_path])
    with pytest.warns(tsmc.TsmcWarning) as caught:
        write_snapshot(lost_mesh[2], tmp_path / "s.html", robot=robot, geometry="visual")
    assert not any("--package-dir" in str(w.message) for w in caught)  # (it was found)
