<!-- An acrobot balanced upright, actuated at the elbow only (underactuated, two unstable
     open-loop modes): discount annealing's margin rule alone stalls below the discount at which
     the slower unstable mode starts to pay for its control (docs/method.md §9). -->
<mujoco model="elbow_acrobot">
  <option timestep="0.025" integrator="RK4"/>
  <worldbody>
    <light pos="0 -1 3" dir="0 0.3 -1"/>
    <body name="upper" pos="0 0 0.2">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.05"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.04" mass="0.8" rgba="0.8 0.5 0.2 1"/>
      <body name="lower" pos="0 0 0.6">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.05"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.035" mass="0.8" rgba="0.2 0.5 0.8 1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="elbow" joint="elbow" gear="2"/>
  </actuator>
</mujoco>
