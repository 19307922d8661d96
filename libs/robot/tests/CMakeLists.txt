# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(robot_tests SOURCES needle_robot_test.cpp serial_arm_test.cpp LIBS ignav::robot)
