<!-- An inverted pendulum on a motorised hinge, integrated with RK4. -->
<mujoco model="rk4_pendulum">
  <option timestep="0.01" integrator="RK4"/>
  <worldbody>
    <body name="pole">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.01"/>
      <inertial pos="0 0 0.5" mass="0.2" diaginertia="0.0167 0.0167 0.0002"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="hinge" gear="1"/>
  </actuator>
</mujoco>
