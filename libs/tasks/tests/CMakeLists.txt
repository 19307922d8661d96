# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(tasks_tests SOURCES robot_align_test.cpp xray_workflow_test.cpp laser_plane_test.cpp LIBS ignav::tasks ignav::io ignav::sim ignav::streaming opencv_imgcodecs)
