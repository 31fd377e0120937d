<!-- Test fixture for the renderer (tests/test_render.cc): a minimal cart-pole with the joint
     layout of models/cartpole.xml (slide "slider", hinge "hinge" about 0 -1 0) and one named
     camera. Not a physics reference: the renderer only replays qpos. -->
<mujoco model="render test cartpole">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.8"/>
  <visual>
    <global offwidth="64" offheight="64"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light pos="0 -3 4" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" pos="0 0 -0.3" size="4 2 0.05" rgba="0.25 0.28 0.32 1"/>
    <geom name="rail" type="capsule" fromto="-3 0 0 3 0 0" size="0.012" rgba="0.6 0.6 0.6 1"/>
    <camera name="side" pos="0 -2.5 0.3" xyaxes="1 0 0 0 0 1"/>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
      <geom type="box" size="0.12 0.07 0.05" rgba="0.16 0.42 0.72 1"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0.3" mass="0.2" diaginertia="0.006 0.006 1e-6"/>
        <geom type="capsule" fromto="0 -0.065 0 0 -0.065 0.6" size="0.015" rgba="0.9 0.55 0.15 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="force" joint="slider" gear="1"/>
  </actuator>
</mujoco>
