// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/frame_graph.hpp"

#include <algorithm>
#include <deque>
#include <set>
#include <string>

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav {

namespace {
std::string join_names(const std::vector<FrameId>& frames) {
  std::string out;
  for (const FrameId& f : frames) {
    if (!out.empty()) out += ", ";
    out += f.name;
  }
  return out;
}
}  // namespace

void FrameGraph::set(const FrameTransform& link, std::optional<Clock::time_point> stamp) {
  IGNAV_EXPECTS(link.to != link.from);
  IGNAV_EXPECTS(!link.to.name.empty() && !link.from.name.empty());
  if (link.to < link.from) {
    links_[{link.to, link.from}] = Link{link.T_to_from, stamp};
  } else {
    links_[{link.from, link.to}] = Link{invert(link.T_to_from), stamp};
  }
}

Result<void> FrameGraph::set(std::string_view wire, const Rigid3& T_to_from,
                             std::optional<Clock::time_point> stamp) {
  const auto frames = parse_wire_name(wire);
  if (!frames || frames->to == frames->from) {
    return fail(Errc::invalid_argument,
                fmt::format("'{}' is not a transform name of the form FromToTo (e.g. StylusToReference)", wire));
  }
  set(FrameTransform{frames->to, frames->from, T_to_from}, stamp);
  return {};
}

bool FrameGraph::remove(const FrameId& a, const FrameId& b) {
  return links_.erase(a < b ? Key{a, b} : Key{b, a}) > 0;
}

bool FrameGraph::has_frame(const FrameId& frame) const {
  return std::any_of(links_.begin(), links_.end(),
                     [&](const auto& kv) { return kv.first.first == frame || kv.first.second == frame; });
}

std::vector<FrameId> FrameGraph::frames() const {
  std::set<FrameId> all;
  for (const auto& [key, link] : links_) {
    all.insert(key.first);
    all.insert(key.second);
  }
  return {all.begin(), all.end()};
}

std::vector<FrameId> FrameGraph::neighbours(const FrameId& frame) const {
  std::vector<FrameId> out;
  for (const auto& [key, link] : links_) {
    if (key.first == frame) out.push_back(key.second);
    if (key.second == frame) out.push_back(key.first);
  }
  return out;
}

std::vector<FrameId> FrameGraph::component(const FrameId& frame) const {
  std::set<FrameId> seen{frame};
  std::deque<FrameId> queue{frame};
  while (!queue.empty()) {
    const FrameId current = queue.front();
    queue.pop_front();
    for (const FrameId& n : neighbours(current)) {
      if (seen.insert(n).second) queue.push_back(n);
    }
  }
  return {seen.begin(), seen.end()};
}

Result<FrameLookup> FrameGraph::get(const FrameId& to, const FrameId& from) const {
  if (to == from) return FrameLookup{Rigid3::Identity(), {from}, std::nullopt};
  // Breadth-first search from `from`; the graph is small (tens of frames), so clarity wins.
  std::map<FrameId, FrameId> parent;
  std::deque<FrameId> queue{from};
  parent.emplace(from, from);
  while (!queue.empty() && !parent.contains(to)) {
    const FrameId current = queue.front();
    queue.pop_front();
    for (const FrameId& n : neighbours(current)) {
      if (parent.emplace(n, current).second) queue.push_back(n);
    }
  }
  if (!parent.contains(to)) {
    const bool from_known = has_frame(from);
    const bool to_known = has_frame(to);
    return fail(Errc::not_found,
                fmt::format("no chain of transforms from frame '{}' to frame '{}': '{}' {}; '{}' {}", from.name,
                            to.name, from.name,
                            from_known ? "is connected to " + join_names(component(from)) : std::string("is unknown"),
                            to.name,
                            to_known ? "is connected to " + join_names(component(to)) : std::string("is unknown")));
  }
  FrameLookup out;
  for (FrameId f = to;; f = parent.at(f)) {
    out.path.push_back(f);
    if (f == from) break;
  }
  std::reverse(out.path.begin(), out.path.end());  // from ... to
  // Chain T_to_from = T_{n}_{n-1} * ... * T_{1}_{0}.
  for (std::size_t i = 1; i < out.path.size(); ++i) {
    const FrameId& a = out.path[i - 1];  // source
    const FrameId& b = out.path[i];      // destination
    const bool stored_forward = b < a;   // stored as T_first_second with first < second
    const Link& link = links_.at(stored_forward ? Key{b, a} : Key{a, b});
    const Rigid3 T_b_a = stored_forward ? link.T_first_second : invert(link.T_first_second);
    out.T_to_from = T_b_a * out.T_to_from;
    if (link.stamp && (!out.oldest || *link.stamp < *out.oldest)) out.oldest = link.stamp;
  }
  return out;
}

Result<FrameLookup> FrameGraph::get(std::string_view wire) const {
  const auto frames = parse_wire_name(wire);
  if (!frames) {
    return fail(Errc::invalid_argument,
                fmt::format("'{}' is not a transform name of the form FromToTo (e.g. StylusToReference)", wire));
  }
  return get(frames->to, frames->from);
}

}  // namespace ignav
