# Core library: models, known-model solvers, the learner, configs and writers.
add_library(epinet_core
  config.cc
  quadratic_features.cc
  io.cc
  learn_job.cc
  linear_model.cc
  linear_plant.cc
  lqr.cc
  policy_iteration.cc
  problem.cc
)
target_include_directories(epinet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(epinet_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)


add_executable(epinet main.cc cli.cc cli_learn.cc)
target_link_libraries(epinet PRIVATE epinet_core CLI11::CLI11)
