# SPDX-License-Identifier: BSD-3-Clause
# Navigation: where the pointer's tip is in the image, whether that can be shown as current, and
# how far and which way it is from the plan. Pure functions on poses; the app shows them.
ignav_add_module(navigation
  SOURCES src/guidance.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt)
