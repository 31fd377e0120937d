cmake_minimum_required(VERSION 3.25)
project(epinet VERSION 0.2.0 LANGUAGES CXX
        DESCRIPTION "Episodically adapted network-based controllers on MuJoCo"
        HOMEPAGE_URL "https://arxiv.org/abs/2504.07871")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
include(GNUInstallDirs)

option(EPINET_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(EPINET_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(EPINET_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EPINET_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(EPINET_RENDER "Offscreen rendering to PNG/MP4 (OSMesa, libpng, ffmpeg): epinet render" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# MuJoCo 2.2.2 (Debian libmujoco-dev); its config references the qhull headers (libqhull-dev).
find_package(mujoco REQUIRED)

# -Wno-maybe-uninitialized: GCC 12 false positives inside Eigen's AVX-512 kernels.
add_compile_options(-Wall -Wextra -Wpedantic -Wno-maybe-uninitialized)
if(EPINET_NATIVE AND NOT EPINET_SANITIZE)
  add_compile_options($<$<CONFIG:Release,RelWithDebInfo>:-march=native>)
endif()
if(EPINET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The Python module (src/epinet/python), for Debian's /usr/bin/python3 unless Python3_EXECUTABLE
# names another interpreter; on by default when pybind11 and that Python's headers are found.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter (the Python module is built for it)")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_Development.Module_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(pybind11_FOUND)
  set(epinet_python_default ON)
else()
  set(epinet_python_default OFF)
endif()
option(EPINET_PYTHON "Python module epinet (pybind11, python3-dev)" ${epinet_python_default})
if(EPINET_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "EPINET_PYTHON needs pybind11 (pybind11-dev) and the headers of ${Python3_EXECUTABLE} (python3-dev)")
  endif()
  # Where `cmake --install` puts the module, relative to the prefix: the platlib directory of
  # that Python's scheme for a prefix (Debian: lib/python3.X/dist-packages, on the path of
  # /usr/bin/python3 for the prefixes /usr/local and /usr; elsewhere lib/python3.X/site-packages).
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
      "import os, sysconfig\nif 'deb_system' in sysconfig.get_scheme_names():\n    print(os.path.relpath(sysconfig.get_path('platlib', 'posix_local'), '/usr/local'))\nelse:\n    print(os.path.relpath(sysconfig.get_path('platlib', vars={'base': '/P', 'platbase': '/P'}), '/P'))"
    OUTPUT_VARIABLE epinet_platlib OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR epinet_platlib STREQUAL "")
    set(epinet_platlib ${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
  endif()
  set(EPINET_PYTHON_INSTALL_DIR ${epinet_platlib} CACHE STRING
      "Install directory of the Python module, relative to CMAKE_INSTALL_PREFIX")
  message(STATUS "epinet: Python module for ${Python3_EXECUTABLE}, installed to <prefix>/${EPINET_PYTHON_INSTALL_DIR}")
endif()

add_subdirectory(src)

# The build tree mirrors the install: <build>/share/epinet holds links to models/ and scripts/,
# found relative to the binaries (DataDir in src/epinet/core/paths.h).
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/epinet)
foreach(dir models scripts)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${CMAKE_BINARY_DIR}/share/epinet/${dir} SYMBOLIC)
endforeach()

# Install: bin/epinet, the layer libraries and headers, share/epinet/{models,scripts}, and a
# CMake package (find_package(epinet) → epinet::epinet).
get_property(epinet_layers GLOBAL PROPERTY EPINET_LAYERS)
install(TARGETS epinet RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${epinet_layers} epinet_all EXPORT epinetTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY src/epinet DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${PROJECT_BINARY_DIR}/generated/epinet DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(DIRECTORY models scripts DESTINATION ${CMAKE_INSTALL_DATADIR}/epinet PATTERN "__pycache__" EXCLUDE)
install(FILES LICENSE README.md CITATION.cff DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
include(CMakePackageConfigHelpers)
install(EXPORT epinetTargets NAMESPACE epinet:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/epinet)
configure_package_config_file(cmake/epinetConfig.cmake.in ${PROJECT_BINARY_DIR}/epinetConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/epinet)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/epinetConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/epinetConfig.cmake ${PROJECT_BINARY_DIR}/epinetConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/epinet)

if(EPINET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EPINET_BUILD_BENCH)
  add_subdirectory(bench)
endif()
