<!-- tests/test_mjcf.py: a two-link arm with a finger, drawn by its geoms in a replay. -->
<mujoco model="g">
  <compiler inertiafromgeom="false"/>
  <worldbody>
    <body name="a">
      <joint name="j1" type="hinge" axis="0 1 0"/>
      <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
      <body name="b" pos="0.2 0 0">
        <joint name="j2" type="hinge" axis="0 1 0"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <geom type="box" size="0.1 0.02 0.02" pos="0.1 0 0"/>
        <body name="f" pos="0.2 0 0">
          <joint name="finger" type="slide" axis="1 0 0" range="0 0.04"/>
          <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
          <geom type="sphere" size="0.02"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
