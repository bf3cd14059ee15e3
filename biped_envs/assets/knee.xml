<!--
Knee walker, the thesis' final model (Table 6.1): hip, knee and ankle on each leg, flat feet. The knee has a
one-way stop, like the knee lockers of thesis Fig. 6.1 A: it flexes (positive hinge angle: the ankle swings
back) but cannot hyper-extend past straight. Planar like Gymnasium's Walker2d: the hip body carries the root joints.

Every length and mass below is the default of biped_envs.mujoco.models.KneeParams; the builder (build_model)
rewrites them from the parameters, so this file is the topology plus a viewable default.
Frame: x along the ground (downhill), z along the ground normal; a slope rotates gravity, not the floor.
Hinge axes are +y, the sense in which the project's leg angles grow (docs/conventions.md).
The ankle sits at ground level (sole height): the foot touches the ground through a heel and a toe sphere whose
lowest points are level with the ankle.
-->
<mujoco model="knee">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <default>
    <joint armature="0" damping="0"/>
    <geom contype="0" conaffinity="0" group="1" rgba="0.8 0.6 0.4 1"/>
    <default class="foot">
      <geom contype="2" conaffinity="1" condim="3" group="0" friction="0.8 0.005 0.0001"
            solref="0.004 1" solimp="0.9 0.999 0.001" rgba="0.3 0.3 0.3 1"/>
    </default>
    <default class="knee">
      <joint type="hinge" axis="0 1 0" range="0 2.6" solreflimit="0.004 1" solimplimit="0.99 0.999 0.001"/>
    </default>
    <default class="ankle">
      <joint type="hinge" axis="0 1 0" range="-1.2 1.2" solreflimit="0.004 1" solimplimit="0.99 0.999 0.001"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="100" height="100" rgb1="0.25 0.3 0.35" rgb2="0.8 0.8 0.8"/>
    <texture name="sky" type="skybox" builtin="gradient" width="100" height="100" rgb1="0.6 0.7 0.8" rgb2="0.1 0.1 0.15"/>
    <material name="grid" texture="grid" texrepeat="4 4" texuniform="true" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 -2 4" dir="0 0.5 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="2" condim="3" material="grid" rgba="1 1 1 1"
          friction="0.8 0.005 0.0001" solref="0.004 1" solimp="0.9 0.999 0.001"/>
    <body name="hip" pos="0 0 1">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <!-- ref = the body height: qpos of rootz is then the hip height above the floor. -->
      <joint name="rootz" type="slide" axis="0 0 1" ref="1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="10" diaginertia="1e-6 1e-6 1e-6"/>
      <!-- The hip collides with the floor (like a foot, but it is no foot) so that a fallen walker lies on it. -->
      <geom name="hip" type="sphere" size="0.05" contype="2" conaffinity="1" rgba="0.7 0.2 0.2 1"/>
      <camera name="track" mode="track" pos="0 -3 -0.4" xyaxes="1 0 0 0 0 1"/>
      <!-- Thigh a is welded to the hip body (its pitch is rooty); thigh b swings on the hip hinge. -->
      <body name="thigh_a" pos="0 0 0">
        <inertial pos="0 0 -0.25" mass="0.25" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="thigh_a" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.015" rgba="0.2 0.4 0.7 1"/>
        <body name="shank_a" pos="0 0 -0.5">
          <joint name="knee_a" class="knee"/>
          <inertial pos="0 0 -0.25" mass="0.25" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="shank_a" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.015" rgba="0.2 0.4 0.7 1"/>
          <body name="foot_a" pos="0 0 -0.5">
            <joint name="ankle_a" class="ankle"/>
            <inertial pos="0.05 0 0" mass="2" diaginertia="6.17e-4 0.0150 0.0156"/>
            <geom name="sole_a" type="box" pos="0.05 0 0.005" size="0.15 0.03 0.005" rgba="0.2 0.4 0.7 1"/>
            <geom name="heel_a" class="foot" type="sphere" pos="-0.1 0 0.005" size="0.005"/>
            <geom name="toe_a" class="foot" type="sphere" pos="0.2 0 0.005" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="thigh_b" pos="0 0 0">
        <joint name="hip" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 -0.25" mass="0.25" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="thigh_b" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.015" rgba="0.7 0.5 0.2 1"/>
        <body name="shank_b" pos="0 0 -0.5">
          <joint name="knee_b" class="knee"/>
          <inertial pos="0 0 -0.25" mass="0.25" diaginertia="1e-6 1e-6 1e-6"/>
          <geom name="shank_b" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.015" rgba="0.7 0.5 0.2 1"/>
          <body name="foot_b" pos="0 0 -0.5">
            <joint name="ankle_b" class="ankle"/>
            <inertial pos="0.05 0 0" mass="2" diaginertia="6.17e-4 0.0150 0.0156"/>
            <geom name="sole_b" type="box" pos="0.05 0 0.005" size="0.15 0.03 0.005" rgba="0.7 0.5 0.2 1"/>
            <geom name="heel_b" class="foot" type="sphere" pos="-0.1 0 0.005" size="0.005"/>
            <geom name="toe_b" class="foot" type="sphere" pos="0.2 0 0.005" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- Hip: torque on thigh b from thigh a about +y (N m). -->
    <motor name="hip" joint="hip" gear="1"/>
    <!-- Knees: torque on the shank from the thigh about +y (N m), positive flexing. -->
    <motor name="knee_a" joint="knee_a" gear="1"/>
    <motor name="knee_b" joint="knee_b" gear="1"/>
    <!-- Ankles: general actuators, so that MujocoWalker can switch each between a motor (on the ground: ctrl is
         the project's ankle torque, on the leg from its foot, hence gain -1 on the foot's hinge) and a servo that
         keeps a foot in the air parallel to the ground (gain kp, bias -kp q - kd qdot). -->
    <general name="ankle_a" joint="ankle_a" gainprm="-1" biasprm="0 0 0" biastype="affine"/>
    <general name="ankle_b" joint="ankle_b" gainprm="-1" biasprm="0 0 0" biastype="affine"/>
  </actuator>
</mujoco>
