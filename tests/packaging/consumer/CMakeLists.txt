# SPDX-License-Identifier: BSD-3-Clause
# A downstream project that finds an installed ignav (the packaging test).
cmake_minimum_required(VERSION 3.24)
project(ignav_consumer LANGUAGES C CXX)
find_package(ignav 0.1 REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ignav::io ignav::sim)
