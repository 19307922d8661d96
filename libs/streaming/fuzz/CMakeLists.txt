# SPDX-License-Identifier: BSD-3-Clause
# The libFuzzer targets, a project of their own because they need clang (>= 16, whose concepts
# support lets libstdc++ 12 offer std::expected): `make fuzz` configures it with clang++-16.
#  igtl_decode_fuzz     the OpenIGTLink decoder (bytes from the network)
#  viewer_command_fuzz  the navigation page's commands (text from the WebSocket)
cmake_minimum_required(VERSION 3.25)
project(ignav_fuzz CXX)
set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
function(ignav_fuzz_target name)
  add_executable(${name} ${ARGN} ${root}/libs/core/src/result.cpp)
  target_include_directories(${name} PRIVATE ${root}/libs/streaming/include ${root}/libs/core/include)
  # Clang 16 implements what libstdc++ 12 needs for std::expected (P0848) but still reports
  # __cpp_concepts as 201907; it is raised here so that <expected> is offered.
  target_compile_options(${name} PRIVATE -Wno-builtin-macro-redefined -U__cpp_concepts -D__cpp_concepts=202002L -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
endfunction()
ignav_fuzz_target(igtl_decode_fuzz igtl_decode_fuzz.cpp ${root}/libs/streaming/src/igtl.cpp)
ignav_fuzz_target(viewer_command_fuzz viewer_command_fuzz.cpp ${root}/libs/streaming/src/viewer_command.cpp)
