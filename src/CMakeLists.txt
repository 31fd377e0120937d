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
  # learner strategies beyond Algorithm 1
  strategy.cc
  transitions.cc
  discount_annealing.cc
  sample_reuse.cc
)
target_include_directories(epinet_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(epinet_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)

# MuJoCo plants: model loading, the plant, linearisations, physical-parameter read-out, the
# backend that plugs them into `learn`, and the nonlinear-vs-linear gap study.
add_library(epinet_mujoco
  mujoco_model.cc
  mujoco_physics.cc
  mujoco_linearize.cc
  mujoco_linearize_job.cc
  mujoco_plant.cc
  mujoco_backend.cc
  mujoco_gap.cc
)
target_link_libraries(epinet_mujoco PUBLIC epinet_core mujoco::mujoco)
target_compile_definitions(epinet_mujoco PRIVATE EPINET_MODEL_DIR="${PROJECT_SOURCE_DIR}/models"
  EPINET_SCRIPT_DIR="${PROJECT_SOURCE_DIR}/scripts")

# Experiments composed of learner runs (`epinet reproduce`): both backends.
add_library(epinet_experiments reproduce.cc beyond_paper.cc)
target_link_libraries(epinet_experiments PUBLIC epinet_core epinet_mujoco Threads::Threads)
target_compile_definitions(epinet_experiments PRIVATE EPINET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(epinet main.cc cli.cc cli_learn.cc cli_mujoco.cc cli_reproduce.cc)
target_link_libraries(epinet PRIVATE epinet_core epinet_mujoco epinet_experiments CLI11::CLI11)
