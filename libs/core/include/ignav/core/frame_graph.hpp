// SPDX-License-Identifier: BSD-3-Clause
// The transform repository: named rigid transforms between frames, chained and inverted on demand.
#pragma once

#include <map>
#include <optional>
#include <string_view>
#include <vector>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"

namespace ignav {

/// The answer to a lookup: the chained transform, the frames it passed through and, when any link
/// on the path is time-stamped, the oldest stamp on it (the age of the answer).
struct FrameLookup {
  Rigid3 T_to_from = Rigid3::Identity();
  std::vector<FrameId> path;                 ///< from ... to
  std::optional<Clock::time_point> oldest;   ///< nullopt when every link is static
};

class FrameGraph {
 public:
  /// Adds or replaces the link between two frames (either direction replaces the same link).
  /// A link without a stamp is static (a calibration); with one it is a measurement.
  /// Linking a frame to itself is a contract violation.
  void set(const FrameTransform& link, std::optional<Clock::time_point> stamp = std::nullopt);
  /// The same, with the link given by its wire name ("StylusToReference" is T_reference_stylus).
  [[nodiscard]] Result<void> set(std::string_view wire, const Rigid3& T_to_from,
                                 std::optional<Clock::time_point> stamp = std::nullopt);

  /// Removes a link (e.g. a tool went out of view); returns whether it existed.
  bool remove(const FrameId& a, const FrameId& b);

  /// T_to_from through the shortest chain of links. not_found names both frames and what each one
  /// is connected to when no chain exists.
  [[nodiscard]] Result<FrameLookup> get(const FrameId& to, const FrameId& from) const;
  [[nodiscard]] Result<FrameLookup> get(std::string_view wire) const;

  [[nodiscard]] bool has_frame(const FrameId& frame) const;
  [[nodiscard]] std::vector<FrameId> frames() const;
  [[nodiscard]] std::size_t link_count() const { return links_.size(); }

 private:
  struct Link {
    Rigid3 T_first_second;  // the pair key is (first, second), first < second
    std::optional<Clock::time_point> stamp;
  };
  using Key = std::pair<FrameId, FrameId>;
  [[nodiscard]] std::vector<FrameId> neighbours(const FrameId& frame) const;
  [[nodiscard]] std::vector<FrameId> component(const FrameId& frame) const;

  std::map<Key, Link> links_;
};

}  // namespace ignav
