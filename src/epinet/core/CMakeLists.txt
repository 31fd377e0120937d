# Plant interface, initial-state distribution, costs, kinds, errors, units, atomic output,
# version and data paths, the thread team.
# The interpreter of the plotting scripts: the first Python 3 that can import matplotlib, among
# the one CMake finds first on PATH and the system's /usr/bin/python3 (Debian's python3-matplotlib
# is installed for the latter; a PATH-first interpreter such as a pyenv one may lack it).
find_package(Python3 COMPONENTS Interpreter QUIET)
if(NOT DEFINED CACHE{EPINET_PYTHON_DEFAULT})
  set(python_default "")
  foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
    if(python_default STREQUAL "" AND EXISTS "${candidate}")
      execute_process(COMMAND "${candidate}" -c "import matplotlib" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(python_default "${candidate}")
      endif()
    endif()
  endforeach()
  if(python_default STREQUAL "")
    set(python_default "${Python3_EXECUTABLE}")
  endif()
  if(python_default STREQUAL "")
    set(python_default "python3")
  endif()
  set(EPINET_PYTHON_DEFAULT "${python_default}" CACHE FILEPATH
      "Python 3 interpreter for the plotting scripts (EPINET_PYTHON overrides it at run time)")
endif()
message(STATUS "epinet: plotting scripts run with ${EPINET_PYTHON_DEFAULT}")
configure_file(build_info.h.in ${PROJECT_BINARY_DIR}/generated/epinet/core/build_info.h @ONLY)
add_custom_target(epinet_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${PROJECT_BINARY_DIR}/generated/epinet/core/git_commit.h -P ${CMAKE_CURRENT_SOURCE_DIR}/git_commit.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/epinet/core/git_commit.h
  COMMENT "Recording the git commit" VERBATIM)
epinet_add_layer(core
  SOURCES closed_loop.cc format.cc hash.cc io.cc journal.cc kinds.cc output_set.cc paths.cc progress.cc
          strict.cc subprocess.cc thread_team.cc version.cc
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
add_dependencies(epinet_core epinet_git_commit)
# One Eigen memory layout for the library and everything that links it (an installed epinet
# built with -march=native has 64-byte aligned Eigen allocations; a consumer built without it
# would otherwise free them with another scheme).
target_compile_definitions(epinet_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64)
