# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(sim_tests SOURCES lego_phantom_test.cpp simulated_tracker_test.cpp simulated_camera_test.cpp accuracy_experiment_test.cpp motions_test.cpp scene_test.cpp simulated_needle_robot_test.cpp spine_phantom_test.cpp
  LIBS ignav::sim opencv_aruco opencv_calib3d opencv_imgproc)
