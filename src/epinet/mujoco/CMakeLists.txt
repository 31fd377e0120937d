# MuJoCo models: loading, physical read-out, linearisation and the MuJoCo plant (recorder).
# MuJoCo 2.2.2 (Debian libmujoco-dev).
epinet_add_layer(mujoco SOURCES model.cc physics.cc linearize.cc plant.cc operating_point.cc DEPS epinet_models mujoco::mujoco)
