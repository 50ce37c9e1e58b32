// 3-vectors, unit quaternions and rotation conversions, in double precision, following the
// conventions of the HumanML3D format (see the motion-representation spec): quaternions are
// (w, x, y, z), products are Hamilton's, rotation matrices act on column vectors.
#pragma once

#include <array>
#include <cmath>
#include <string>

namespace flowmotion {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
inline Vec3 operator*(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, const Vec3& a) { return a * s; }
inline Vec3 operator/(const Vec3& a, double s) { return {a.x / s, a.y / s, a.z / s}; }
inline Vec3& operator+=(Vec3& a, const Vec3& b) { return a = a + b; }
inline Vec3& operator-=(Vec3& a, const Vec3& b) { return a = a - b; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// a / |a|; the zero vector stays zero (callers decide what a degenerate direction means).
Vec3 normalized(const Vec3& a);

// Row-major 3x3 matrix: m[row][column].
using Mat3 = std::array<std::array<double, 3>, 3>;

struct Quat {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;

  static Quat identity() { return {}; }
  Vec3 vector() const { return {x, y, z}; }
};

// Hamilton product: (a * b) rotates by b first, then by a.
inline Quat operator*(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline Quat conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }
// The format's inverse is the conjugate: every quaternion it handles is a unit one.
inline Quat inverse(const Quat& q) { return conjugate(q); }
inline double norm(const Quat& q) { return std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }
// q / |q|; throws std::invalid_argument for the zero quaternion, which is no rotation.
Quat normalized(const Quat& q);

// rot(q, v) = v + 2 (w (u x v) + u x (u x v)), u = (x, y, z): the spec's formula, exact for unit q.
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u = q.vector();
  const Vec3 uv = cross(u, v);
  return v + 2.0 * (q.w * uv + cross(u, uv));
}

// The rotation taking direction a onto direction b: normalise([|a||b| + a.b, a x b]).
// Where that formula degenerates, the result is still a rotation: identity when a or b is zero,
// a half turn about an axis perpendicular to a when they point in opposite directions.
Quat between(const Vec3& a, const Vec3& b);

// Rotation by angle_rad about a unit axis.
Quat from_axis_angle(const Vec3& axis, double angle_rad);

Mat3 to_matrix(const Quat& q);
// The unit quaternion of a rotation matrix, with w >= 0.
Quat from_matrix(const Mat3& m);

// The 6-D form: first column of the rotation matrix, then its second column
// (M00, M10, M20, M01, M11, M21).
using SixD = std::array<double, 6>;
SixD to_6d(const Quat& q);
// x = normalise(first 3); z = normalise(x cross last 3); y = z cross x; M = [x y z].
// Throws std::invalid_argument when the two columns are zero or parallel.
Quat from_6d(const SixD& six);

// Euler angles in degrees for an order of three distinct axes, e.g. "ZXY" (case-insensitive).
// Intrinsic, as BVH channel lists mean them: angles[i] turns about axis order[i], and
// q = R(order[0], angles[0]) * R(order[1], angles[1]) * R(order[2], angles[2]).
// Unknown orders throw std::invalid_argument.
Quat from_euler(const std::array<double, 3>& angles_deg, const std::string& order);
// The inverse of from_euler: middle angle in [-90, 90], the others in (-180, 180]; at gimbal lock
// (middle angle +-90) the last angle is 0.
std::array<double, 3> to_euler(const Quat& q, const std::string& order);

}  // namespace flowmotion
