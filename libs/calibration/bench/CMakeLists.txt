# SPDX-License-Identifier: BSD-3-Clause
add_executable(calibration_bench hand_eye_bench.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_link_libraries(calibration_bench PRIVATE ignav::calibration benchmark::benchmark opencv_calib3d $<BUILD_INTERFACE:ignav_warnings>)
