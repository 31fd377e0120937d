# Known-model numerics (DARE, Stein, H_W). The learner never links this layer.
epinet_add_layer(known_model SOURCES lqr.cc DEPS Eigen3::Eigen)
