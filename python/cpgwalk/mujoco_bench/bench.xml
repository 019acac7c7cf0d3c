<!--
  The bench, written by hand from its physical description (docs/dynamics.md, "Bodies and
  parameters"), not from `cpgwalk export mjcf`: a carriage of 0.6 kg on a straight rail with
  the hip 0.18 m above the foot ball's centre when it touches the floor, a 0.10 m thigh
  (30 g) and a 0.10 m shank (20 g), the knee servo (40 g) at the knee, a rubber foot ball of
  10 mm radius (10 g) on a flat floor, two 1 N·m hobby servos.

  Choices made here, independently of the kinetic model:
  - the bodies' inertias are MuJoCo's own from the geoms (capsules for the links, a sphere for
    the knee servo's housing and for the foot), not the model's thin rods and point masses;
  - the contact is MuJoCo's soft contact with its default solref (0.02 s, damping ratio 1)
    and solimp, condim 3, friction 0.8 between the foot and the floor;
  - the joint limits are MuJoCo's constraint-based limits (default solref), not penalties;
  - the rail's friction is MuJoCo's constraint-based dry friction (frictionloss 0.1 N) plus
    viscous damping 0.5 N·s/m;
  - integrator implicitfast at 1 ms.
  MuJoCo's z is up; the plane of motion is x-z (the model's x, y). The joints and actuators
  carry the names the bench's plant expects (plant.py): x_b, theta2, theta3, foot.
-->
<mujoco model="cpgwalk-bench-by-hand">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <geom contype="0" conaffinity="0" density="0"/>
  </default>
  <worldbody>
    <!-- The floor: the foot ball's centre reaches z = 0 when it touches. -->
    <geom name="floor" type="plane" pos="0 0 -0.01" size="5 0.5 0.05" contype="1" conaffinity="1"
          friction="0.8"/>
    <body name="carriage" pos="0 0 0.18">
      <joint name="x_b" type="slide" axis="1 0 0" damping="0.5" frictionloss="0.1"/>
      <geom name="carriage" type="box" size="0.04 0.03 0.015" mass="0.6"/>
      <body name="thigh">
        <!-- Positive hip swings the thigh toward +x (rotation about -y). -->
        <joint name="theta2" type="hinge" axis="0 -1 0" range="-1.5707963267948966 1.5707963267948966"
               damping="0.16666666666666666" armature="0.001"/>
        <geom name="thigh" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.03"/>
        <geom name="knee_servo" type="sphere" pos="0 0 -0.1" size="0.012" mass="0.04"/>
        <body name="shank" pos="0 0 -0.1">
          <!-- Positive knee flexion bends the shank backward (rotation about +y). -->
          <joint name="theta3" type="hinge" axis="0 1 0" range="0 2.5"
                 damping="0.16666666666666666" armature="0.001"/>
          <geom name="shank" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.004" mass="0.02"/>
          <geom name="foot" type="sphere" pos="0 0 -0.1" size="0.01" mass="0.01"
                contype="1" conaffinity="1" friction="0.8"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- The servos' gain (N·m/rad) and stall torque; the joints' damping is their back-EMF
         (stall torque / no-load speed 6 rad/s). plant.py drives the joints with these. -->
    <position name="hip" joint="theta2" kp="10" forcerange="-1 1"/>
    <position name="knee" joint="theta3" kp="10" forcerange="-1 1"/>
  </actuator>
</mujoco>
