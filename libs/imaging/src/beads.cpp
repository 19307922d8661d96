// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/imaging/beads.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>

#include <fmt/format.h>

namespace ignav::imaging {
namespace {

using Box = std::array<std::array<std::size_t, 3>, 2>;  ///< first and last voxel, inclusive

/// The voxels above a threshold within a box, as sorted linear indices, and their components.
struct Components {
  std::vector<std::size_t> voxels;       ///< sorted
  std::vector<std::int32_t> label;       ///< per voxel, its component
  std::vector<std::vector<std::size_t>> members;  ///< per component, positions into `voxels`
};

Components label_components(const Volume& v, float threshold, const Box& box, Connectivity connectivity) {
  Components c;
  const auto [nx, ny, nz] = v.dimensions;
  for (std::size_t k = box[0][2]; k <= box[1][2]; ++k)
    for (std::size_t j = box[0][1]; j <= box[1][1]; ++j) {
      const float* row = v.voxels.data() + v.index(0, j, k);
      for (std::size_t i = box[0][0]; i <= box[1][0]; ++i)
        if (row[i] >= threshold) c.voxels.push_back(v.index(i, j, k));
    }
  c.label.assign(c.voxels.size(), -1);
  const auto find = [&](std::size_t index) -> std::ptrdiff_t {
    const auto it = std::lower_bound(c.voxels.begin(), c.voxels.end(), index);
    return it != c.voxels.end() && *it == index ? it - c.voxels.begin() : -1;
  };
  std::vector<std::size_t> stack;
  for (std::size_t seed = 0; seed < c.voxels.size(); ++seed) {
    if (c.label[seed] >= 0) continue;
    const auto id = static_cast<std::int32_t>(c.members.size());
    c.members.emplace_back();
    c.label[seed] = id;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::size_t at = stack.back();
      stack.pop_back();
      c.members.back().push_back(at);
      const std::size_t index = c.voxels[at];
      const std::size_t i = index % nx, j = (index / nx) % ny, k = index / (nx * ny);
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int steps = std::abs(di) + std::abs(dj) + std::abs(dk);
            if (steps == 0 || (connectivity == Connectivity::faces && steps > 1)) continue;
            const auto ii = static_cast<std::ptrdiff_t>(i) + di, jj = static_cast<std::ptrdiff_t>(j) + dj, kk = static_cast<std::ptrdiff_t>(k) + dk;
            if (ii < 0 || jj < 0 || kk < 0 || ii >= static_cast<std::ptrdiff_t>(nx) || jj >= static_cast<std::ptrdiff_t>(ny) ||
                kk >= static_cast<std::ptrdiff_t>(nz))
              continue;
            const auto n = find(v.index(static_cast<std::size_t>(ii), static_cast<std::size_t>(jj), static_cast<std::size_t>(kk)));
            if (n < 0 || c.label[static_cast<std::size_t>(n)] >= 0) continue;
            c.label[static_cast<std::size_t>(n)] = id;
            stack.push_back(static_cast<std::size_t>(n));
          }
    }
  }
  return c;
}

std::array<std::size_t, 3> ijk_of(const Volume& v, std::size_t index) {
  const std::size_t nx = v.dimensions[0], ny = v.dimensions[1];
  return {index % nx, (index / nx) % ny, index / (nx * ny)};
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

/// The share of a bead's mass (a sphere of radius r blurred by a Gaussian of sigma, both mm) that
/// lies below u along one axis, tabulated: the slices' sums of a bead are differences of it.
class SliceProfile {
 public:
  SliceProfile(double r, double sigma) : lo_(-r - 4 * sigma - 1e-3), step_((2 * r + 8 * sigma + 2e-3) / 2000) {
    std::vector<double> density(2001, 0.0);
    for (std::size_t n = 0; n < density.size(); ++n) {
      const double u = lo_ + step_ * static_cast<double>(n);
      if (sigma <= 0) {
        density[n] = std::max(0.0, r * r - u * u);
        continue;
      }
      for (int m = -40; m <= 40; ++m) {  // the sphere's area profile, blurred
        const double z = u + 0.1 * m * sigma;
        density[n] += std::max(0.0, r * r - z * z) * std::exp(-0.5 * 0.01 * m * m);
      }
    }
    cdf_.assign(density.size(), 0.0);
    for (std::size_t n = 1; n < density.size(); ++n) cdf_[n] = cdf_[n - 1] + 0.5 * (density[n] + density[n - 1]);
    for (auto& x : cdf_) x /= cdf_.back();
  }
  [[nodiscard]] double below(double u) const {
    const double f = (u - lo_) / step_;
    if (f <= 0) return 0.0;
    if (f >= static_cast<double>(cdf_.size() - 1)) return 1.0;
    const auto n = static_cast<std::size_t>(f);
    return cdf_[n] + (f - static_cast<double>(n)) * (cdf_[n + 1] - cdf_[n]);
  }

 private:
  double lo_, step_;
  std::vector<double> cdf_;
};

/// The bead's centre along one voxel axis, from its slices' sums of weight (slice t at t * h mm
/// from the peak): the position c where the profile's slice integrals, scaled, fit them best. A
/// centroid of so few slices is pulled towards the nearest slice centre; the fit is not.
double fit_along(const std::vector<std::pair<std::ptrdiff_t, double>>& sums, double h, const SliceProfile& profile, double start) {
  const auto misfit = [&](double c) {
    double sm = 0, mm = 0, ss = 0;
    for (const auto& [t, s] : sums) {
      const double m = profile.below((t + 0.5) * h - c) - profile.below((t - 0.5) * h - c);
      sm += s * m;
      mm += m * m;
      ss += s * s;
    }
    return mm > 0 ? ss - sm * sm / mm : ss;
  };
  double a = start - h, b = start + h;  // golden-section search over a slice either side
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = misfit(x1), f2 = misfit(x2);
  for (int it = 0; it < 40; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = misfit(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = misfit(x2);
    }
  }
  return 0.5 * (a + b);
}

/// The sub-voxel centre of the component whose brightest voxel is `peak`, its expected error and
/// the background's noise; voxels of other components are left out of both.
struct Centre {
  Eigen::Vector3d p_lps_mm;
  double error_mm;
  double noise_hu;
};

Centre weighted_centre(const Volume& v, std::size_t peak, double radius_mm, const Components& c, std::int32_t own,
                       const std::array<SliceProfile, 3>& profiles, const std::vector<Eigen::Vector3d>& other_peaks) {
  const Affine3 T = v.T_lps_ijk();
  const auto centre = ijk_of(v, peak);
  const Eigen::Vector3d p_peak = T * Eigen::Vector3d(static_cast<double>(centre[0]), static_cast<double>(centre[1]), static_cast<double>(centre[2]));
  const double ring_mm = radius_mm + 2.0 * v.spacing_mm.maxCoeff();
  // A neighbouring bead's blur reaches below the threshold: voxels nearer another component's
  // peak than this one's are that bead's, for the centre and for the background both.
  std::vector<Eigen::Vector3d> near;
  for (const auto& q : other_peaks)
    if ((q - p_peak).norm() < 2 * ring_mm && (q - p_peak).norm() > 1e-9) near.push_back(q);
  std::array<std::ptrdiff_t, 3> reach{};
  for (int a = 0; a < 3; ++a) reach[static_cast<std::size_t>(a)] = static_cast<std::ptrdiff_t>(std::ceil(ring_mm / v.spacing_mm[a]));
  struct Sample {
    Eigen::Vector3d p;
    double hu;
    std::array<std::ptrdiff_t, 3> offset;  ///< from the peak, in voxels
  };
  std::vector<Sample> inside;
  std::vector<double> ring;
  for (std::ptrdiff_t dk = -reach[2]; dk <= reach[2]; ++dk)
    for (std::ptrdiff_t dj = -reach[1]; dj <= reach[1]; ++dj)
      for (std::ptrdiff_t di = -reach[0]; di <= reach[0]; ++di) {
        const std::ptrdiff_t i = static_cast<std::ptrdiff_t>(centre[0]) + di, j = static_cast<std::ptrdiff_t>(centre[1]) + dj,
                             k = static_cast<std::ptrdiff_t>(centre[2]) + dk;
        if (i < 0 || j < 0 || k < 0 || i >= static_cast<std::ptrdiff_t>(v.dimensions[0]) || j >= static_cast<std::ptrdiff_t>(v.dimensions[1]) ||
            k >= static_cast<std::ptrdiff_t>(v.dimensions[2]))
          continue;
        const std::size_t index = v.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j), static_cast<std::size_t>(k));
        const auto it = std::lower_bound(c.voxels.begin(), c.voxels.end(), index);
        if (it != c.voxels.end() && *it == index && c.label[static_cast<std::size_t>(it - c.voxels.begin())] != own) continue;  // another bead
        const Eigen::Vector3d p = T * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const double r = (p - p_peak).norm();
        if (std::any_of(near.begin(), near.end(), [&](const Eigen::Vector3d& q) { return (p - q).norm() < r; })) continue;
        if (r <= radius_mm) inside.push_back({p, v.voxels[index], {di, dj, dk}});
        else if (r <= ring_mm) ring.push_back(v.voxels[index]);
      }
  const double background = median(ring);
  std::vector<double> deviations;
  for (const double h : ring) deviations.push_back(std::abs(h - background));
  const double noise = 1.4826 * median(deviations);
  double w_sum = 0;
  Eigen::Vector3d p_sum = Eigen::Vector3d::Zero();
  for (const auto& s : inside) {
    const double w = std::max(0.0, s.hu - background);
    w_sum += w;
    p_sum += w * s.p;
  }
  if (!(w_sum > 0)) return {p_peak, v.spacing_mm.norm(), noise};
  const Eigen::Vector3d centroid = p_sum / w_sum;
  double spread = 0;
  for (const auto& s : inside)
    if (s.hu > background) spread += (s.p - centroid).squaredNorm();
  // Along each voxel axis, the position the bead's slice profile fits best.
  const Eigen::Vector3d centroid_ijk = T.inverse() * centroid;
  Eigen::Vector3d ijk;
  for (std::size_t a = 0; a < 3; ++a) {
    std::map<std::ptrdiff_t, double> by_slice;
    for (const auto& s : inside) by_slice[s.offset[a]] += std::max(0.0, s.hu - background);
    const std::vector<std::pair<std::ptrdiff_t, double>> sums(by_slice.begin(), by_slice.end());
    const double h = v.spacing_mm[static_cast<Eigen::Index>(a)];
    const double start = (centroid_ijk[static_cast<Eigen::Index>(a)] - static_cast<double>(centre[a])) * h;
    ijk[static_cast<Eigen::Index>(a)] = static_cast<double>(centre[a]) + fit_along(sums, h, profiles[a], start) / h;
  }
  return {T * ijk, noise * std::sqrt(spread) / w_sum, noise};
}

Box whole(const Volume& v) { return {{{0, 0, 0}, {v.dimensions[0] - 1, v.dimensions[1] - 1, v.dimensions[2] - 1}}}; }

}  // namespace

Result<BeadDetection> detect_beads(const Volume& ct, const BeadDetectionOptions& o) {
  if (ct.voxel_count() == 0 || ct.voxels.size() != ct.voxel_count()) return fail(Errc::invalid_argument, "the CT has no voxels");
  if (!(o.diameter_mm > 0) || !std::isfinite(o.diameter_mm))
    return fail(Errc::invalid_argument, fmt::format("the bead diameter {} mm must be positive", o.diameter_mm));
  if (!std::isfinite(o.low_threshold_hu) || !std::isfinite(o.high_threshold_hu) || o.low_threshold_hu > o.high_threshold_hu)
    return fail(Errc::invalid_argument, fmt::format("thresholds {} HU (low) and {} HU (high) must be finite, the low one not above the high one",
                                                    o.low_threshold_hu, o.high_threshold_hu));
  if (!(o.psf_sigma_mm.minCoeff() >= 0) || !o.psf_sigma_mm.allFinite())
    return fail(Errc::invalid_argument, "the point spread's sigma must be finite and not negative on every axis");
  if (!(o.roi_margin_mm >= 0) || !std::isfinite(o.roi_margin_mm))
    return fail(Errc::invalid_argument, fmt::format("the margin {} mm must be a length", o.roi_margin_mm));

  BeadDetection out;
  // What a bead leaves above the threshold: at least a voxel; at most its sphere grown by a voxel on
  // every side (blur and partial volume), twice over.
  const Eigen::Vector3d s = ct.spacing_mm;
  const double voxel_mm3 = s.prod();
  const double grown = (o.diameter_mm + 2 * s.x()) * (o.diameter_mm + 2 * s.y()) * (o.diameter_mm + 2 * s.z()) * std::numbers::pi / 6;
  out.min_voxels = o.min_voxels > 0 ? o.min_voxels : 1;
  out.max_voxels = o.max_voxels > 0 ? o.max_voxels : static_cast<std::size_t>(std::ceil(2.0 * grown / voxel_mm3));
  const double radius_mm = 0.5 * o.diameter_mm + 1.5 * s.maxCoeff();
  const std::array<SliceProfile, 3> profiles{SliceProfile(0.5 * o.diameter_mm, o.psf_sigma_mm.x()), SliceProfile(0.5 * o.diameter_mm, o.psf_sigma_mm.y()),
                                             SliceProfile(0.5 * o.diameter_mm, o.psf_sigma_mm.z())};

  // Stage 1: the certain beads over the whole volume, and the volume of interest around them.
  Box roi = whole(ct);
  if (o.two_stage) {
    const auto high = label_components(ct, static_cast<float>(o.high_threshold_hu), whole(ct), o.connectivity);
    bool any = false;
    std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (const auto& m : high.members) {
      if (m.size() < out.min_voxels || m.size() > out.max_voxels) continue;
      any = true;
      for (const auto at : m) {
        const auto ijk = ijk_of(ct, high.voxels[at]);
        for (std::size_t a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], static_cast<double>(ijk[a]));
          hi[a] = std::max(hi[a], static_cast<double>(ijk[a]));
        }
      }
    }
    if (any) {
      for (std::size_t a = 0; a < 3; ++a) {
        const double grow = std::ceil(o.roi_margin_mm / s[static_cast<Eigen::Index>(a)]);
        roi[0][a] = static_cast<std::size_t>(std::max(0.0, lo[a] - grow));
        roi[1][a] = static_cast<std::size_t>(std::min(static_cast<double>(ct.dimensions[a] - 1), hi[a] + grow));
      }
    }
  }
  out.roi_first = roi[0];
  out.roi_last = roi[1];

  // Stage 2: every candidate at the low threshold within it, filtered by size and extent.
  const auto low = label_components(ct, static_cast<float>(o.low_threshold_hu), roi, o.connectivity);
  if (low.voxels.empty()) {  // the volume of interest is the whole volume unless certain beads (above the low threshold) were found
    const float brightest = *std::max_element(ct.voxels.begin(), ct.voxels.end());
    return fail(Errc::not_found, fmt::format("no voxel reaches {} HU (the brightest is {:.0f} HU): no metal beads; is this a CT of the holder?",
                                             o.low_threshold_hu, brightest));
  }
  out.components = low.members.size();
  const Affine3 T_lps_ijk = ct.T_lps_ijk();
  std::vector<std::size_t> peak_of;    // every component's brightest voxel
  std::vector<Eigen::Vector3d> peaks;  // and where it is
  for (const auto& m : low.members) {
    std::size_t best = low.voxels[m.front()];
    for (const auto at : m)
      if (ct.voxels[low.voxels[at]] > ct.voxels[best]) best = low.voxels[at];
    peak_of.push_back(best);
    const auto ijk = ijk_of(ct, best);
    peaks.push_back(T_lps_ijk * Eigen::Vector3d(static_cast<double>(ijk[0]), static_cast<double>(ijk[1]), static_cast<double>(ijk[2])));
  }
  std::vector<double> noises;
  for (std::size_t id = 0; id < low.members.size(); ++id) {
    const auto& m = low.members[id];
    if (m.size() < out.min_voxels) {
      ++out.too_small;
      continue;
    }
    if (m.size() > out.max_voxels) {
      ++out.too_large;
      continue;
    }
    std::array<std::size_t, 3> first = ijk_of(ct, low.voxels[m.front()]), last = first;
    const std::size_t peak = peak_of[id];
    for (const auto at : m) {
      const auto ijk = ijk_of(ct, low.voxels[at]);
      for (std::size_t a = 0; a < 3; ++a) {
        first[a] = std::min(first[a], ijk[a]);
        last[a] = std::max(last[a], ijk[a]);
      }
    }
    bool long_one = false;
    for (std::size_t a = 0; a < 3; ++a) {
      const double extent_mm = static_cast<double>(last[a] - first[a] + 1) * s[static_cast<Eigen::Index>(a)];
      long_one = long_one || extent_mm > o.diameter_mm + 2.0 * s[static_cast<Eigen::Index>(a)] + 1e-9;
    }
    if (long_one) {
      ++out.too_long;
      continue;
    }
    const auto c = weighted_centre(ct, peak, radius_mm, low, static_cast<std::int32_t>(id), profiles, peaks);
    Bead b;
    b.p_lps_mm = c.p_lps_mm;
    b.peak_hu = ct.voxels[peak];
    b.voxels = m.size();
    b.expected_error_mm = c.error_mm;
    b.certain = b.peak_hu >= o.high_threshold_hu;
    out.certain += b.certain ? 1 : 0;
    noises.push_back(c.noise_hu);
    out.beads.push_back(b);
  }
  std::sort(out.beads.begin(), out.beads.end(), [](const Bead& a, const Bead& b) { return a.peak_hu > b.peak_hu; });
  out.noise_hu = median(noises);
  return out;
}

}  // namespace ignav::imaging
