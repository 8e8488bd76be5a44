<!-- tests/test_mjcf.py: a two-link arm with a finger, defaults, armature and motor actuators. -->
<mujoco model="arm2_motors">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 -9.81" timestep="0.001"/>
  <default>
    <joint damping="0.3" armature="0.02"/>
    <default class="wrist">
      <joint damping="0.05" frictionloss="0.1"/>
    </default>
  </default>
  <worldbody>
    <body name="upper">
      <joint name="shoulder" type="hinge" axis="0 1 0" range="-3 3" frictionloss="0.4"/>
      <inertial pos="0.25 0 0.02" mass="2" diaginertia="0.002 0.04 0.04"/>
      <body name="fore" pos="0.5 0 0" euler="0 0.3 0">
        <joint name="elbow" type="hinge" axis="0 1 0" range="-2.5 2.5" damping="0.1"/>
        <inertial pos="0.2 0.01 0" mass="1" diaginertia="0.001 0.015 0.016"/>
        <body name="hand" pos="0.4 0 0">
          <joint name="wrist" class="wrist" axis="1 0 0" range="-1.5 1.5"/>
          <inertial pos="0.03 0 0.01" mass="0.4" diaginertia="0.0004 0.0005 0.0006"/>
          <body name="finger" pos="0.06 0 0">
            <joint name="finger" type="slide" axis="0 0 1" range="0 0.04" armature="0"/>
            <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_shoulder" joint="shoulder" gear="50" ctrlrange="-1.2 1.2" ctrllimited="true"/>
    <motor name="m_elbow" joint="elbow" gear="20" ctrlrange="-1 1" forcerange="-0.75 0.75"/>
    <motor name="m_wrist" joint="wrist" gear="2"/>
  </actuator>
</mujoco>
