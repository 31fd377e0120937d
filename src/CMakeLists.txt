# One library per layer, each linking only the layers below it:
#   core → models → known_model;  core → learning;  core, models → mujoco;
#   setup (settings, config keys) → plants (specs, registry, problem, resolve) → backends → jobs
#   → studies → cli;  core → render (optional).
# Includes are rooted at src/: #include "epinet/<layer>/<file>.h".

# epinet_add_layer(NAME SOURCES... DEPS targets...): a static library of one layer.
function(epinet_add_layer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(epinet_${name} ${ARG_SOURCES})
  add_library(epinet::${name} ALIAS epinet_${name})
  target_include_directories(epinet_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(epinet_${name} PUBLIC ${ARG_DEPS})
  set_target_properties(epinet_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  set_property(GLOBAL APPEND PROPERTY EPINET_LAYERS epinet_${name})
endfunction()

add_subdirectory(epinet/core)
add_subdirectory(epinet/models)
add_subdirectory(epinet/known_model)
add_subdirectory(epinet/learning)
add_subdirectory(epinet/mujoco)
add_subdirectory(epinet/setup)
add_subdirectory(epinet/plants)
add_subdirectory(epinet/backends)
if(EPINET_RENDER)
  add_subdirectory(epinet/render)
endif()
add_subdirectory(epinet/jobs)
add_subdirectory(epinet/studies)
add_subdirectory(epinet/cli)
if(EPINET_PYTHON)
  add_subdirectory(epinet/python)  # the Python module, on top of jobs
endif()

# The whole library for consumers: epinet::epinet (find_package(epinet)).
add_library(epinet_all INTERFACE)
add_library(epinet::epinet ALIAS epinet_all)
target_link_libraries(epinet_all INTERFACE epinet_studies)
set_target_properties(epinet_all PROPERTIES EXPORT_NAME epinet)
