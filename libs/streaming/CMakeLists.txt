# SPDX-License-Identifier: BSD-3-Clause
# Streaming: OpenIGTLink as pure functions on bytes (the reference library only in the tests).
ignav_add_module(streaming
  SOURCES src/igtl.cpp
  PUBLIC_DEPS ignav::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
