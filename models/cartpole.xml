<!-- Cart-pole of Mallik & Ching §III-B (docs/method.md §4, §6).
     Physical parameters: cart M = 0.5 kg, pole mass mp = 0.2 kg, pivot-to-centre l = 0.3 m,
     pole inertia about its centre I = 0.006 kg m², cart friction b_f = 0.1 N s/m (slider
     damping), g = 9.8 m/s². Everything that enters the dynamics is explicit (inertials, no
     inertia from geometry, no contacts) so that the linearisation about qpos0 (pole upright)
     is exactly the paper's equations.
     theta: hinge axis 0 -1 0, so a positive angle tilts the pole towards -x, the sign the
     paper's equations use (a push F > 0 along +x raises omega-dot).
     One motor on the slider, gear 1: ctrl is the force F = b x in newtons.
     timestep 0.002 s: the control period dt = 0.1 s is 50 Euler substeps. -->
<mujoco model="epinet cartpole">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 -9.8"/>

  <visual>
    <global offwidth="1280" offheight="720" azimuth="90" elevation="-10"/>
    <quality shadowsize="2048" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.68 0.82" rgb2="0.12 0.16 0.22"
             width="256" height="256"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.20 0.23 0.27" rgb2="0.25 0.28 0.32"
             width="512" height="512" mark="edge" markrgb="0.35 0.38 0.42"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="rail" rgba="0.55 0.57 0.60 1" specular="0.6" shininess="0.6"/>
    <material name="cart" rgba="0.16 0.42 0.72 1" specular="0.4" shininess="0.4"/>
    <material name="pole" rgba="0.90 0.55 0.15 1" specular="0.3" shininess="0.3"/>
    <material name="hub" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <worldbody>
    <light name="key" pos="0 -3 4" dir="0 0.6 -0.8" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.3" size="6 3 0.05" material="floor"/>
    <geom name="rail" type="capsule" fromto="-5 0 0 5 0 0" size="0.012" material="rail"/>
    <camera name="lookatcart" mode="targetbody" target="cart" pos="0 -2.2 0.7"/>
    <camera name="fixed" pos="0 -3.2 0.35" xyaxes="1 0 0 0 0.2 1" fovy="45"/>
    <body name="cart" pos="0 0 0">
      <joint name="slider" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
      <geom name="cart" type="box" size="0.12 0.07 0.05" material="cart"/>
      <body name="pole" pos="0 0 0">
        <joint name="hinge" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0.3" mass="0.2" diaginertia="0.006 0.006 1e-6"/>
        <geom name="hub" type="cylinder" fromto="0 -0.08 0 0 -0.05 0" size="0.02" material="hub"/>
        <geom name="pole" type="capsule" fromto="0 -0.065 0 0 -0.065 0.6" size="0.015" material="pole"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="force" joint="slider" gear="1"/>
  </actuator>
</mujoco>
