<!-- tests/test_mjcf.py: a fixed tendon coupling two hinges (Pinocchio's model lacks it). -->
<mujoco model="tendon">
  <compiler inertiafromgeom="false"/>
  <worldbody>
    <body name="a">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="b" pos="0.2 0 0">
        <joint name="j2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="coupling"><joint joint="j1" coef="1"/><joint joint="j2" coef="-1"/></fixed>
  </tendon>
</mujoco>
