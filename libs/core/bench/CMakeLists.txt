# SPDX-License-Identifier: BSD-3-Clause
add_executable(core_bench rigid_bench.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_link_libraries(core_bench PRIVATE ignav::core benchmark::benchmark $<BUILD_INTERFACE:ignav_warnings>)
