<!-- A cart carrying a chain of two poles balanced upright, under a gravity vector tilted by 1e-5
     m/s² along x (as some public models set it): qpos0 is no equilibrium. The equilibrium leans
     both poles along gravity, theta1* = -atan(1e-5 / 9.81), theta2* = 0, and the motor holds the
     cart against the tilt, ctrl* = -(1 + 0.1 + 0.1) 1e-5 / 500 = -2.4e-8; the cart stays put. -->
<mujoco model="tilted_double_pole">
  <option timestep="0.01" gravity="1e-5 0 -9.81"/>
  <worldbody>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.05"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="pole1">
        <joint name="hinge1" type="hinge" axis="0 1 0" damping="0.05"/>
        <inertial pos="0 0 0.3" mass="0.1" diaginertia="0.003 0.003 0.0001"/>
        <body name="pole2" pos="0 0 0.6">
          <joint name="hinge2" type="hinge" axis="0 1 0" damping="0.05"/>
          <inertial pos="0 0 0.3" mass="0.1" diaginertia="0.003 0.003 0.0001"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="slide" joint="slider" gear="500" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
