# SPDX-License-Identifier: BSD-3-Clause
ignav_add_module(sim
  SOURCES src/lego_phantom.cpp src/simulated_tracker.cpp src/simulated_camera.cpp src/simulated_camera_source.cpp
    src/simulated_tracker_source.cpp src/accuracy_experiment.cpp src/motions.cpp src/scene.cpp src/needle_holder.cpp src/simulated_needle_robot.cpp src/meshes.cpp src/spine_phantom.cpp src/simulated_carm.cpp src/line_laser.cpp
  PUBLIC_DEPS ignav::core ignav::io ignav::tracking ignav::robot ignav::xray ignav::laser opencv_core Threads::Threads
  PRIVATE_DEPS fmt::fmt opencv_imgproc opencv_aruco TBB::tbb)
