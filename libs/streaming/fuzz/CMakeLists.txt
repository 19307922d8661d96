# SPDX-License-Identifier: BSD-3-Clause
# The decoder's libFuzzer target, a project of its own because it needs clang (>= 16, whose
# concepts support lets libstdc++ 12 offer std::expected): `make fuzz` configures it with clang++-16.
cmake_minimum_required(VERSION 3.25)
project(ignav_fuzz CXX)
set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
add_executable(igtl_decode_fuzz igtl_decode_fuzz.cpp ${root}/libs/streaming/src/igtl.cpp ${root}/libs/core/src/result.cpp)
target_include_directories(igtl_decode_fuzz PRIVATE ${root}/libs/streaming/include ${root}/libs/core/include)
# Clang 16 implements what libstdc++ 12 needs for std::expected (P0848) but still reports
# __cpp_concepts as 201907; it is raised here so that <expected> is offered.
target_compile_options(igtl_decode_fuzz PRIVATE -Wno-builtin-macro-redefined -U__cpp_concepts -D__cpp_concepts=202002L -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(igtl_decode_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(igtl_decode_fuzz PRIVATE Eigen3::Eigen fmt::fmt)
