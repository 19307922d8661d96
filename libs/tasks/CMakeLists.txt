# SPDX-License-Identifier: BSD-3-Clause
# The command line's tasks on files, each a function from its options to a report (JSON) that the
# app prints or writes with --json: registration from point files and recordings, camera
# calibration from images, tracking to a recording, simulated datasets. Tests reach them without
# a process; the app keeps the command line.
ignav_add_module(tasks
  SOURCES src/options.cpp src/register.cpp src/calibrate.cpp src/simulate.cpp src/detect.cpp src/robot.cpp src/robot_workflow.cpp src/robot_demo.cpp src/info.cpp src/xray.cpp src/xray_workflow.cpp src/summaries.cpp src/laser.cpp
  PUBLIC_DEPS ignav::core ignav::robot ignav::xray ignav::laser ignav::calibration ignav::registration ignav::tracking ignav::sim ignav::imaging nlohmann_json::nlohmann_json
  PRIVATE_DEPS ignav::io ignav::streaming opencv_imgcodecs opencv_calib3d fmt::fmt)
