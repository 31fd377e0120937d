<!-- Test fixture for the renderer (tests/test_render.cc): a minimal point mass with the joint
     layout of models/pointmass.xml (slides "x" and "y" moving body "mass"). -->
<mujoco model="render test pointmass">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 0"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light pos="0.5 -1 3" dir="0 0.3 -1"/>
    <geom name="floor" type="plane" pos="0.5 0 -0.05" size="2 1.5 0.05" rgba="0.25 0.28 0.32 1"/>
    <body name="mass">
      <joint name="x" type="slide" axis="1 0 0" damping="0.25"/>
      <joint name="y" type="slide" axis="0 1 0" damping="0.25"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
      <geom type="sphere" size="0.04" rgba="0.16 0.42 0.72 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="fx" joint="x" gear="1"/>
    <motor name="fy" joint="y" gear="1"/>
  </actuator>
</mujoco>
