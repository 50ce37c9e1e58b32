#include "flowmotion/motion/quaternion.hpp"
#include "flowmotion/common/numbers.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace flowmotion {

namespace {

constexpr double kDegreesPerRadian = 180.0 / kPi;
// Below this relative size a quaternion from between() is treated as the opposite-directions case.
constexpr double kOppositeTolerance = 1e-12;
// cos(middle angle) below this is gimbal lock in to_euler.
constexpr double kGimbalTolerance = 1e-9;

// A Tait-Bryan order as axis indices (0 = X, 1 = Y, 2 = Z) and the sign of its permutation.
struct EulerOrder {
  std::array<int, 3> axes;
  double parity;  // +1 for the cyclic orders XYZ, YZX, ZXY; -1 for the others
};

EulerOrder parse_order(const std::string& order) {
  EulerOrder parsed{};
  bool valid = order.size() == 3;
  for (size_t i = 0; valid && i < 3; ++i) {
    const char axis = static_cast<char>(std::toupper(static_cast<unsigned char>(order[i])));
    if (axis < 'X' || axis > 'Z') valid = false;
    else parsed.axes[i] = axis - 'X';
  }
  if (valid) {
    const auto& a = parsed.axes;
    valid = a[0] != a[1] && a[1] != a[2] && a[0] != a[2];
  }
  if (!valid)
    throw std::invalid_argument("unknown Euler order '" + order +
                                "': expected three distinct axes, one of XYZ, XZY, YXZ, YZX, ZXY, ZYX");
  parsed.parity = (parsed.axes[1] == (parsed.axes[0] + 1) % 3) ? 1.0 : -1.0;
  return parsed;
}

Vec3 unit_axis(int axis) {
  Vec3 v;
  (axis == 0 ? v.x : axis == 1 ? v.y : v.z) = 1.0;
  return v;
}

// A unit vector perpendicular to a (a non-zero).
Vec3 perpendicular(const Vec3& a) {
  const double ax = std::abs(a.x), ay = std::abs(a.y), az = std::abs(a.z);
  const int least_aligned = (ax <= ay && ax <= az) ? 0 : (ay <= az ? 1 : 2);
  return normalized(cross(a, unit_axis(least_aligned)));
}

}  // namespace

Vec3 normalized(const Vec3& a) {
  const double n = norm(a);
  return n > 0.0 ? a / n : a;
}

Quat normalized(const Quat& q) {
  const double n = norm(q);
  if (!(n > 0.0)) throw std::invalid_argument("cannot normalise a zero (or NaN) quaternion");
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}

Quat between(const Vec3& a, const Vec3& b) {
  const double lengths = norm(a) * norm(b);
  if (!(lengths > 0.0)) return Quat::identity();
  const Vec3 axis = cross(a, b);
  const Quat q{lengths + dot(a, b), axis.x, axis.y, axis.z};
  if (norm(q) <= kOppositeTolerance * lengths) {
    const Vec3 p = perpendicular(a);
    return {0.0, p.x, p.y, p.z};
  }
  return normalized(q);
}

Quat from_axis_angle(const Vec3& axis, double angle_rad) {
  const Vec3 u = normalized(axis) * std::sin(angle_rad / 2.0);
  return {std::cos(angle_rad / 2.0), u.x, u.y, u.z};
}

Mat3 to_matrix(const Quat& q) {
  const double s = 2.0 / (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  return {{{1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)},
           {s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)},
           {s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)}}};
}

Quat from_matrix(const Mat3& m) {
  // Shepperd's method: divide by the largest of the four candidate components for stability.
  const double trace = m[0][0] + m[1][1] + m[2][2];
  Quat q;
  if (trace >= m[0][0] && trace >= m[1][1] && trace >= m[2][2]) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + trace));
    q = {s / 4.0, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s};
  } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[0][0] - m[1][1] - m[2][2]));
    q = {(m[2][1] - m[1][2]) / s, s / 4.0, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s};
  } else if (m[1][1] >= m[2][2]) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[1][1] - m[0][0] - m[2][2]));
    q = {(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, s / 4.0, (m[1][2] + m[2][1]) / s};
  } else {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[2][2] - m[0][0] - m[1][1]));
    q = {(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4.0};
  }
  q = normalized(q);
  if (q.w < 0.0) q = {-q.w, -q.x, -q.y, -q.z};
  return q;
}

SixD to_6d(const Quat& q) {
  const Mat3 m = to_matrix(q);
  return {m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1]};
}

Quat from_6d(const SixD& six) {
  const Vec3 x = normalized(Vec3{six[0], six[1], six[2]});
  const Vec3 z = normalized(cross(x, Vec3{six[3], six[4], six[5]}));
  if (norm(x) == 0.0 || norm(z) == 0.0) throw std::invalid_argument("6-D rotation has a zero column or two parallel columns");
  const Vec3 y = cross(z, x);
  return from_matrix({{{x.x, y.x, z.x}, {x.y, y.y, z.y}, {x.z, y.z, z.z}}});
}

Quat from_euler(const std::array<double, 3>& angles_deg, const std::string& order) {
  const EulerOrder parsed = parse_order(order);
  Quat q;
  for (int i = 0; i < 3; ++i) q = q * from_axis_angle(unit_axis(parsed.axes[i]), angles_deg[i] / kDegreesPerRadian);
  return q;
}

std::array<double, 3> to_euler(const Quat& q, const std::string& order) {
  const EulerOrder parsed = parse_order(order);
  const int i = parsed.axes[0], j = parsed.axes[1], k = parsed.axes[2];
  const double s = parsed.parity;
  const Mat3 m = to_matrix(q);
  // For M = R_i(a) R_j(b) R_k(c): M[i][k] = s sin b, M[i][i] = cos b cos c, M[i][j] = -s cos b sin c,
  // M[k][k] = cos a cos b, M[j][k] = -s sin a cos b.
  const double cos_b = std::hypot(m[i][i], m[i][j]);
  const double b = std::atan2(s * m[i][k], cos_b);
  double a = 0.0, c = 0.0;
  if (cos_b > kGimbalTolerance) {
    a = std::atan2(-s * m[j][k], m[k][k]);
    c = std::atan2(-s * m[i][j], m[i][i]);
  } else {
    // c = 0: M = R_i(a) R_j(b), whose column j is R_i(a) e_j = cos a e_j + s sin a e_k.
    a = std::atan2(s * m[k][j], m[j][j]);
  }
  return {a * kDegreesPerRadian, b * kDegreesPerRadian, c * kDegreesPerRadian};
}

}  // namespace flowmotion
