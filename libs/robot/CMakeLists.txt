# SPDX-License-Identifier: BSD-3-Clause
# Robots: the needle robot's kinematics (two parallel stages), its limits and path alignment, serial
# arms in Denavit-Hartenberg form (the UR5), and
# the NeedleRobot interface with its lifecycle. The simulated twin is sim's.
ignav_add_module(robot
  SOURCES src/robot.cpp src/needle_robot.cpp src/serial_arm.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt)
