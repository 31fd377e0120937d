# The plants, each one registered spec (plant_spec.h, registry.h): the paper's point mass and
# cart-pole and the generic MJCF plant; the problem a run solves and the one Resolve.
epinet_add_layer(plants
  SOURCES plant_spec.cc registry.cc resolve.cc problem.cc pointmass.cc cartpole.cc mjcf.cc mjcf_defaults.cc
  DEPS epinet_setup epinet_known_model epinet_mujoco)
