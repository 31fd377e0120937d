<!-- Point mass of Mallik & Ching §III-A (docs/method.md §3, §6): a unit mass in the plane with
     viscous damping lambda_v = 0.25 on each axis (slide joints), no gravity, two motors with gear 1
     (ctrl = force F = b x). The target p_T = (1, 0) is a marker site (no dynamics).
     timestep 0.002 s: the control period dt = 0.1 s is 50 Euler substeps. -->
<mujoco model="epinet pointmass">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 0"/>

  <visual>
    <global offwidth="1280" offheight="720" elevation="-60"/>
    <quality shadowsize="2048" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.68 0.82" rgb2="0.12 0.16 0.22"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.20 0.23 0.27" rgb2="0.25 0.28 0.32"
             width="512" height="512" mark="edge" markrgb="0.35 0.38 0.42"/>
    <material name="floor" texture="grid" texrepeat="6 6" reflectance="0.05"/>
    <material name="mass" rgba="0.16 0.42 0.72 1" specular="0.5" shininess="0.5"/>
    <material name="target" rgba="0.85 0.20 0.20 0.6"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0.5 -1 3" dir="0 0.3 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" pos="0.5 0 -0.05" size="2 1.5 0.05" material="floor"/>
    <site name="target" type="cylinder" pos="1 0 -0.045" size="0.08 0.004" material="target"/>
    <site name="origin" type="sphere" pos="0 0 -0.045" size="0.015" rgba="0.9 0.9 0.9 0.6"/>
    <camera name="lookatmass" mode="targetbody" target="mass" pos="0 -1.2 1.2"/>
    <camera name="fixed" pos="0.5 -1.6 1.6" xyaxes="1 0 0 0 0.7 0.7" fovy="45"/>
    <body name="mass" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0" damping="0.25"/>
      <joint name="y" type="slide" axis="0 1 0" damping="0.25"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
      <geom name="mass" type="sphere" size="0.04" material="mass"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="fx" joint="x" gear="1"/>
    <motor name="fy" joint="y" gear="1"/>
  </actuator>
</mujoco>
