<!-- A ball resting on the floor, pushed along x: its pose is held by a contact, outside the
     method's smooth linear model; refused (exit 2, naming the geoms in contact). -->
<mujoco model="resting_ball">
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="ball" pos="0 0 0.05">
      <joint name="x" type="slide" axis="1 0 0"/>
      <geom name="ball" type="sphere" size="0.05" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="x"/>
  </actuator>
</mujoco>
