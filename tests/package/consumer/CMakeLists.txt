# A project that uses an installed modloco the way a user's would: C++ only, no C compiler enabled, so that
# the package config must not need one (it once asked for MPI's C component).
cmake_minimum_required(VERSION 3.25)
project(modloco_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(modloco 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE modloco::modloco)
