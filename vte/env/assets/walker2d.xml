<!-- vte's Walker2d-v4 model: a planar biped (torso and two legs of thigh,
     leg and foot) driven by six hinge motors. Numbers match Gymnasium's
     Walker2d-v4; tests/env/conformance_test.cc checks it. -->
<mujoco model="walker2d">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <!-- a 2.4 MB arena instead of the default 10 MB: mj_resetData zeroes it on
       every reset; dynamics are unaffected -->
  <size nstack="300000"/>

  <default>
    <joint limited="true" armature="0.01" damping=".1"/>
    <geom type="capsule" contype="1" conaffinity="0" condim="3" density="1000"
          friction=".7 .1 .1" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="100"/>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.3" dir="0 0 -1.3" diffuse="1 1 1"/>
    <geom name="floor" type="plane" size="40 40 40" conaffinity="1" condim="3"
          rgba="0.8 0.9 0.8 1"/>

    <body name="torso" pos="0 0 1.25">
      <camera name="track" mode="trackcom" pos="0 -3 -0.25" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 -1.25"
             limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 -1.25" ref="1.25"
             limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0"
             limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso_geom" size="0.050000000000000003 0.19999999999999996" friction="0.9"/>

      <!-- right leg -->
      <body name="thigh" pos="0 0 -0.19999999999999996">
        <joint name="thigh_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_geom" pos="0 0 -0.22500000000000009"
              size="0.050000000000000003 0.22500000000000003" friction="0.9"/>
        <body name="leg" pos="0 0 -0.70000000000000007">
          <joint name="leg_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_geom" size="0.040000000000000001 0.25" friction="0.9"/>
          <body name="foot" pos="0.20000000000000001 0 -0.34999999999999998">
            <joint name="foot_joint" type="hinge" axis="0 -1 0"
                   pos="-0.20000000000000001 0 0.10000000000000001" range="-45 45"/>
            <geom name="foot_geom" pos="-0.10000000000000001 0 0.10000000000000001"
                  size="0.059999999999999998 0.10000000000000001" friction="0.9"
                  quat="0.70710678118654757 0 -0.70710678118654746 0"/>
          </body>
        </body>
      </body>

      <!-- left leg: same geometry, higher foot friction -->
      <body name="thigh_left" pos="0 0 -0.19999999999999996">
        <joint name="thigh_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0" range="-150 0"/>
        <geom name="thigh_left_geom" pos="0 0 -0.22500000000000009"
              size="0.050000000000000003 0.22500000000000003" friction="0.9"
              rgba=".7 .3 .6 1"/>
        <body name="leg_left" pos="0 0 -0.70000000000000007">
          <joint name="leg_left_joint" type="hinge" axis="0 -1 0" pos="0 0 0.25" range="-150 0"/>
          <geom name="leg_left_geom" size="0.040000000000000001 0.25" friction="0.9"
                rgba=".7 .3 .6 1"/>
          <body name="foot_left" pos="0.20000000000000001 0 -0.34999999999999998">
            <joint name="foot_left_joint" type="hinge" axis="0 -1 0"
                   pos="-0.20000000000000001 0 0.10000000000000001" range="-45 45"/>
            <geom name="foot_left_geom" pos="-0.10000000000000001 0 0.10000000000000001"
                  size="0.059999999999999998 0.10000000000000001" friction="1.9"
                  quat="0.70710678118654757 0 -0.70710678118654746 0" rgba=".7 .3 .6 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="thigh" joint="thigh_joint"/>
    <motor name="leg" joint="leg_joint"/>
    <motor name="foot" joint="foot_joint"/>
    <motor name="thigh_left" joint="thigh_left_joint"/>
    <motor name="leg_left" joint="leg_left_joint"/>
    <motor name="foot_left" joint="foot_left_joint"/>
  </actuator>
</mujoco>
