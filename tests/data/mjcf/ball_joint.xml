<!-- A body on a ball joint: it cannot carry plant coordinates. -->
<mujoco model="ball_joint">
  <worldbody>
    <body name="b">
      <joint name="socket" type="ball"/>
      <inertial pos="0 0 -0.5" mass="1" diaginertia="0.1 0.1 0.1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="m" gear="1 0 0 0 0 0" joint="socket"/>
  </actuator>
</mujoco>
