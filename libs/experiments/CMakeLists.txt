# SPDX-License-Identifier: BSD-3-Clause
# The app's measurement protocols: `ignav bench` (measurements too long for a Google Benchmark loop,
# each timing ours against a peer in the same run: the reference OpenIGTLink library, plain ICP)
# and `ignav eval` (tracking rate, TRE maps, the registration Monte Carlo and its plot, the needle
# robot's validation protocol).
find_package(OpenIGTLink REQUIRED CONFIG PATHS /usr/lib/openigtlink)
ignav_add_module(experiments NOT_INSTALLED
  SOURCES src/igtl_bench.cpp src/goicp_bench.cpp src/evaluations.cpp src/needle_robot_eval.cpp src/summaries.cpp src/plot.cpp src/report.cpp src/xray_eval.cpp src/xray_robot_eval.cpp
  PUBLIC_DEPS ignav::core ignav::robot ignav::registration nlohmann_json::nlohmann_json
  PRIVATE_DEPS ignav::io ignav::streaming ignav::sim ignav::tasks ignav::xray ignav::calibration ignav::tracking opencv_imgcodecs opencv_imgproc fmt::fmt TBB::tbb Boost::headers ${OpenIGTLink_LIBRARIES})
target_include_directories(ignav_experiments SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(ignav_experiments PRIVATE ${OpenIGTLink_LIBRARY_DIRS})
