<!-- A fully actuated two-link arm in a vertical plane, stretched out horizontally at qpos0 (no
     equilibrium without its motors). The motors hold it there: about +y the gravity torques are
     g (1 * 0.2 + 0.5 * 0.65) = 5.15025 N m at the shoulder and g 0.5 * 0.15 = 0.73575 N m at the
     elbow (g = 9.81), so ctrl* = -[5.15025, 0.73575] / 2 = [-2.575125, -0.367875]. -->
<mujoco model="held_arm">
  <option timestep="0.01" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="upper">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.1"/>
      <inertial pos="0.2 0 0" mass="1" diaginertia="0.001 0.015 0.015"/>
      <body name="fore" pos="0.5 0 0">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.1"/>
        <inertial pos="0.15 0 0" mass="0.5" diaginertia="0.0005 0.004 0.004"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder" gear="2"/>
    <motor name="elbow" joint="elbow" gear="2"/>
  </actuator>
</mujoco>
