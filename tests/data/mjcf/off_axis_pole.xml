<!-- A cart-pole whose pole's centre of mass sits 0.5 mm off the hinge axis: qpos0 (pole
     straight up) is not an equilibrium; the equilibrium has the centre of mass above the hinge,
     theta* = +atan(0.0005 / 0.5) (hinge axis -y as in models/cartpole.xml). -->
<mujoco model="off_axis_pole">
  <option timestep="0.01" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="cart">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.0005 0 0.5" mass="0.1" diaginertia="0.00834 0.00834 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="slider" gear="1"/>
  </actuator>
</mujoco>
