<!-- A motorised pendulum hanging beside a damped spinner that nothing drives (no contact, no
     actuator): the spinner's modes are uncontrollable, so the generic plant leaves its joint
     out of the state by default, and refuses it when --joints names it. -->
<mujoco model="arm_and_spinner">
  <option timestep="0.01" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="arm" pos="-0.3 0 0">
      <joint name="arm" type="hinge" axis="0 1 0" damping="0.05"/>
      <inertial pos="0 0 -0.3" mass="0.5" diaginertia="0.004 0.004 0.0001"/>
    </body>
    <body name="spinner" pos="0.3 0 0">
      <joint name="spinner" type="hinge" axis="0 1 0" damping="0.5"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="0.001 0.001 0.001"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="arm" joint="arm" gear="1"/>
  </actuator>
</mujoco>
