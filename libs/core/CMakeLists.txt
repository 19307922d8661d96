# SPDX-License-Identifier: BSD-3-Clause
ignav_add_module(core
  SOURCES src/result.cpp src/frames.cpp src/rigid.cpp src/frame_graph.cpp src/scalar_type.cpp src/volume.cpp src/mesh.cpp src/carm.cpp
          src/tracking_frame.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)
