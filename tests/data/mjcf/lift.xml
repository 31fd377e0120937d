<!-- A body on a vertical slide under gravity, held by a motor. qpos0 with zero control is no
     equilibrium (qacc = -g everywhere); the keyframe "hover" holds it with ctrl = m g, and so does
     the operating point found from qpos0 or from "drop" (the thrust motor's holding control). -->
<mujoco model="lift">
  <option timestep="0.01" gravity="0 0 -10"/>
  <worldbody>
    <body name="car">
      <joint name="lift" type="slide" axis="0 0 1" damping="0.5"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.01 0.01 0.01"/>
      <body name="pendulum" pos="0 0 0">
        <joint name="swing" type="hinge" axis="0 1 0" damping="0.02"/>
        <inertial pos="0 0 -0.4" mass="0.25" diaginertia="0.0034 0.0034 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="thrust" joint="lift" gear="1"/>
    <motor name="twist" joint="swing" gear="1"/>
  </actuator>
  <keyframe>
    <key name="hover" qpos="0.3 0" ctrl="7.5 0"/>
    <key name="drop" qpos="0.3 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
