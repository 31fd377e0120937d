# The model-free learner: features, least squares, Algorithm 1 and the strategies beyond it.
epinet_add_layer(learning
  SOURCES quadratic_features.cc gram_kernels.cc least_squares.cc greedy_policy.cc learn_result.cc
          learner_loop.cc policy_iteration.cc transitions.cc discount_annealing.cc sample_reuse.cc
          strategy.cc
  DEPS epinet_core)
