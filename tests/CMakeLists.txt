find_package(GTest REQUIRED)
include(GoogleTest)

# epinet_add_test(NAME SOURCES... [LIBS lib...]): one GoogleTest binary, its tests run by ctest.
function(epinet_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE epinet_core ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    EPINET_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EPINET_BINARY="$<TARGET_FILE:epinet>")
  add_dependencies(${name} epinet)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

epinet_add_test(test_lqr test_lqr.cc)
epinet_add_test(test_models test_models.cc)
epinet_add_test(test_learner test_learner.cc)
epinet_add_test(test_config test_config.cc)
epinet_add_test(test_cli test_cli.cc)
epinet_add_test(test_reproduce test_reproduce.cc LIBS epinet_experiments)
epinet_add_test(test_mujoco_linearize test_mujoco_linearize.cc LIBS epinet_mujoco)
epinet_add_test(test_mujoco_plant test_mujoco_plant.cc LIBS epinet_mujoco)
epinet_add_test(test_mujoco_learn test_mujoco_learn.cc LIBS epinet_mujoco)
