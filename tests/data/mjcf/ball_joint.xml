<!-- tests/test_mjcf.py: a joint tsmc cannot model. -->
<mujoco model="ball">
  <worldbody>
    <body name="link">
      <joint name="socket" type="ball"/>
      <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
    </body>
  </worldbody>
</mujoco>
