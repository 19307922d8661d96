// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/dwell.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ignav::registration {

void HoldDetector::Extent::take(const Eigen::Vector3d& p, Clock::time_point t) {
  sum += p;
  sum_sq += p.squaredNorm();
  ++hold.samples;
  hold.start = std::min(hold.start, t);
  hold.end = std::max(hold.end, t);
}

void HoldDetector::restart() {
  window_.clear();
  shed_.clear();
  recent_.clear();
}

Hold HoldDetector::Extent::finished() const {
  Hold h = hold;
  const double n = static_cast<double>(h.samples);
  h.mean = sum / n;
  h.rms_spread_mm = std::sqrt(std::max(0.0, sum_sq / n - h.mean.squaredNorm()));
  return h;
}

void HoldDetector::end_extent() {
  if (extent_ && keep_ended_) ended_.push_back(extent_->finished());
  extent_.reset();
}

std::optional<Hold> HoldDetector::add(const Eigen::Vector3d& p, Clock::time_point t) {
  if (!p.allFinite()) {
    restart();
    return std::nullopt;
  }
  // Frames that did not see the pointer, and a hole longer than max_gap since the last sample: it
  // was hidden, so the hold starts again. A hole alone is a slow tracker, up to max_silence. A
  // sample stamped before the last one (the clock went back, as when a replay starts over) starts
  // it again too: the held samples' times no longer measure the hold.
  if (!recent_.empty() && ((unseen_since_last_ && t - last_ > options_.max_gap) || t - last_ > options_.max_silence || t < last_)) {
    restart();
    end_extent();
  }
  unseen_since_last_ = false;
  last_ = t;
  // Tracker noise on the tip (the markers' jitter times the lever to the tip) is taken out by a
  // short moving average before the radius test; the capture averages the raw samples.
  recent_.emplace_back(t, p);
  while (t - recent_.front().first > options_.smoothing) recent_.erase(recent_.begin());
  Eigen::Vector3d smooth = Eigen::Vector3d::Zero();
  for (const auto& q : recent_) smooth += q.second;
  smooth /= static_cast<double>(recent_.size());
  if (last_capture_) {
    if ((smooth - *last_capture_).norm() < options_.rearm_mm) {  // still at the last touch
      if (extent_ && (p - *last_capture_).norm() <= options_.radius_mm) extent_->take(p, t);
      return std::nullopt;
    }
    last_capture_.reset();
    end_extent();
  }
  window_.push_back({t, p, smooth});
  // The hold goes on while every smoothed sample stays near their mean; when one leaves it, the
  // oldest are dropped until the rest fit, so the hold restarts from where the tip now rests.
  Eigen::Vector3d mean;
  const auto fits = [&] {
    mean.setZero();
    for (const auto& s : window_) mean += s.smooth;
    mean /= static_cast<double>(window_.size());
    return std::all_of(window_.begin(), window_.end(), [&](const Sample& s) { return (s.smooth - mean).norm() <= options_.radius_mm; });
  };
  while (!fits()) {
    shed_.push_back(window_.front());
    window_.erase(window_.begin());
  }
  while (!shed_.empty() && window_.front().t - shed_.front().t > options_.hold) shed_.pop_front();
  if (window_.size() < 2 || t - window_.front().t < options_.hold) return std::nullopt;

  // The capture: the raw samples near the smoothed hold (all of them if noise put none there).
  const auto near = [&](const Eigen::Vector3d& q, const Eigen::Vector3d& centre) { return (q - centre).norm() <= options_.radius_mm; };
  const bool any_near = std::any_of(window_.begin(), window_.end(), [&](const Sample& s) { return near(s.p, mean); });
  Extent held;
  held.hold.start = window_.front().t;
  held.hold.end = t;
  for (const auto& s : window_)
    if (!any_near || near(s.p, mean)) held.take(s.p, s.t);
  const Hold capture = held.finished();
  last_capture_ = capture.mean;
  // The whole hold, for take_ended: the capture, grown back over the samples shed just before it
  // that lie near it too (the tip came to rest before its smoothed position caught up).
  extent_ = held;
  for (auto s = shed_.rbegin(); s != shed_.rend() && near(s->p, capture.mean); ++s) extent_->take(s->p, s->t);
  window_.clear();
  shed_.clear();
  return capture;
}

void HoldDetector::unseen(Clock::time_point) { unseen_since_last_ = true; }

void HoldDetector::away() {
  restart();
  last_capture_.reset();
  end_extent();
}

double HoldDetector::progress() const {
  if (last_capture_ || window_.size() < 2) return 0.0;
  return std::clamp(std::chrono::duration<double>(window_.back().t - window_.front().t).count() / options_.hold.count(), 0.0, 1.0);
}

void HoldDetector::reset() {
  restart();
  unseen_since_last_ = false;
  last_capture_.reset();
  extent_.reset();
}

std::vector<Hold> HoldDetector::take_ended(bool end_data) {
  if (end_data) end_extent();
  return std::exchange(ended_, {});
}

Result<std::vector<Dwell>> find_dwells(std::span<const Eigen::Vector3d> tip, std::span<const double> t, const HoldOptions& options) {
  if (tip.size() != t.size()) return fail(Errc::invalid_argument, fmt::format("{} positions but {} timestamps", tip.size(), t.size()));
  if (!(options.radius_mm > 0) || !(options.hold.count() > 0)) {
    return fail(Errc::invalid_argument, fmt::format("dwell radius {} mm and duration {} s must be positive", options.radius_mm, options.hold.count()));
  }
  for (std::size_t i = 0; i < tip.size(); ++i) {
    if (!tip[i].allFinite() || !std::isfinite(t[i])) return fail(Errc::invalid_argument, fmt::format("sample {} is NaN or Inf", i));
    if (i > 0 && t[i] < t[i - 1]) {
      return fail(Errc::invalid_argument, fmt::format("timestamps go back at sample {} ({} s after {} s)", i, t[i], t[i - 1]));
    }
  }
  // The recording's seconds on the session clock, from an arbitrary origin.
  const auto at = [](double s) { return Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); };
  const auto seconds = [](Clock::time_point p) { return std::chrono::duration<double>(p.time_since_epoch()).count(); };
  HoldDetector detector(options, true);
  std::vector<Hold> holds;
  for (std::size_t i = 0; i < tip.size(); ++i) {
    (void)detector.add(tip[i], at(t[i]));
    for (auto& h : detector.take_ended()) holds.push_back(h);
  }
  for (auto& h : detector.take_ended(true)) holds.push_back(h);
  std::vector<Dwell> out;
  for (const auto& h : holds) out.push_back({h.mean, seconds(h.start), seconds(h.end), h.samples, h.rms_spread_mm});
  return out;
}

}  // namespace ignav::registration
