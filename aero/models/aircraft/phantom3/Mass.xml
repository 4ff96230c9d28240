<?xml version="1.0"?>
<!--
  Mass and inertia of the airframe, plus the payload (legs and connector) as a point mass.
  Take-off mass 1280 g: paper.md section II ("approximately 1280 g"), DJI Phantom 3 Advanced spec.
  Inertia: a component model (model 0.3.0; it replaces 8.4e-3 / 8.4e-3 / 15.1e-3 kg m^2 of
  0.2.0, which put 1004 g in a 0.20 x 0.20 x 0.10 m box and nothing on the arms).  Positions in
  body FRD from the rotor centre; motor and rotor at (+-0.1237, +-0.1237) m, the 350 mm motor
  diagonal (DJI spec).  Each component's own inertia plus m d^2 about the model's CG (which
  comes out 11 mm below the rotor centre; JSBSim's CG stays at the structural origin, as the
  rotor-plane height of Propulsion.xml is measured from it):
    component              mass    where, shape                               Ixx      Iyy      Izz (1e-3 kg m^2)
    battery                365 g   (-0.02, 0, 0.01), box 138 x 77 x 45 mm      0.24     0.79     0.90
    4 motors               224 g   at the arm tips, 0.02 m above                3.64     3.64     6.86
    4 propellers            50 g   at the hubs, 0.03 m above, + spin inertia    0.98     0.98     1.78
    gimbal and camera      120 g   (0.06, 0, 0.07)                              0.42     0.85     0.43
    2 skids                 60 g   y +-0.10, 0.13 m below, 0.20 m long          1.45     1.05     0.80
    4 arms                 160 g   rods from 0.05 to 0.175 m radius             1.14     1.14     2.24
    shell and electronics  301 g   box 0.20 x 0.20 x 0.10 m (the rest)          1.29     1.29     2.00
    total                 1280 g                                                9.16     9.74    15.02
  Sources: battery 365 g (DJI Phantom 3 Intelligent Flight Battery spec), its outline an
  estimate; propeller 12.6 g and its spin inertia 6.05e-5 kg m^2 (JSBSim engine/DJI_9450.xml);
  motor 56 g (estimate for a 2312-class motor, 50-60 g); gimbal and camera 120 g, skids (with
  the antennas and compass) 60 g, arms (with ESCs and wiring) 160 g: estimates; the battery sits
  2 cm aft so that the CG is over the rotor centre (the gimbal's moment), as the vehicle must
  balance there to hover level.
  Not a measurement: a pendulum test of a Phantom 3 would replace it.
  The payload weight and location are written from configs/aero.yaml at start-up
  (inertia/pointmass-weight-lbs[0], inertia/pointmass-location-*-inch[0]); 0 here.
-->
<mass_balance>
  <ixx unit="KG*M2"> 9.16e-3 </ixx>
  <iyy unit="KG*M2"> 9.74e-3 </iyy>
  <izz unit="KG*M2"> 15.02e-3 </izz>
  <ixy unit="KG*M2"> 0.0 </ixy>
  <ixz unit="KG*M2"> 0.0 </ixz>
  <iyz unit="KG*M2"> 0.0 </iyz>
  <emptywt unit="KG"> 1.280 </emptywt>
  <location name="CG" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  <pointmass name="payload">
    <weight unit="KG"> 0.0 </weight>
    <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </pointmass>
</mass_balance>
