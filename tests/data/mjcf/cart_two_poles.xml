<!-- A cart carrying two poles side by side (three joints, one actuator): one balanced upright,
     one hanging below the cart like a crane's load. -->
<mujoco model="cart_two_poles">
  <option timestep="0.01"/>
  <worldbody>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="pole" pos="0 0.1 0">
        <joint name="hinge_up" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00834 0.00834 0.0001"/>
      </body>
      <body name="load" pos="0 -0.1 0">
        <joint name="hinge_down" type="hinge" axis="0 1 0" damping="0.01"/>
        <inertial pos="0 0 -0.4" mass="0.2" diaginertia="0.0027 0.0027 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="1"/>
  </actuator>
</mujoco>
