# The paper's linear plants: continuous models, Euler / zero-order-hold maps, the augmented
# plant + network system and its simulation.
epinet_add_layer(models SOURCES linear_model.cc linear_plant.cc DEPS epinet_core)
