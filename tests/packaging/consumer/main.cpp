// SPDX-License-Identifier: BSD-3-Clause
// Uses installed headers and libraries of three modules; exits 0 only when they work together.
#include <cstdio>

#include "ignav/core/frame_graph.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/sim/lego_phantom.hpp"

int main() {
  ignav::FrameGraph graph;
  if (!graph.set("StylusToTracker", ignav::Rigid3::Identity())) return 1;
  const auto T = ignav::io::parse_matrices("1 0 0 5 0 1 0 0 0 0 1 0 0 0 0 1");
  if (!T || (*T)[0](0, 3) != 5.0) return 1;
  ignav::sim::LegoPhantomOptions options;
  options.spacing_mm = Eigen::Vector3d::Constant(4.0);
  const auto phantom = ignav::sim::make_lego_phantom_ct(options);
  if (!phantom || phantom->truth.fiducials.empty()) return 1;
  std::puts("consumer OK");
  return 0;
}
