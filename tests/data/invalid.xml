<!-- Rejected by MuJoCo on purpose (a joint type that does not exist): the loader must turn
     MuJoCo's message into a ConfigError. -->
<mujoco model="invalid">
  <worldbody>
    <body name="b">
      <joint name="j" type="telescope"/>
      <geom type="sphere" size="0.1"/>
    </body>
  </worldbody>
</mujoco>
