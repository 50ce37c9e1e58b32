#include "flowmotion/common/numbers.hpp"
#include "flowmotion/motion/quaternion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace flowmotion {
namespace {

constexpr double kTight = 1e-12;

void expect_vec_near(const Vec3& a, const Vec3& b, double tolerance) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

// q and -q are the same rotation.
void expect_same_rotation(const Quat& a, const Quat& b, double tolerance) {
  const double sign = (a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z) < 0 ? -1.0 : 1.0;
  EXPECT_NEAR(a.w, sign * b.w, tolerance);
  EXPECT_NEAR(a.x, sign * b.x, tolerance);
  EXPECT_NEAR(a.y, sign * b.y, tolerance);
  EXPECT_NEAR(a.z, sign * b.z, tolerance);
}

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 out{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) out[r][c] += a[r][k] * b[k][c];
  return out;
}

Vec3 matrix_times(const Mat3& m, const Vec3& v) {
  return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
          m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

// The textbook right-handed rotation matrices about one axis, written out by hand.
Mat3 axis_matrix(char axis, double degrees) {
  const double c = std::cos(degrees * kPi / 180.0), s = std::sin(degrees * kPi / 180.0);
  if (axis == 'X') return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
  if (axis == 'Y') return {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
  return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

Quat random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> gauss;
  return normalized(Quat{gauss(rng), gauss(rng), gauss(rng), gauss(rng)});
}

Vec3 random_vector(std::mt19937& rng) {
  std::normal_distribution<double> gauss;
  return {gauss(rng), gauss(rng), gauss(rng)};
}

const std::vector<std::string> kOrders = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

TEST(Quaternion, HamiltonProductOfBasisUnits) {
  const Quat i{0, 1, 0, 0}, j{0, 0, 1, 0}, k{0, 0, 0, 1};
  const Quat ij = i * j, jk = j * k, ki = k * i, ii = i * i, ji = j * i;
  EXPECT_DOUBLE_EQ(ij.z, 1.0);
  EXPECT_DOUBLE_EQ(jk.x, 1.0);
  EXPECT_DOUBLE_EQ(ki.y, 1.0);
  EXPECT_DOUBLE_EQ(ii.w, -1.0);
  EXPECT_DOUBLE_EQ(ji.z, -1.0);  // not commutative
}

TEST(Quaternion, QuarterTurnAboutZTakesXToY) {
  const Quat q = from_axis_angle({0, 0, 1}, kPi / 2);
  expect_vec_near(rotate(q, {1, 0, 0}), {0, 1, 0}, kTight);
  expect_vec_near(rotate(q, {0, 1, 0}), {-1, 0, 0}, kTight);
  expect_vec_near(rotate(q, {0, 0, 2}), {0, 0, 2}, kTight);
}

TEST(Quaternion, InverseUndoesAndProductComposes) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Quat a = random_rotation(rng), b = random_rotation(rng);
    const Vec3 v = random_vector(rng);
    expect_same_rotation(a * inverse(a), Quat::identity(), kTight);
    expect_vec_near(rotate(inverse(a), rotate(a, v)), v, 1e-12);
    expect_vec_near(rotate(a * b, v), rotate(a, rotate(b, v)), 1e-12);
    EXPECT_NEAR(norm(rotate(a, v)), norm(v), 1e-12);
  }
}

TEST(Quaternion, MatrixAgreesWithRotateAndRoundTrips) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Quat q = random_rotation(rng);
    const Vec3 v = random_vector(rng);
    expect_vec_near(matrix_times(to_matrix(q), v), rotate(q, v), 1e-12);
    expect_same_rotation(from_matrix(to_matrix(q)), q, 1e-12);
  }
  // Half turns exercise every branch of the matrix-to-quaternion conversion.
  for (const Vec3& axis : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{1, 1, 0}}) {
    const Quat half = from_axis_angle(axis, kPi);
    expect_same_rotation(from_matrix(to_matrix(half)), half, 1e-12);
  }
  const Mat3 quarter_z = to_matrix(from_axis_angle({0, 0, 1}, kPi / 2));
  const Mat3 by_hand = axis_matrix('Z', 90);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(quarter_z[r][c], by_hand[r][c], kTight);
}

TEST(Quaternion, BetweenRotatesAOntoB) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec3 a = random_vector(rng), b = random_vector(rng);
    const Quat q = between(a, b);
    EXPECT_NEAR(norm(q), 1.0, kTight);
    expect_vec_near(rotate(q, normalized(a)), normalized(b), 1e-12);
    // The shortest rotation: its axis is perpendicular to both.
    EXPECT_NEAR(dot(q.vector(), a), 0.0, 1e-12);
  }
  // The spec's formula by hand: a = x, b = y gives normalise([1, 0, 0, 1]).
  expect_same_rotation(between({1, 0, 0}, {0, 1, 0}), {std::sqrt(0.5), 0, 0, std::sqrt(0.5)}, kTight);
}

TEST(Quaternion, BetweenDegenerateCasesAreStillRotations) {
  const Vec3 a{0.3, -0.4, 0.5};
  const Quat opposite = between(a, -2.0 * a);
  EXPECT_NEAR(norm(opposite), 1.0, kTight);
  expect_vec_near(rotate(opposite, a), -a, 1e-12);
  expect_same_rotation(between({0, 0, 0}, a), Quat::identity(), 0.0);
  expect_same_rotation(between(a, {0, 0, 0}), Quat::identity(), 0.0);
}

TEST(Quaternion, SixDIsTheFirstTwoMatrixColumns) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Quat q = random_rotation(rng);
    const SixD six = to_6d(q);
    const Mat3 m = to_matrix(q);
    EXPECT_NEAR(six[0], m[0][0], kTight);
    EXPECT_NEAR(six[1], m[1][0], kTight);
    EXPECT_NEAR(six[2], m[2][0], kTight);
    EXPECT_NEAR(six[3], m[0][1], kTight);
    EXPECT_NEAR(six[4], m[1][1], kTight);
    EXPECT_NEAR(six[5], m[2][1], kTight);
    expect_same_rotation(from_6d(six), q, 1e-12);
  }
  // Gram-Schmidt by hand: columns (2,0,0) and (1,1,0) are the identity's x and y.
  expect_same_rotation(from_6d({2, 0, 0, 1, 1, 0}), Quat::identity(), kTight);
  EXPECT_THROW(from_6d({1, 0, 0, 2, 0, 0}), std::invalid_argument);
  EXPECT_THROW(from_6d({0, 0, 0, 0, 1, 0}), std::invalid_argument);
}

TEST(Quaternion, EulerMatchesHandBuiltAxisRotationsInEveryOrder) {
  const std::array<double, 3> angles = {30.0, -50.0, 75.0};
  for (const std::string& order : kOrders) {
    const Mat3 expected =
        multiply(multiply(axis_matrix(order[0], angles[0]), axis_matrix(order[1], angles[1])), axis_matrix(order[2], angles[2]));
    const Mat3 got = to_matrix(from_euler(angles, order));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[r][c], expected[r][c], 1e-12) << order;
  }
}

TEST(Quaternion, EulerRoundTripsInEveryOrder) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> outer(-179.0, 179.0), middle(-89.0, 89.0);
  for (const std::string& order : kOrders) {
    for (int trial = 0; trial < 30; ++trial) {
      const std::array<double, 3> angles = {outer(rng), middle(rng), outer(rng)};
      const auto back = to_euler(from_euler(angles, order), order);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], angles[i], 1e-9) << order;
      const Quat q = random_rotation(rng);
      expect_same_rotation(from_euler(to_euler(q, order), order), q, 1e-12);
    }
    // Lower case is accepted too.
    std::string lower = order;
    for (char& c : lower) c = static_cast<char>(c - 'A' + 'a');
    expect_same_rotation(from_euler({10, 20, 30}, lower), from_euler({10, 20, 30}, order), kTight);
  }
}

TEST(Quaternion, EulerAtGimbalLockStillReproducesTheRotation) {
  for (const std::string& order : kOrders) {
    for (double middle : {90.0, -90.0}) {
      const Quat q = from_euler({40.0, middle, 25.0}, order);
      const auto angles = to_euler(q, order);
      EXPECT_NEAR(angles[1], middle, 1e-6) << order;
      EXPECT_EQ(angles[2], 0.0) << order;
      expect_same_rotation(from_euler(angles, order), q, 1e-9);
    }
  }
}

TEST(Quaternion, UnknownEulerOrdersAreRejected) {
  for (const std::string bad : {"XXY", "XY", "XYZW", "ABC", ""}) {
    EXPECT_THROW(from_euler({0, 0, 0}, bad), std::invalid_argument) << bad;
    EXPECT_THROW(to_euler(Quat::identity(), bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(normalized(Quat{0, 0, 0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace flowmotion
