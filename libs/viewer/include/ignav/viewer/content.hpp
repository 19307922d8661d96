// SPDX-License-Identifier: BSD-3-Clause
// What the page loads besides the state stream: the CT (as NIfTI, with its description) and its
// isosurface at the threshold the page asks for.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/streaming/web_server.hpp"

namespace ignav::viewer {

/// The volume as the page gets it: halved in-plane (2 x 2 means) until it holds at most max_voxels,
/// so software WebGL keeps up; the same patient geometry. The full volume stays with the server.
[[nodiscard]] Volume viewer_volume(const Volume& volume, std::size_t max_voxels);

/// The CT for the page: encoded once as NIfTI, with the JSON that describes it (TS CtDescription:
/// name, dimensions, spacing, origin, direction, the URL it is served at, a suggested window, the
/// value range).
struct ServedVolume {
  std::shared_ptr<const std::string> nifti;
  nlohmann::json description;
};
[[nodiscard]] Result<ServedVolume> serve_volume(const Volume& volume, const std::string& name, std::size_t max_voxels);

/// The CT's isosurface for the page, at the threshold its query asks for (`threshold=-300`, HU;
/// -300 without one), built with VTK's flying edges on a volume averaged to 2 million voxels and
/// encoded by encode_mesh. The last surface is kept, so asking again costs nothing. A threshold
/// that is not a number is a 400; one that finds no surface a 404.
class SurfaceServer {
 public:
  explicit SurfaceServer(const Volume& volume) : volume_(volume) {}
  [[nodiscard]] streaming::web::Response get(const std::string& query);

 private:
  const Volume& volume_;
  std::mutex mutex_;
  double threshold_ = 0;
  std::shared_ptr<const std::string> body_;
};

}  // namespace ignav::viewer
