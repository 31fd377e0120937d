# A project that uses an installed epinet: find_package(epinet) and link epinet::epinet.
cmake_minimum_required(VERSION 3.25)
project(epinet_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(epinet 0.2 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE epinet::epinet)
