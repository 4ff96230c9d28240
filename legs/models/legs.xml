<!-- The paper's two-legged robot model (Fig. 3): a body that slides along x at constant height
     and two 2-DOF legs with hip and knee servos on parallel axes in the sagittal plane.
     A template: every brace field is filled from configs/legs.yaml by legs/model.py, so no dimension
     lives here. Units SI, angles radian. Frame: x forward (walking direction), y left, z up. -->
<mujoco model="biped_legs">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{physics_dt_s}" integrator="implicitfast" cone="elliptic"
          impratio="{impratio}"/>

  <default>
    <default class="link">
      <geom type="capsule" size="{link_radius_m}" contype="0" conaffinity="0" group="1"
            rgba="0.85 0.85 0.8 1"/>
    </default>
    <default class="servo_joint">
      <!-- Positive angle swings the part forward (+x): axis -y. -->
      <joint type="hinge" axis="0 -1 0" range="{joint_lo} {joint_hi}" damping="{servo_damping}"/>
    </default>
    <default class="servo">
      <!-- each actuator carries its joint's gain (legs.model.mjcf, servo.kp_of) -->
      <position forcerange="-{servo_stall} {servo_stall}"
                ctrlrange="{joint_lo} {joint_hi}" timeconst="{servo_lag}"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="{foot_radius_m}" contype="1" conaffinity="1" condim="3"
            friction="{friction}" solref="{solref}" rgba="0.2 0.2 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 -2 3" dir="0 1 -1.5" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1"
          friction="{friction}" solref="{solref}" rgba="0.55 0.6 0.65 1"/>
    <body name="base" pos="0 0 {hip_height_m}">
      <!-- Paper: the body has one translational DOF along x, constant height, no rotation.
           The huge armature makes it effectively kinematic: its velocity is set by the
           body-motion source and the legs' loads change it by less than 1e-6 m/s per step. -->
      <joint name="base_x" type="slide" axis="1 0 0" armature="{base_armature}" damping="0"/>
      <!-- The connector and the two hip servos ride on the base: a bar between the hips. -->
      <geom name="connector" type="capsule" size="{link_radius_m}"
            fromto="0 -{hip_half_spacing_m} 0 0 {hip_half_spacing_m} 0" mass="{base_mass}"
            contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
{legs}
    </body>
  </worldbody>

  <actuator>
{actuators}
  </actuator>

  <sensor>
{sensors}
  </sensor>
</mujoco>
