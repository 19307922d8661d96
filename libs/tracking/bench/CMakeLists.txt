# SPDX-License-Identifier: BSD-3-Clause
add_executable(tracking_bench marker_bench.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_link_libraries(tracking_bench PRIVATE ignav::tracking ignav::sim benchmark::benchmark opencv_aruco opencv_calib3d opencv_imgcodecs $<BUILD_INTERFACE:ignav_warnings>)
