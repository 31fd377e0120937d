cmake_minimum_required(VERSION 3.25)
project(epinet VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EPINET_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(EPINET_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(EPINET_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EPINET_BUILD_BENCH "Build the Google Benchmark programs" ON)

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

add_subdirectory(src)

if(EPINET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EPINET_BUILD_BENCH)
  add_subdirectory(bench)
endif()
