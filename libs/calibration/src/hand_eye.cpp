// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/calibration/hand_eye.hpp"

#include <cmath>
#include <numbers>
#include <optional>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct Motion {
  Rigid3 A;  ///< gripper
  Rigid3 B;  ///< camera
};

/// Quaternion (w, x, y, z) as a 4-vector with w >= 0.
Eigen::Vector4d quat(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
  return v(0) < 0 ? Eigen::Vector4d(-v) : v;
}

/// q * p = left(q) p and p * q = right(q) p, quaternions as (w, x, y, z).
Eigen::Matrix4d left(const Eigen::Vector4d& q) {
  Eigen::Matrix4d L;
  L(0, 0) = q(0);
  L.block<1, 3>(0, 1) = -q.tail<3>().transpose();
  L.block<3, 1>(1, 0) = q.tail<3>();
  L.block<3, 3>(1, 1) = q(0) * Eigen::Matrix3d::Identity() + hat(q.tail<3>());
  return L;
}
Eigen::Matrix4d right(const Eigen::Vector4d& q) {
  Eigen::Matrix4d R;
  R(0, 0) = q(0);
  R.block<1, 3>(0, 1) = -q.tail<3>().transpose();
  R.block<3, 1>(1, 0) = q.tail<3>();
  R.block<3, 3>(1, 1) = q(0) * Eigen::Matrix3d::Identity() - hat(q.tail<3>());
  return R;
}

/// The right singular vectors of a tall matrix, smallest singular value last: through its QR
/// factor (C = QR, so C and R share them), which keeps the SVD small and as accurate as C's own.
Eigen::MatrixXd right_singular_vectors(const Eigen::MatrixXd& C) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(C);
  const Eigen::Index n = C.cols();
  const Eigen::MatrixXd R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  return Eigen::JacobiSVD<Eigen::MatrixXd>(R, Eigen::ComputeFullV).matrixV();
}

Eigen::Matrix3d rotation_of(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
}

/// Least-squares translation once the rotation is known: (R_A - I) t = R_X t_B - t_A.
Eigen::Vector3d translation_lsq(const std::vector<Motion>& motions, const Eigen::Matrix3d& RX) {
  Eigen::MatrixXd C(3 * motions.size(), 3);
  Eigen::VectorXd d(3 * motions.size());
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(3 * k);
    C.block<3, 3>(r, 0) = motions[k].A.linear() - Eigen::Matrix3d::Identity();
    d.segment<3>(r) = RX * motions[k].B.translation() - motions[k].A.translation();
  }
  return C.colPivHouseholderQr().solve(d);
}

/// A motion's unit rotation axes (gripper, camera) and angle; motions that barely turn have no axis.
struct Axes {
  Eigen::Vector3d a, b;
  double angle;
};
std::vector<Axes> motion_axes(const std::vector<Motion>& motions) {
  std::vector<Axes> out;
  for (const auto& m : motions) {
    const Eigen::Vector3d wa = so3_log(m.A.linear()), wb = so3_log(m.B.linear());
    if (wa.norm() < 1e-3 || wb.norm() < 1e-3) continue;
    out.push_back({wa.normalized(), wb.normalized(), wa.norm()});
  }
  return out;
}

/// Near a half turn a rotation's axis is known only up to its sign (R = 2 k k^T - I for k and -k).
/// Axes of motions that turn by less than 170 degrees are unambiguous; the rest get the sign that
/// agrees with a first estimate from those.
constexpr double kAmbiguousAngle = 170.0 / kDeg;

template <class Solve>
Eigen::Matrix3d with_half_turns_resolved(std::vector<Axes> axes, Solve solve) {
  std::vector<Axes> clear;
  for (const auto& x : axes) {
    if (x.angle < kAmbiguousAngle) clear.push_back(x);
  }
  if (clear.size() == axes.size()) return solve(axes);
  const Eigen::Matrix3d first = solve(clear.size() >= 2 ? clear : axes);
  for (auto& x : axes) {
    if (x.angle >= kAmbiguousAngle && x.a.dot(first * x.b) < 0) x.b = -x.b;
  }
  return solve(axes);
}

Eigen::Matrix3d shiu_ahmad(const std::vector<Motion>& motions) {
  // Shiu and Ahmad (1989): R_A = R_X R_B R_X^T leaves R_X free only by a turn about k_A,
  // R_X = Rot(k_A, beta) R_0 with R_0 any rotation taking k_B to k_A. Rot(k, beta) R_0 is linear in
  // (cos beta, sin beta): k k^T R_0 + cos beta (I - k k^T) R_0 + sin beta hat(k) R_0. Their linear
  // system in the cosines and sines, written for N motions: minimising sum |P_i y_i + q_i - vec R_X|^2
  // over the y_i = (cos, sin) leaves sum (I - H_i)(vec R_X - q_i) = 0, H_i the projection onto P_i.
  return with_half_turns_resolved(motion_axes(motions), [](const std::vector<Axes>& axes) {
    Eigen::Matrix<double, 9, 9> M = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> rhs = Eigen::Matrix<double, 9, 1>::Zero();
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    for (const auto& x : axes) {
      const Eigen::Matrix3d R0 = Eigen::Quaterniond::FromTwoVectors(x.b, x.a).toRotationMatrix();
      const Eigen::Matrix3d kk = x.a * x.a.transpose();
      Eigen::Matrix<double, 9, 2> P;
      P.col(0) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Eigen::Matrix3d((I - kk) * R0).data());
      P.col(1) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Eigen::Matrix3d(hat(x.a) * R0).data());
      const Eigen::Matrix<double, 9, 1> q = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Eigen::Matrix3d(kk * R0).data());
      const Eigen::Matrix<double, 9, 9> H = P * (P.transpose() * P).inverse() * P.transpose();
      const Eigen::Matrix<double, 9, 9> E = Eigen::Matrix<double, 9, 9>::Identity() - H;
      M += E;
      rhs += E * q;
    }
    const Eigen::Matrix<double, 9, 1> v = M.colPivHouseholderQr().solve(rhs);
    return orthonormalize(Eigen::Map<const Eigen::Matrix3d>(v.data()));
  });
}

Eigen::Matrix3d wang(const std::vector<Motion>& motions) {
  // Wang (1992): the rotation axes alone fix R_X, k_A = R_X k_B, and so do the cross products of two
  // motions' axes. Every axis and the cross product of each motion's axis with the next one's,
  // aligned by the orthogonal Procrustes solution.
  return with_half_turns_resolved(motion_axes(motions), [](const std::vector<Axes>& axes) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < axes.size(); ++i) {
      M += axes[i].a * axes[i].b.transpose();
      const auto& next = axes[(i + 1) % axes.size()];
      M += axes[i].a.cross(next.a) * axes[i].b.cross(next.b).transpose();
    }
    return orthonormalize(M);
  });
}

/// Near half turns, a motion's rotation vector (or quaternion) has no sign of its own: the camera's is
/// turned to agree with the gripper's through a first estimate of R_X, when there is one.
using Hint = std::optional<Eigen::Matrix3d>;
Eigen::Vector3d agree(const Eigen::Vector3d& a, Eigen::Vector3d b, const Hint& hint) {
  if (hint && a.dot(*hint * b) < 0) b = -b;
  return b;
}

Eigen::Matrix3d tsai_lenz(const std::vector<Motion>& motions, const Hint& hint) {
  // P = 2 sin(theta / 2) n; hat(P_A + P_B) P' = P_B - P_A, then P_X = 2 P' / sqrt(1 + |P'|^2).
  Eigen::MatrixXd C(3 * motions.size(), 3);
  Eigen::VectorXd d(3 * motions.size());
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const auto modified = [](const Eigen::Matrix3d& R) {
      const Eigen::Vector3d w = so3_log(R);
      const double theta = w.norm();
      return theta < 1e-12 ? Eigen::Vector3d(w) : Eigen::Vector3d(2 * std::sin(theta / 2) * w / theta);
    };
    const Eigen::Vector3d pa = modified(motions[k].A.linear()), pb = agree(pa, modified(motions[k].B.linear()), hint);
    const auto r = static_cast<Eigen::Index>(3 * k);
    C.block<3, 3>(r, 0) = hat(pa + pb);
    d.segment<3>(r) = pb - pa;
  }
  const Eigen::Vector3d p_prime = C.colPivHouseholderQr().solve(d);
  const Eigen::Vector3d p = 2 * p_prime / std::sqrt(1 + p_prime.squaredNorm());
  const double n2 = p.squaredNorm();
  return (1 - n2 / 2) * Eigen::Matrix3d::Identity() + 0.5 * (p * p.transpose() + std::sqrt(std::max(0.0, 4 - n2)) * hat(p));
}

Eigen::Matrix3d park_martin(const std::vector<Motion>& motions, const Hint& hint) {
  // alpha_k = R_X beta_k for the motions' logarithms: R_X = (M^T M)^-1/2 M^T with M = sum beta alpha^T,
  // i.e. the rotation nearest to M^T.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (const auto& m : motions) {
    const Eigen::Vector3d alpha = so3_log(m.A.linear());
    M += agree(alpha, so3_log(m.B.linear()), hint) * alpha.transpose();
  }
  return orthonormalize(M.transpose());
}

/// Per motion, the 4x4 block (L(q_A) - R(q_B)) with the two quaternions' signs made consistent
/// (a motion and its conjugate turn by the same angle, so their scalar parts agree; at a half turn
/// both are zero and the vector parts must agree through R_X).
Eigen::Vector4d agree(const Eigen::Vector4d& qa, Eigen::Vector4d qb, const Hint& hint) {
  if (hint && qa(0) * qb(0) + qa.tail<3>().dot(*hint * qb.tail<3>()) < 0) qb = -qb;
  return qb;
}
Eigen::Matrix4d quaternion_block(const Motion& m, const Hint& hint) {
  const Eigen::Vector4d qa = quat(m.A.linear()), qb = agree(qa, quat(m.B.linear()), hint);
  return left(qa) - right(qb);
}

Eigen::Matrix3d horaud_dornaika(const std::vector<Motion>& motions, const Hint& hint) {
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  for (const auto& m : motions) {
    const Eigen::Matrix4d C = quaternion_block(m, hint);
    S += C.transpose() * C;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(S);
  return rotation_of(eig.eigenvectors().col(0));
}

Eigen::Matrix3d chou_kamel(const std::vector<Motion>& motions, const Hint& hint) {
  Eigen::MatrixXd C(4 * motions.size(), 4);
  for (std::size_t k = 0; k < motions.size(); ++k) C.block<4, 4>(static_cast<Eigen::Index>(4 * k), 0) = quaternion_block(motions[k], hint);
  return rotation_of(right_singular_vectors(C).col(3));
}

Rigid3 andreff(const std::vector<Motion>& motions) {
  // Unknowns [vec(R_X); t_X; 1] (column-major vec): rotation rows (I (x) R_A - R_B^T (x) I) vec(R_X) = 0,
  // translation rows (R_A - I) t_X - (t_B^T (x) I) vec(R_X) + t_A = 0. The null vector, scaled so that its
  // last entry is one; the rotation part projected onto SO(3).
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(12 * motions.size(), 13);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(12 * k);
    const Eigen::Matrix3d& RA = motions[k].A.linear();
    const Eigen::Matrix3d& RB = motions[k].B.linear();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        C.block<3, 3>(r + 3 * a, 3 * b) += (a == b ? 1.0 : 0.0) * RA - RB(b, a) * I;  // I(x)R_A - R_B^T(x)I
        C.block<3, 3>(r + 9, 3 * b) -= motions[k].B.translation()(b) * (a == 0 ? I : Eigen::Matrix3d::Zero());
      }
    }
    C.block<3, 3>(r + 9, 9) = RA - I;
    C.block<3, 1>(r + 9, 12) = motions[k].A.translation();
  }
  Eigen::VectorXd x = right_singular_vectors(C).col(12);
  x /= x(12);
  Eigen::Matrix3d R_raw;
  for (int c = 0; c < 3; ++c) R_raw.col(c) = x.segment<3>(3 * c);
  Rigid3 X = Rigid3::Identity();
  X.linear() = orthonormalize(R_raw);
  // The projection changed R; the translation that goes with the projected rotation.
  X.translation() = translation_lsq(motions, X.linear());
  return X;
}

Rigid3 daniilidis(const std::vector<Motion>& motions, const Hint& hint) {
  // Dual quaternions (q, q') of each motion; per motion a 6x8 block in the unknown (q_X, q'_X).
  Eigen::MatrixXd T(6 * motions.size(), 8);
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const auto dual = [](const Rigid3& M) {
      const Eigen::Vector4d q = quat(M.linear());
      const Eigen::Vector4d t(0, M.translation().x(), M.translation().y(), M.translation().z());
      return std::pair{q, Eigen::Vector4d(0.5 * left(t) * q)};
    };
    const auto [qa, qa_d] = dual(motions[k].A);
    auto [qb, qb_d] = dual(motions[k].B);
    if (agree(qa, qb, hint) != qb) {
      qb = -qb;
      qb_d = -qb_d;
    }
    const Eigen::Vector3d a = qa.tail<3>(), b = qb.tail<3>(), ad = qa_d.tail<3>(), bd = qb_d.tail<3>();
    const auto r = static_cast<Eigen::Index>(6 * k);
    T.block<3, 8>(r, 0).setZero();
    T.block<3, 8>(r + 3, 0).setZero();
    T.block<3, 1>(r, 0) = a - b;
    T.block<3, 3>(r, 1) = hat(a + b);
    T.block<3, 1>(r + 3, 0) = ad - bd;
    T.block<3, 3>(r + 3, 1) = hat(ad + bd);
    T.block<3, 1>(r + 3, 4) = a - b;
    T.block<3, 3>(r + 3, 5) = hat(a + b);
  }
  const Eigen::MatrixXd V = right_singular_vectors(T);
  const Eigen::VectorXd v7 = V.col(6), v8 = V.col(7);
  const Eigen::Vector4d u1 = v7.head<4>(), w1 = v7.tail<4>(), u2 = v8.head<4>(), w2 = v8.tail<4>();
  // lambda1 v7 + lambda2 v8 with q.q = 1 and q.q' = 0: a quadratic in s = lambda1 / lambda2.
  const double qa = u1.dot(w1), qb = u1.dot(w2) + u2.dot(w1), qc = u2.dot(w2);
  std::array<double, 2> roots{};
  if (std::abs(qa) < 1e-15) {
    roots = {-qc / qb, -qc / qb};
  } else {
    const double disc = std::sqrt(std::max(0.0, qb * qb - 4 * qa * qc));
    roots = {(-qb + disc) / (2 * qa), (-qb - disc) / (2 * qa)};
  }
  double best_value = -1, best_s = roots[0];
  for (double s : roots) {
    const double value = s * s * u1.dot(u1) + 2 * s * u1.dot(u2) + u2.dot(u2);
    if (value > best_value) {
      best_value = value;
      best_s = s;
    }
  }
  const double l2 = 1.0 / std::sqrt(best_value), l1 = best_s * l2;
  const Eigen::Vector4d q = l1 * u1 + l2 * u2, qd = l1 * w1 + l2 * w2;
  Rigid3 X = Rigid3::Identity();
  X.linear() = rotation_of(q);
  // t = 2 q' q*, the vector part.
  const Eigen::Vector4d q_conj(q(0), -q(1), -q(2), -q(3));
  X.translation() = (2 * left(qd) * q_conj).tail<3>();
  return X;
}

}  // namespace

std::string_view to_string(HandEyeMethod m) {
  switch (m) {
    case HandEyeMethod::tsai_lenz: return "tsai_lenz";
    case HandEyeMethod::park_martin: return "park_martin";
    case HandEyeMethod::horaud_dornaika: return "horaud_dornaika";
    case HandEyeMethod::chou_kamel: return "chou_kamel";
    case HandEyeMethod::andreff: return "andreff";
    case HandEyeMethod::daniilidis: return "daniilidis";
    case HandEyeMethod::shiu_ahmad: return "shiu_ahmad";
    case HandEyeMethod::wang: return "wang";
  }
  return "unknown";
}

std::vector<HandEyeMethod> all_hand_eye_methods() {
  return {HandEyeMethod::tsai_lenz, HandEyeMethod::park_martin, HandEyeMethod::horaud_dornaika,
          HandEyeMethod::chou_kamel, HandEyeMethod::andreff, HandEyeMethod::daniilidis,
          HandEyeMethod::shiu_ahmad,      HandEyeMethod::wang};
}

Result<HandEyeResult> calibrate_hand_eye(std::span<const Rigid3> G, std::span<const Rigid3> C, HandEyeMethod method) {
  if (G.size() != C.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} gripper poses but {} camera poses; they pair up", G.size(), C.size()));
  }
  if (G.size() < 3) return fail(Errc::invalid_argument, fmt::format("hand-eye calibration needs at least 3 stations, got {}", G.size()));
  for (std::size_t i = 0; i < G.size(); ++i) {
    if (!is_rigid(G[i].matrix(), 1e-6) || !is_rigid(C[i].matrix(), 1e-6)) {
      return fail(Errc::invalid_argument, fmt::format("station {}: a pose is not rigid or not finite", i));
    }
  }
  std::vector<Motion> motions;
  for (std::size_t i = 0; i < G.size(); ++i) {
    for (std::size_t j = i + 1; j < G.size(); ++j) motions.push_back({G[j].inverse() * G[i], C[j] * C[i].inverse()});
  }
  // At least two motions must turn about clearly different axes: the widest angle between the
  // largest motion's axis and any other's (if every axis is within e of that one, no two axes are
  // more than 2e apart).
  std::vector<Eigen::Vector3d> axes;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();
  for (const auto& m : motions) {
    const Eigen::Vector3d w = so3_log(m.A.linear());
    if (w.norm() < 1e-3) continue;
    if (w.norm() > reference.norm()) reference = w;
    axes.push_back(w.normalized());
  }
  double widest = 0;
  if (!axes.empty()) {
    for (const auto& a : axes) widest = std::max(widest, reference.normalized().cross(a).norm());
  }
  if (widest < std::sin(2.0 / kDeg)) {
    return fail(Errc::ill_conditioned, fmt::format("the gripper's motions turn about (nearly) one axis (widest angle between "
                                                   "axes {:.2f} deg); move it about at least two clearly different axes",
                                                   std::asin(std::min(1.0, widest)) * kDeg));
  }
  // Half turns need a first R_X to give their rotation vectors and quaternions a sign.
  Hint hint;
  for (const auto& m : motions) {
    if (rotation_angle_rad(m.A.linear()) >= kAmbiguousAngle || rotation_angle_rad(m.B.linear()) >= kAmbiguousAngle) {
      hint = shiu_ahmad(motions);
      break;
    }
  }
  Rigid3 X = Rigid3::Identity();
  switch (method) {
    case HandEyeMethod::tsai_lenz: X.linear() = tsai_lenz(motions, hint); break;
    case HandEyeMethod::park_martin: X.linear() = park_martin(motions, hint); break;
    case HandEyeMethod::horaud_dornaika: X.linear() = horaud_dornaika(motions, hint); break;
    case HandEyeMethod::chou_kamel: X.linear() = chou_kamel(motions, hint); break;
    case HandEyeMethod::andreff: X = andreff(motions); break;
    case HandEyeMethod::daniilidis: X = daniilidis(motions, hint); break;
    case HandEyeMethod::shiu_ahmad: X.linear() = shiu_ahmad(motions); break;
    case HandEyeMethod::wang: X.linear() = wang(motions); break;
  }
  if (method != HandEyeMethod::andreff && method != HandEyeMethod::daniilidis) X.translation() = translation_lsq(motions, X.linear());
  if (!X.matrix().allFinite()) return fail(Errc::ill_conditioned, fmt::format("{} found no finite solution", to_string(method)));
  HandEyeResult out;
  out.T_gripper_camera = X;
  out.motions = motions.size();
  double rot = 0, trans = 0;
  for (const auto& m : motions) {
    const Rigid3 left_side = m.A * X, right_side = X * m.B;
    rot += std::pow(rotation_angle_rad(left_side, right_side) * kDeg, 2);
    trans += (left_side.translation() - right_side.translation()).squaredNorm();
  }
  out.rotation_rms_deg = std::sqrt(rot / static_cast<double>(motions.size()));
  out.translation_rms_mm = std::sqrt(trans / static_cast<double>(motions.size()));
  return out;
}

Result<std::vector<double>> hand_eye_leave_one_out_mm(std::span<const Rigid3> G, std::span<const Rigid3> C, HandEyeMethod method) {
  if (G.size() != C.size() || G.size() < 4) {
    return fail(Errc::invalid_argument, fmt::format("leave-one-out needs at least 4 paired stations, got {} and {}", G.size(), C.size()));
  }
  std::vector<double> out;
  for (std::size_t i = 0; i < G.size(); ++i) {
    std::vector<Rigid3> g, c;
    for (std::size_t k = 0; k < G.size(); ++k) {
      if (k == i) continue;
      g.push_back(G[k]);
      c.push_back(C[k]);
    }
    auto r = calibrate_hand_eye(g, c, method);
    if (!r) return fail(r.error().code, fmt::format("without station {}: {}", i, r.error().message));
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < g.size(); ++k) mean += (g[k] * r->T_gripper_camera * c[k]).translation() / static_cast<double>(g.size());
    out.push_back(((G[i] * r->T_gripper_camera * C[i]).translation() - mean).norm());
  }
  return out;
}

Result<RobotWorldHandEye> calibrate_robot_world_hand_eye(std::span<const Rigid3> G, std::span<const Rigid3> C) {
  if (G.size() != C.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} gripper poses but {} camera poses; they pair up", G.size(), C.size()));
  }
  if (G.size() < 3) return fail(Errc::invalid_argument, fmt::format("AX = ZB needs at least 3 stations, got {}", G.size()));
  for (std::size_t i = 0; i < G.size(); ++i) {
    if (!is_rigid(G[i].matrix(), 1e-6) || !is_rigid(C[i].matrix(), 1e-6)) {
      return fail(Errc::invalid_argument, fmt::format("station {}: a pose is not rigid or not finite", i));
    }
  }
  // The same richness test as AX = XB, on the motions between stations.
  double widest = 0;
  for (std::size_t a = 1; a < G.size(); ++a) {
    const Eigen::Vector3d wa = so3_log(G[0].linear().transpose() * G[a].linear());
    for (std::size_t b = a + 1; b < G.size(); ++b) {
      const Eigen::Vector3d wb = so3_log(G[0].linear().transpose() * G[b].linear());
      if (wa.norm() < 1e-3 || wb.norm() < 1e-3) continue;
      widest = std::max(widest, wa.normalized().cross(wb.normalized()).norm());
    }
  }
  if (widest < std::sin(2.0 / kDeg)) {
    return fail(Errc::ill_conditioned, "the gripper turns about (nearly) one axis; move it about at least two clearly different axes");
  }
  // (I (x) R_A) vec(R_X) - (R_B^T (x) I) vec(R_Z) = 0 per station, column-major vec.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(9 * G.size(), 18);
  for (std::size_t i = 0; i < G.size(); ++i) {
    const Eigen::Matrix3d RA = G[i].linear();
    const Eigen::Matrix3d RB = C[i].linear().transpose();
    const auto r = static_cast<Eigen::Index>(9 * i);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        if (a == b) K.block<3, 3>(r + 3 * a, 3 * b) = RA;
        K.block<3, 3>(r + 3 * a, 9 + 3 * b) = -RB(b, a) * I;
      }
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(K, Eigen::ComputeFullV);
  const Eigen::VectorXd v = svd.matrixV().col(17);
  Eigen::Matrix3d RX, RZ;
  for (int c = 0; c < 3; ++c) {
    RX.col(c) = v.segment<3>(3 * c);
    RZ.col(c) = v.segment<3>(9 + 3 * c);
  }
  // The null vector's scale and sign: R_X must have determinant +1.
  const double scale = std::cbrt(RX.determinant());
  if (!(std::abs(scale) > 1e-12)) return fail(Errc::ill_conditioned, "AX = ZB: the rotation system has no proper solution");
  RX /= scale;
  RZ /= scale;
  RobotWorldHandEye out;
  out.T_gripper_camera.linear() = orthonormalize(RX);
  out.T_base_target.linear() = orthonormalize(RZ);
  // [R_A  -I] [t_X; t_Z] = R_Z t_B - t_A.
  Eigen::MatrixXd T(3 * G.size(), 6);
  Eigen::VectorXd d(3 * G.size());
  for (std::size_t i = 0; i < G.size(); ++i) {
    const Rigid3 B = C[i].inverse();
    const auto r = static_cast<Eigen::Index>(3 * i);
    T.block<3, 3>(r, 0) = G[i].linear();
    T.block<3, 3>(r, 3) = -I;
    d.segment<3>(r) = out.T_base_target.linear() * B.translation() - G[i].translation();
  }
  const Eigen::VectorXd t = T.colPivHouseholderQr().solve(d);
  out.T_gripper_camera.translation() = t.head<3>();
  out.T_base_target.translation() = t.tail<3>();
  double rot = 0, trans = 0;
  for (std::size_t i = 0; i < G.size(); ++i) {
    const Rigid3 lhs = G[i] * out.T_gripper_camera, rhs = out.T_base_target * C[i].inverse();
    rot += std::pow(rotation_angle_rad(lhs, rhs) * kDeg, 2);
    trans += (lhs.translation() - rhs.translation()).squaredNorm();
  }
  out.rotation_rms_deg = std::sqrt(rot / static_cast<double>(G.size()));
  out.translation_rms_mm = std::sqrt(trans / static_cast<double>(G.size()));
  return out;
}

}  // namespace ignav::calibration
