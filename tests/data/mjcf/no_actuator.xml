<!-- A pendulum with no actuator. -->
<mujoco model="no_actuator">
  <worldbody>
    <body name="b">
      <joint name="hinge" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 -0.5" mass="1" diaginertia="0.1 0.1 0.1"/>
    </body>
  </worldbody>
</mujoco>
