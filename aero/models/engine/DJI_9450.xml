<?xml version="1.0"?>
<!--
  DJI 9450 self-tightening propeller (9.4 in diameter, 4.5 in pitch; DJI E305 spec).
  C_THRUST and C_POWER against advance ratio J: the tables JSBSim ships in engine/DJI_9450.xml,
  "derived from APC website for the 9X4.5e" (APC 9x4.5E performance data).  Kept unscaled: the
  ~1.7x excess thrust of JSBSim's F450 comes from its motor model, not from these tables
  (README.md, "Propulsion calibration").
  ixx: propeller 6.05e-5 kg m^2 ((1/12) * 12.6 g * (9.45 in)^2, JSBSim's DJI_9450.xml) plus the
  motor bell, about 25 g of bell and magnets at 13.7 mm radius (2312 = 23 mm stator; estimate):
  0.025 * 0.0137^2 = 4.7e-6 kg m^2.  Sum 6.52e-5 kg m^2.
  Rows below J = 0 (axial descent: the air comes up through the disc) are not APC's: they are
  written by aero/descent.py (python -m aero.descent) from the rows at J >= 0 with blade-element
  and momentum theory and the measured vortex-ring-state inflow (Young's fit, Leishman,
  Principles of Helicopter Aerodynamics, ch. 2), up to J = -0.6, where no air flows through the
  disc any more; FGTable holds that row for faster descent.  tests/aero/test_descent.py checks
  that the rows are the generator's.
-->
<propeller name="DJI_9450" version="1.1">
  <ixx unit="KG*M2"> 6.52e-05 </ixx>
  <diameter unit="IN"> 9.4 </diameter>
  <numblades> 2 </numblades>
  <constspeed> 0 </constspeed>

  <table name="C_THRUST" type="internal">
    <tableData>
      -0.6000	0.1788
      -0.5750	0.1768
      -0.5500	0.1699
      -0.5250	0.1636
      -0.5000	0.1579
      -0.4750	0.1530
      -0.4500	0.1488
      -0.4250	0.1454
      -0.4000	0.1427
      -0.3750	0.1408
      -0.3500	0.1396
      -0.3250	0.1388
      -0.3000	0.1383
      -0.2750	0.1379
      -0.2500	0.1376
      -0.2250	0.1371
      -0.2000	0.1364
      -0.1750	0.1355
      -0.1500	0.1344
      -0.1250	0.1331
      -0.1000	0.1317
      -0.0750	0.1304
      -0.0500	0.1294
      -0.0250	0.1287
      0.0000	0.1288
      0.0209	0.1271
      0.0522	0.1252
      0.0730	0.1230
      0.1039	0.1207
      0.1252	0.1181
      0.1470	0.1153
      0.1774	0.1122
      0.1983	0.1089
      0.2287	0.1053
      0.2504	0.1015
      0.2774	0.0975
      0.3022	0.0932
      0.3235	0.0888
      0.3539	0.0842
      0.3757	0.0794
      0.4039	0.0745
      0.4274	0.0695
      0.4496	0.0644
      0.4787	0.0592
      0.5004	0.0538
      0.5296	0.0483
      0.5526	0.0426
      0.5783	0.0369
      0.6039	0.0310
      0.6257	0.0250
      0.6548	0.0189
      0.6774	0.0128
      0.7039	0.0064
      0.7291	-0.0001
    </tableData>
  </table>

  <table name="C_POWER" type="internal">
    <tableData>
      -0.6000	0.1014
      -0.5750	0.0940
      -0.5500	0.0900
      -0.5250	0.0864
      -0.5000	0.0832
      -0.4750	0.0804
      -0.4500	0.0780
      -0.4250	0.0760
      -0.4000	0.0745
      -0.3750	0.0735
      -0.3500	0.0727
      -0.3250	0.0723
      -0.3000	0.0720
      -0.2750	0.0718
      -0.2500	0.0716
      -0.2250	0.0713
      -0.2000	0.0709
      -0.1750	0.0704
      -0.1500	0.0698
      -0.1250	0.0691
      -0.1000	0.0683
      -0.0750	0.0675
      -0.0500	0.0669
      -0.0250	0.0666
      0.0000	0.0666
      0.0209	0.0647
      0.0522	0.0628
      0.0730	0.0611
      0.1039	0.0595
      0.1252	0.0581
      0.1470	0.0567
      0.1774	0.0554
      0.1983	0.0542
      0.2287	0.0531
      0.2504	0.0520
      0.2774	0.0509
      0.3022	0.0498
      0.3235	0.0485
      0.3539	0.0471
      0.3757	0.0456
      0.4039	0.0440
      0.4274	0.0422
      0.4496	0.0402
      0.4787	0.0381
      0.5004	0.0358
      0.5296	0.0332
      0.5526	0.0305
      0.5783	0.0275
      0.6039	0.0243
      0.6257	0.0210
      0.6548	0.0175
      0.6774	0.0137
      0.7039	0.0099
      0.7291	0.0061
    </tableData>
  </table>
</propeller>
