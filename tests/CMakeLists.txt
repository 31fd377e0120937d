find_package(GTest REQUIRED)
include(GoogleTest)

# epinet_add_test(NAME SOURCES... [LIBS lib...]): one GoogleTest binary, its tests run by ctest.
# Test sources mirror src/epinet/<layer>/; shared helpers live in support/, data in data/.
function(epinet_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    EPINET_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EPINET_BINARY="$<TARGET_FILE:epinet>")
  add_dependencies(${name} epinet)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

epinet_add_test(test_lqr known_model/lqr_test.cc LIBS epinet_known_model epinet_learning epinet_setup)
epinet_add_test(test_models models/linear_model_test.cc LIBS epinet_setup)
epinet_add_test(test_learner learning/policy_iteration_test.cc LIBS epinet_jobs)
epinet_add_test(test_least_squares_claims learning/least_squares_claims_test.cc LIBS epinet_learning)
epinet_add_test(test_io core/io_test.cc LIBS epinet_core)
epinet_add_test(test_config setup/settings_test.cc LIBS epinet_setup)
epinet_add_test(test_cli cli/cli_test.cc LIBS epinet_jobs)
epinet_add_test(test_strategies studies/strategies_test.cc LIBS epinet_studies)
epinet_add_test(test_reproduce studies/reproduce_test.cc LIBS epinet_studies)
if(EPINET_RENDER)
  epinet_add_test(test_render render/render_test.cc LIBS epinet_render epinet_mujoco)
  epinet_add_test(test_render_cli cli/render_cli_test.cc LIBS epinet_jobs)
endif()
epinet_add_test(test_mujoco_linearize mujoco/linearize_test.cc LIBS epinet_jobs)
epinet_add_test(test_mujoco_plant mujoco/plant_test.cc LIBS epinet_mujoco epinet_setup)
epinet_add_test(test_mujoco_learn backends/mujoco_learn_test.cc LIBS epinet_jobs)
epinet_add_test(test_mujoco_gap jobs/gap_job_test.cc LIBS epinet_jobs)
epinet_add_test(test_learn_claims jobs/learn_claims_test.cc LIBS epinet_jobs)
epinet_add_test(test_learn_outputs jobs/learn_outputs_test.cc LIBS epinet_jobs)

# Install into a temporary prefix, build a consumer with find_package(epinet), run the installed
# binary from elsewhere.
if(NOT EPINET_SANITIZE)  # a consumer would need the sanitizer runtime too
add_test(NAME install.ConsumerAndRelocatedBinary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.ConsumerAndRelocatedBinary PROPERTIES TIMEOUT 600)
endif()
