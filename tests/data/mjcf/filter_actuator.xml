<!-- A pendulum driven through a first-order filter (dyntype filter, MuJoCo's activation state
     act): not a plant the method's state (qpos, qvel, network) describes; refused. -->
<mujoco model="filter_actuator">
  <option timestep="0.01"/>
  <worldbody>
    <body name="arm">
      <joint name="swing" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.03" mass="0.5"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="direct" joint="swing" gear="1"/>
    <general name="lagged" joint="swing" dyntype="filter" dynprm="0.05" gainprm="1"/>
  </actuator>
</mujoco>
