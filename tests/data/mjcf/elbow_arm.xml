<!-- An underactuated two-link arm hanging down, actuated only at the elbow. -->
<mujoco model="elbow_arm">
  <option timestep="0.01"/>
  <worldbody>
    <body name="upper">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.05"/>
      <inertial pos="0 0 -0.25" mass="0.5" diaginertia="0.0105 0.0105 0.0005"/>
      <body name="lower" pos="0 0 -0.5">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.05"/>
        <inertial pos="0 0 -0.25" mass="0.5" diaginertia="0.0105 0.0105 0.0005"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="elbow" joint="elbow" gear="1"/>
  </actuator>
</mujoco>
