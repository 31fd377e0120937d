# Where the plant is simulated: the linear model or MuJoCo, behind one interface and one factory.
epinet_add_layer(backends SOURCES linear_backend.cc mujoco_backend.cc factory.cc DEPS epinet_plants)
