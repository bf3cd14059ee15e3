<!--
Compass-gait twin of the analytic model (biped_envs/models): two straight legs joined by a hinge at the hip,
point masses, point feet. Planar like Gymnasium's Walker2d: the hip body carries the root joints.

Every length and mass below is the default of biped_envs.mujoco.models.CompassParams; the builder
(build_model) rewrites them from the parameters, so this file is the topology plus a viewable default.
Frame: x along the ground (downhill), z along the ground normal. A slope is made by rotating gravity
(model.opt.gravity = g (sin γ, 0, -cos γ)), so the floor stays the x axis as in docs/conventions.md.
Hinge axes are +y: a positive rotation pitches a leg's hip end forward about its foot, the sense in which the
project's leg angles grow, so leg angles are sums of hinge angles with no sign flips.
-->
<mujoco model="compass">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <default>
    <joint armature="0" damping="0"/>
    <!-- Only the feet touch the ground: legs and hip are visual (contype = conaffinity = 0). -->
    <geom contype="0" conaffinity="0" group="1" rgba="0.8 0.6 0.4 1"/>
    <default class="foot">
      <!-- Feet: contype 2 collides with the floor's conaffinity 2, conaffinity 1 with its contype 1, and feet never
           collide with each other. friction: sliding 0.8 (thesis Table 6.1), torsional and rolling negligible. -->
      <geom contype="2" conaffinity="1" condim="3" group="0" friction="0.8 0.005 0.0001"
            solref="0.004 1" solimp="0.9 0.999 0.001" rgba="0.3 0.3 0.3 1"/>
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
      <!-- Hip point mass mH: a tiny inertia, so only its mass enters the dynamics. -->
      <inertial pos="0 0 0" mass="10" diaginertia="1e-6 1e-6 1e-6"/>
      <!-- The hip collides with the floor (like a foot, but it is no foot) so that a fallen walker lies on it. -->
      <geom name="hip" type="sphere" size="0.05" contype="2" conaffinity="1" rgba="0.7 0.2 0.2 1"/>
      <site name="hip" pos="0 0 0" size="0.01"/>
      <camera name="track" mode="track" pos="0 -3 -0.4" xyaxes="1 0 0 0 0 1"/>
      <!-- Leg a is welded to the hip body (its pitch is rooty); leg b swings on the hip hinge. -->
      <body name="leg_a" pos="0 0 0">
        <inertial pos="0 0 -0.5" mass="5" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="leg_a" type="capsule" fromto="0 0 0 0 0 -0.995" size="0.015" rgba="0.2 0.4 0.7 1"/>
        <!-- Point foot: a small sphere whose lowest point is the leg's end (leg_length from the hip). -->
        <geom name="foot_a" class="foot" type="sphere" pos="0 0 -0.995" size="0.005"/>
      </body>
      <body name="leg_b" pos="0 0 0">
        <joint name="hip" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 -0.5" mass="5" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="leg_b" type="capsule" fromto="0 0 0 0 0 -0.995" size="0.015" rgba="0.7 0.5 0.2 1"/>
        <geom name="foot_b" class="foot" type="sphere" pos="0 0 -0.995" size="0.005"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- Torque on leg b from leg a about +y (N m). MujocoWalker.apply_torques maps the project's hip torque
         (on the swing leg) onto it with the sign of whichever leg swings. -->
    <motor name="hip" joint="hip" gear="1"/>
  </actuator>
</mujoco>
