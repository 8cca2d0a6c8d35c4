// The few rigid-body operations the multibody code needs: 3-vectors, unit
// quaternions (w, x, y, z), 3x3 matrices (row-major), rigid transforms.
#pragma once

#include <array>
#include <cmath>

#include "bb/multibody/multibody_model.hpp"

namespace bb::rigid {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // w, x, y, z
using Mat3 = std::array<double, 9>;  // row-major

inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

inline Quat mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
inline Quat conj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }
inline Quat normalized(const Quat& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}
// Rotation by `angle` about the unit `axis`.
inline Quat axis_angle(const Vec3& axis, double angle) {
  const double s = std::sin(0.5 * angle);
  return {std::cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s};
}

inline Mat3 to_matrix(const Quat& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}
inline Vec3 mul(const Mat3& m, const Vec3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
inline Vec3 rotate(const Quat& q, const Vec3& v) { return mul(to_matrix(q), v); }
// R M R^T
inline Mat3 rotate_tensor(const Mat3& r, const Mat3& m) {
  Mat3 rm{}, out{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) rm[3 * i + j] += r[3 * i + k] * m[3 * k + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) out[3 * i + j] += rm[3 * i + k] * r[3 * j + k];
  return out;
}

// x_parent = rotate(quat, x_child) + xyz: Pose is the child frame in the parent's.
inline Pose compose(const Pose& a, const Pose& b) {
  Pose out;
  out.xyz = add(a.xyz, rotate(a.quat, b.xyz));
  out.quat = normalized(mul(a.quat, b.quat));
  return out;
}
inline Vec3 transform_point(const Pose& p, const Vec3& v) { return add(p.xyz, rotate(p.quat, v)); }
inline Pose inverse(const Pose& p) {
  Pose out;
  out.quat = conj(p.quat);
  out.xyz = scale(rotate(out.quat, p.xyz), -1.0);
  return out;
}

}  // namespace bb::rigid
