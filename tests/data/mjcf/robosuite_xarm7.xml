<!--
  The xarm7 of robosuite 1.5.2 (pip package robosuite, file
  robosuite/models/assets/robots/xarm7/robot.xml), kinematics, inertias, joints and actuators
  kept verbatim; its meshes, materials, geoms, cameras and sites removed (MuJoCo needs no mesh
  file to compile it, and no contact is simulated). MuJoCo's M(q), bias forces, damping,
  friction loss, armature, ranges and actuators of this file equal the original's exactly
  (checked at ten random states when it was cut). Used by tsmc's tests and docs/models.md as
  a third-party MJCF of an arm.

  robosuite: MIT License, Copyright (c) 2022 Stanford Vision and Learning Lab and UT Robot
  Perception and Learning Lab. Permission is hereby granted, free of charge, to any person
  obtaining a copy of this software and associated documentation files (the "Software"), to
  deal in the Software without restriction, including without limitation the rights to use,
  copy, modify, merge, publish, distribute, sublicense, and/or sell copies of the Software, and
  to permit persons to whom the Software is furnished to do so, subject to the following
  conditions: The above copyright notice and this permission notice shall be included in all
  copies or substantial portions of the Software. THE SOFTWARE IS PROVIDED "AS IS", WITHOUT
  WARRANTY OF ANY KIND, EXPRESS OR IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF
  MERCHANTABILITY, FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
  AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY, WHETHER IN
  AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM, OUT OF OR IN CONNECTION WITH THE
  SOFTWARE OR THE USE OR OTHER DEALINGS IN THE SOFTWARE.
-->

<mujoco model="xarm7">
  <compiler angle="radian" autolimits="true" />
  <option integrator="implicitfast" />
  <worldbody>
    <body name="base" pos="0 0 0">
      <inertial pos="-0.021131 -0.0016302 0.056488" quat="0.696843 0.20176 0.10388 0.680376" mass="0.88556" diaginertia="0.00382023 0.00335282 0.00167725" />
      <body name="link1" pos="0 0 0.267">
        <inertial pos="-0.0002 0.02905 -0.01233" quat="0.978953 -0.202769 -0.00441617 -0.0227264" mass="2.382" diaginertia="0.00569127 0.00533384 0.00293865" />
        <joint name="joint1" axis="0 0 1" range="-6.28319 6.28319" frictionloss="1" damping="0.1" />
        <body name="link2" quat="1 -1 0 0">
          <inertial pos="0.00022 -0.12856 0.01735" quat="0.50198 0.86483 -0.00778841 0.00483285" mass="1.869" diaginertia="0.00959898 0.00937717 0.00201315" />
          <joint name="joint2" axis="0 0 1" frictionloss="1" range="-2.059 2.0944" damping="0.1" />
          <body name="link3" pos="0 -0.293 0" quat="1 1 0 0">
            <inertial pos="0.0466 -0.02463 -0.00768" quat="0.913819 0.289775 0.281481 -0.0416455" mass="1.6383" diaginertia="0.00351721 0.00294089 0.00195868" />
            <joint name="joint3" axis="0 0 1" range="-6.28319 6.28319" frictionloss="1" damping="0.1" />
            <body name="link4" pos="0.0525 0 0" quat="1 1 0 0">
              <inertial pos="0.07047 -0.11575 0.012" quat="0.422108 0.852026 -0.126025 0.282832" mass="1.7269" diaginertia="0.00657137 0.00647948 0.00186763" />
              <joint name="joint4" axis="0 0 1" frictionloss="1" range="-0.19198 3.927" damping="0.1" />
              <body name="link5" pos="0.0775 -0.3425 0" quat="1 1 0 0">
                <inertial pos="-0.00032 0.01604 -0.026" quat="0.999311 -0.0304457 0.000577067 0.0212082" mass="1.3203" diaginertia="0.00534729 0.00499076 0.0013489" />
                <joint name="joint5" axis="0 0 1" range="-6.28319 6.28319" frictionloss="1" damping="0.1" />
                <body name="link6" quat="1 1 0 0">
                  <inertial pos="0.06469 0.03278 0.02141" quat="-0.217672 0.772419 0.16258 0.574069" mass="1.325" diaginertia="0.00245421 0.00221646 0.00107273" />
                  <joint name="joint6" axis="0 0 1" frictionloss="1" range="-1.69297 3.14159" damping="0.01" />
                  <body name="link7" pos="0.076 0.097 0" quat="1 -1 0 0">
                    <inertial pos="0 -0.00677 -0.01098" quat="0.487612 0.512088 -0.512088 0.487612" mass="0.17" diaginertia="0.000132176 9.3e-05 5.85236e-05" />
                    <joint name="joint7" axis="0 0 1" range="-6.28319 6.28319" frictionloss="1" damping="0.01" />
                    <body name="right_hand" pos="0.0 0.0 -0.027" quat="0 0 0 1">
			
			
			

			
			</body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint1" name="torq_j1" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint2" name="torq_j2" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint3" name="torq_j3" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint4" name="torq_j4" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint5" name="torq_j5" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint6" name="torq_j6" />
    <motor ctrllimited="true" ctrlrange="-80.0 80.0" joint="joint7" name="torq_j7" />
  </actuator>
</mujoco>
