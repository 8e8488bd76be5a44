"""The tests' tiny robots, one URDF string each, and one cached loader for them and the others.

Test modules import from here (``from robots import UNIT, robot``) rather than keeping their
own copies, as qpsolvers' tests share their problems through ``tests/problems.py``. Every
robot below has dynamics simple enough to write expected values by hand; the module that uses
one says which values.

:func:`robot` loads each robot once per test session, whether one of these (by its key in
:data:`TINY`) or a name :func:`tsmc.load_robot` knows (``"mobayen2021_3dof"``, ``"panda"``...).
A :class:`tsmc.Robot` is frozen, and no test changes the Pinocchio model inside one, so sharing
it between modules is safe.
"""

from __future__ import annotations

import functools
import re

import tsmc

__all__ = [
    "CHAIN4",
    "CONTINUOUS_THEN_REVOLUTE",
    "HANGING_ROD",
    "ONE_JOINT",
    "PLANAR_TOOL",
    "TETRAHEDRON_STL",
    "TINY",
    "TOOL_ARM",
    "TWO_LINK_CONTINUOUS",
    "TWO_LINK_VERTICAL",
    "UNIT",
    "WHEEL",
    "XY",
    "XZ",
    "mesh_arm",
    "robot",
    "with_scaled_links",
]

UNIT = """<?xml version="1.0"?>
<robot name="unit">
  <link name="base"/>
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="body"/><axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="1000" velocity="100"/>
  </joint>
</robot>
"""
"""One revolute joint about z through the body's centre of mass: M = 1, no gravity torque, no
friction, so τ = v (a unit double integrator, q̈ = τ)."""

ONE_JOINT = """<?xml version="1.0"?>
<robot name="one_joint">
  <link name="base"/>
  <link name="body">
    <inertial><origin xyz="0 0 0"/><mass value="3"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="2"/></inertial>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="body"/><axis xyz="0 0 1"/>
    <limit lower="-10" upper="10" effort="1000" velocity="10"/>
    <dynamics damping="0.3" friction="0.2"/>
  </joint>
</robot>
"""
"""One revolute joint about z, I_zz = 2 kg m², viscous damping 0.3 N m s/rad, Coulomb friction
0.2 N m: τ = 2 v + 0.3 dq + 0.2 sgn(dq)."""

XY = """<?xml version="1.0"?>
<robot name="xy">
  <link name="base"/>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="slider">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="x" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="3" velocity="10"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="carriage"/><child link="slider"/><axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="0" velocity="10"/>
  </joint>
</robot>
"""
"""Prismatic x, then prismatic y, 1 kg each: M = diag(2, 1), no Coriolis, gravity (along -z)
does no work, no friction. x has an effort limit of 3 N, y none (0 means no limit): they
matter only to ``saturate=True``."""

XZ = """<?xml version="1.0"?>
<robot name="xz">
  <link name="base"/>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="slider">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="x" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="10"/>
    <dynamics damping="0.4" friction="0.25"/>
  </joint>
  <joint name="z" type="prismatic">
    <parent link="carriage"/><child link="slider"/><axis xyz="0 0 1"/>
    <limit lower="-10" upper="10" effort="1000" velocity="10"/>
    <dynamics damping="0.1" friction="0.05"/>
  </joint>
</robot>
"""
"""Prismatic x (carriage, 1.5 kg), then prismatic z (slider, 0.5 kg): M = diag(2, 0.5), no
Coriolis; gravity (-9.81 along z) needs +0.5 * 9.81 N on the z joint only; each joint has its
own viscous and Coulomb friction."""

WHEEL = """<?xml version="1.0"?>
<robot name="wheel">
  <link name="base"/>
  <link name="wheel">
    <inertial><origin xyz="0 0 0"/><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="wheel"/><axis xyz="0 0 1"/>
  </joint>
</robot>
"""
"""One continuous joint (nq = 2: cos, sin; nv = 1), M = 1, no limits."""

TWO_LINK_CONTINUOUS = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.5 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="30" velocity="3"/>
    <dynamics damping="0.7" friction="1.5"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="4"/>
    <dynamics damping="0.2"/>
  </joint>
</robot>
"""
"""Two links (2 kg and 1 kg) turning about z, a revolute shoulder j1 and a **continuous** elbow
j2 (nq = 3, nv = 2), each with its own friction and limits: what load_robot reads from a URDF."""

TWO_LINK_VERTICAL = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.5 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="30" velocity="10"/>
    <dynamics damping="0.7" friction="0.3"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="10" velocity="10"/>
    <dynamics damping="0.2"/>
  </joint>
</robot>
"""
"""The same two links with two **revolute** joints about y (nq = nv = 2): an arm in a vertical
plane, so gravity acts on both joints."""

CHAIN4 = """<?xml version="1.0"?>
<robot name="chain4">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.3 0 0"/><mass value="2.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.25 0 0"/><mass value="1.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.013" iyz="0" izz="0.013"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.15 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="10"/>
    <dynamics damping="0.3" friction="0.2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.6 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100"
    velocity="10"/><dynamics damping="0.2" friction="0.15"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100"
    velocity="10"/><dynamics damping="0.1" friction="0.1"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100"
    velocity="10"/><dynamics damping="0.05" friction="0.05"/></joint>
</robot>
"""
"""A planar 4-link chain about y (gravity acts), every joint with viscous and Coulomb friction:
j1 and j2 actuated, j3 and j4 controlled, so H = (M^-1)[j3 j4, j1 j2] is a full 2 x 2 matrix."""

HANGING_ROD = """<?xml version="1.0"?>
<robot name="hanging_rod">
  <link name="base"/>
  <link name="rod">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="rod"/><axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="100"/>
  </joint>
</robot>
"""
"""A 1-DoF pendulum: a 2 kg body whose centre of mass hangs l = 0.5 m below a joint about y,
I = 0.01 kg m² about it, no friction. M = I + m l² = 0.51 kg m², gravity torque
m g l sin q (q = 0 hanging): τ = 0.51 q̈ + 2 · 9.81 · 0.5 sin q."""

TOOL_ARM = """<?xml version="1.0"?>
<robot name="tool_arm">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.4 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.15"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.3 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="30" velocity="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.8 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="10" velocity="10"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="l2"/><child link="tool"/><origin xyz="0.6 0 0.1"/>
  </joint>
</robot>
"""
"""Two revolute joints about y and a heavy **tool welded** to l2 by a fixed joint: Pinocchio
holds l2 and the tool as one inertia, MuJoCo as two bodies (``link_mass_scale`` of ``l2``
scales both)."""


def with_scaled_links(urdf: str, links: dict[str, float]) -> str:
    """The URDF text with each named link's mass and inertia tensor multiplied by its factor."""

    def scale(block: re.Match) -> str:
        text = block.group(0)
        name = re.search(r'name="([^"]+)"', text).group(1)
        k = links.get(name)
        if k is None:
            return text

        def times(number: re.Match) -> str:
            return f'{number.group(1)}="{float(number.group(2)) * k!r}"'

        return re.sub(r'\b(value|ixx|ixy|ixz|iyy|iyz|izz)="([^"]+)"', times, text)

    return re.sub(r"<link\b[^>]*?(?:/>|>.*?</link>)", scale, urdf, flags=re.S)


CONTINUOUS_THEN_REVOLUTE = """<?xml version="1.0"?>
<robot name="continuous_then_revolute">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.5 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.25 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit effort="30" velocity="10"/>
    <dynamics damping="0.4"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="10"/>
    <dynamics damping="0.1"/>
  </joint>
</robot>
"""
"""A continuous shoulder (q[0:2] = cos, sin) **before** a revolute elbow (q[2]), about y, so
gravity acts, viscous damping only: the elbow's configuration index (2) differs from its
velocity index (1), which TWO_LINK_CONTINUOUS (revolute first) cannot show."""


def mesh_arm(uri: str) -> str:
    """UNIT with a visual mesh ``uri`` (``package://...``) on its body.

    Its replay draws that mesh if it resolves, else a skeleton (write :data:`TETRAHEDRON_STL`
    where it should resolve).
    """
    visual = f'<visual><geometry><mesh filename="{uri}"/></geometry></visual>\n  </link>'
    return UNIT.replace("</inertial>\n  </link>", f"</inertial>\n    {visual}", 1)


TETRAHEDRON_STL = """solid tetrahedron
  facet normal 0 0 -1
    outer loop
      vertex 0 0 0
      vertex 0.1 0 0
      vertex 0 0.1 0
    endloop
  endfacet
  facet normal 0 -1 0
    outer loop
      vertex 0 0 0
      vertex 0 0 0.1
      vertex 0.1 0 0
    endloop
  endfacet
  facet normal -1 0 0
    outer loop
      vertex 0 0 0
      vertex 0 0.1 0
      vertex 0 0 0.1
    endloop
  endfacet
  facet normal 0.577 0.577 0.577
    outer loop
      vertex 0.1 0 0
      vertex 0 0 0.1
      vertex 0 0.1 0
    endloop
  endfacet
endsolid tetrahedron
"""
"""A 0.1 m tetrahedron as an ASCII STL file: a mesh small enough to write in a test."""

TINY = {
    "unit": UNIT,
    "one_joint": ONE_JOINT,
    "xy": XY,
    "xz": XZ,
    "wheel": WHEEL,
    "two_link_continuous": TWO_LINK_CONTINUOUS,
    "two_link_vertical": TWO_LINK_VERTICAL,
    "continuous_then_revolute": CONTINUOUS_THEN_REVOLUTE,
    "chain4": CHAIN4,
    "hanging_rod": HANGING_ROD,
    "tool_arm": TOOL_ARM,
}
"""The robots of this module by the key :func:`robot` knows them by."""


@functools.cache
def robot(name: str) -> tsmc.Robot:
    """``tsmc.load_robot`` once per session: a robot of :data:`TINY`, else any robot name."""
    return tsmc.load_robot(TINY.get(name, name))


PLANAR_TOOL = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0.3 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.2 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="100" velocity="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.6 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" effort="100" velocity="10"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="l2"/><child link="tip"/><origin xyz="0.4 0 0"/>
  </joint>
</robot>
"""
"""A two-link arm in the xz plane with its tool at the tip: J of the tip's (x, z) is 2x2."""
