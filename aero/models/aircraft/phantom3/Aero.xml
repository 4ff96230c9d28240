<?xml version="1.0"?>
<!--
  Drag of the airframe and of the rotors, in body axes, on the airspeed JSBSim computes with
  wind, gusts and turbulence (velocities/*-aero-fps).  Both grow with airspeed.
  Body drag: F = -1/2 rho |V| v_axis CdA_axis, CdA = Cd * area, areas estimated from the
  Phantom 3's shell (about 200 mm wide, 110 mm tall plus the gimbal: 0.026 m^2 seen from the
  front or side; about 0.20 x 0.25 m seen from above: 0.05 m^2).  Cd = 1.1: calibrated so that
  the vehicle flies the published 16 m/s at its 35 deg tilt limit (DJI Phantom 3 Advanced spec,
  ATTI mode; `twin aero check`, top_speed), inside the 1.0-1.2 of bluff three-dimensional
  bodies (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3: cube 1.05, flat plate 1.17).
  Rotor drag (blade flapping and induced drag): F = -c * sum(n_i) * v_axis in the rotor plane,
  linear in airspeed and rotor speed, the model of Faessler, Franchi and Scaramuzza (IEEE RA-L
  2018).  Its size: PX4's default rotor momentum-drag coefficient, EKF2_MCOEF = 0.15 1/s (drag
  acceleration per m/s of airspeed, "scales with speed not speed squared";
  src/modules/ekf2/params_drag.yaml), at 1.28 kg and the 4 x 78.2 rps of hover:
  c = 0.15 * 1.28 / 313 = 6.13e-4 N/(m/s)/rps = 4.20e-5 lbs/(ft/s)/rps.  Faessler et al.
  identified 0.3-0.5 1/s on a smaller vehicle; with 0.3 here (model 0.2.0) the vehicle trimmed
  at 12.7 m/s at the tilt limit even with no body drag at 17.5 m/s, so the rotor share is the
  generic PX4 figure and the body's Cd takes the calibration.  The split that follows: rotor
  drag is over 90 % of the drag at 1 m/s and about half of it at 16 m/s (the linear term dominates
  at low speed and the quadratic one grows with speed, as Faessler et al. and PX4 model it).
  Units in JSBSim: rho slug/ft^3, speeds ft/s, areas ft^2 (1 m^2 = 10.7639 ft^2), forces lbs.
  Where the forces act: body drag at the aerodynamic reference point (Metrics.xml: the airframe
  CG); rotor drag in the rotor plane, h above it (the rotors' z in Propulsion.xml, the model's
  geometry estimate; the wrapper writes quad/aero/rotor-plane-height-ft from that file at
  start-up, so the figure has one source).  Its moment about the reference point, r x F with
  r = (0, 0, -h) in body FRD and F = (Fx, Fy, 0): roll L = h Fy, pitch M = -h Fx.  JSBSim adds
  the lever from the reference point to the CG with the payload itself.
  Not modelled: JSBSim's FGPropeller sees only the axial inflow (the advance ratio along the
  shaft), so edgewise flight gives no translational lift and the power needed to hover stays
  flat with forward speed, where a real rotor's induced power drops by some tens of percent
  between hover and 2 m/s.
-->
<aerodynamics>
  <property value="0.30785"> quad/aero/cda-side-ft2 </property>
  <property value="0.59202"> quad/aero/cda-top-ft2 </property>
  <property value="4.20e-5"> quad/aero/rotor-drag-lbs_per_fps_rps </property>
  <!-- written by the wrapper from Propulsion.xml (0.03 m = 0.0984 ft there) -->
  <property value="0.0"> quad/aero/rotor-plane-height-ft </property>

  <function name="quad/aero/rotor-speed-sum-rps">
    <sum>
      <!-- rpm / 60 -->
      <quotient> <property> propulsion/engine[0]/propeller-rpm </property> <value> 60.0 </value> </quotient>
      <quotient> <property> propulsion/engine[1]/propeller-rpm </property> <value> 60.0 </value> </quotient>
      <quotient> <property> propulsion/engine[2]/propeller-rpm </property> <value> 60.0 </value> </quotient>
      <quotient> <property> propulsion/engine[3]/propeller-rpm </property> <value> 60.0 </value> </quotient>
    </sum>
  </function>

  <function name="quad/aero/rotor-drag-x-lbs">
    <product>
      <value> -1.0 </value>
      <property> quad/aero/rotor-drag-lbs_per_fps_rps </property>
      <property> quad/aero/rotor-speed-sum-rps </property>
      <property> velocities/u-aero-fps </property>
    </product>
  </function>
  <function name="quad/aero/rotor-drag-y-lbs">
    <product>
      <value> -1.0 </value>
      <property> quad/aero/rotor-drag-lbs_per_fps_rps </property>
      <property> quad/aero/rotor-speed-sum-rps </property>
      <property> velocities/v-aero-fps </property>
    </product>
  </function>

  <axis name="X">
    <function name="quad/aero/fx-body-lbs">
      <description>body and rotor drag along body x</description>
      <sum>
        <product>
          <value> -0.5 </value>
          <property> atmosphere/rho-slugs_ft3 </property>
          <property> velocities/vt-fps </property>
          <property> velocities/u-aero-fps </property>
          <property> quad/aero/cda-side-ft2 </property>
        </product>
        <property> quad/aero/rotor-drag-x-lbs </property>
      </sum>
    </function>
  </axis>
  <axis name="Y">
    <function name="quad/aero/fy-body-lbs">
      <description>body and rotor drag along body y</description>
      <sum>
        <product>
          <value> -0.5 </value>
          <property> atmosphere/rho-slugs_ft3 </property>
          <property> velocities/vt-fps </property>
          <property> velocities/v-aero-fps </property>
          <property> quad/aero/cda-side-ft2 </property>
        </product>
        <property> quad/aero/rotor-drag-y-lbs </property>
      </sum>
    </function>
  </axis>
  <axis name="Z">
    <function name="quad/aero/fz-body-lbs">
      <description>body drag along body z (the rotors' response to axial flow is in the
        propeller tables, through the advance ratio)</description>
      <product>
        <value> -0.5 </value>
        <property> atmosphere/rho-slugs_ft3 </property>
        <property> velocities/vt-fps </property>
        <property> velocities/w-aero-fps </property>
        <property> quad/aero/cda-top-ft2 </property>
      </product>
    </function>
  </axis>
  <!-- Moments about the reference point: rotor drag acting h above it.  No other
       aerodynamic moments: the airframe is near-symmetric and at the twin's walking speeds
       (under 2 m/s) they are small beside the rotor moments. -->
  <axis name="ROLL">
    <function name="quad/aero/l-body-lbsft">
      <description>rotor drag in the rotor plane: L = h Fy</description>
      <product>
        <property> quad/aero/rotor-plane-height-ft </property>
        <property> quad/aero/rotor-drag-y-lbs </property>
      </product>
    </function>
  </axis>
  <axis name="PITCH">
    <function name="quad/aero/m-body-lbsft">
      <description>rotor drag in the rotor plane: M = -h Fx</description>
      <product>
        <value> -1.0 </value>
        <property> quad/aero/rotor-plane-height-ft </property>
        <property> quad/aero/rotor-drag-x-lbs </property>
      </product>
    </function>
  </axis>
  <axis name="YAW"> <function name="quad/aero/n-body-lbsft"> <value> 0.0 </value> </function> </axis>
</aerodynamics>
