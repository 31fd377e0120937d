# Plant interface, initial-state distribution, costs, kinds, errors, units, atomic output,
# version and data paths.
find_package(Python3 COMPONENTS Interpreter QUIET)
set(EPINET_PYTHON_DEFAULT "${Python3_EXECUTABLE}" CACHE FILEPATH
    "Python 3 interpreter for the plotting scripts (EPINET_PYTHON overrides it at run time)")
if(NOT EPINET_PYTHON_DEFAULT)
  set(EPINET_PYTHON_DEFAULT "python3")
endif()
configure_file(build_info.h.in ${PROJECT_BINARY_DIR}/generated/epinet/core/build_info.h @ONLY)
add_custom_target(epinet_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${PROJECT_BINARY_DIR}/generated/epinet/core/git_commit.h -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/epinet/core/git_commit.h
  COMMENT "Recording the git commit" VERBATIM)
epinet_add_layer(core
  SOURCES io.cc kinds.cc paths.cc subprocess.cc version.cc
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
add_dependencies(epinet_core epinet_git_commit)
# One Eigen memory layout for the library and everything that links it (an installed epinet
# built with -march=native has 64-byte aligned Eigen allocations; a consumer built without it
# would otherwise free them with another scheme).
target_compile_definitions(epinet_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64)
