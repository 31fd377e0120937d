<!-- A planar point mass driven through two tendons (t1 = x + y, t2 = x - y), each with a
     ctrlrange, and with joint limits (as in the public point_mass model). -->
<mujoco model="tendon_pointmass">
  <option timestep="0.02"/>
  <default>
    <joint type="slide" limited="true" range="-0.3 0.3" damping="1"/>
    <motor gear="0.1" ctrlrange="-1 1" ctrllimited="true"/>
  </default>
  <worldbody>
    <body name="mass">
      <joint name="root_x" axis="1 0 0"/>
      <joint name="root_y" axis="0 1 0"/>
      <geom name="ball" type="sphere" size="0.01" mass="0.3" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="t1"><joint joint="root_x" coef="1"/><joint joint="root_y" coef="1"/></fixed>
    <fixed name="t2"><joint joint="root_x" coef="1"/><joint joint="root_y" coef="-1"/></fixed>
  </tendon>
  <actuator>
    <motor name="t1" tendon="t1"/>
    <motor name="t2" tendon="t2"/>
  </actuator>
</mujoco>
