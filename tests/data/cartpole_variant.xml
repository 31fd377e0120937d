<!-- A cart-pole of the paper's structure with other parameters, for the parity tests:
     M = 0.9 (cart 0.8 + a 0.1 rider body), mp = 0.15, the hinge 0.05 above the pole body's
     origin and the centre of mass 0.45 above it (l = 0.4), a full inertia tensor whose
     component about the hinge axis is Iyy = 0.008, slider damping 0.3, gravity 9.81,
     motor gear 2, timestep 0.001 (100 substeps of dt = 0.1). -->
<mujoco model="cartpole variant">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.3"/>
      <inertial pos="0 0 0" mass="0.8" diaginertia="0.001 0.001 0.001"/>
      <geom type="box" size="0.1 0.05 0.05"/>
      <body name="rider" pos="0.05 0 0.02">
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.0001 0.0001 0.0001"/>
      </body>
      <body name="pole" pos="0 0 -0.05">
        <joint name="hinge" type="hinge" pos="0 0 0.05" axis="0 -1 0"/>
        <inertial pos="0 0 0.45" mass="0.15" fullinertia="0.01 0.008 0.004 0.001 0.0005 0.002"/>
        <geom type="capsule" fromto="0 0 0.05 0 0 0.85" size="0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="2"/>
  </actuator>
</mujoco>
