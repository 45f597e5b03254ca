#include "pkmcal/framework/pose_error.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "pkmcal/framework/rotation.h"

using namespace pkmcal;

namespace {

Pose PoseFromEuler(double alpha, double beta, double gamma) {
  Pose pose;
  pose.position = Eigen::Vector3d(0.1, -0.2, 0.8);
  pose.rotation = RotationFromEulerUVW(alpha, beta, gamma);
  return pose;
}

}  // namespace

TEST_CASE("Pose error: the Euler-angle error is the norm of the wrapped angle differences") {
  // Expected values by hand: the differences of the angles the rotations were built from,
  // wrapped into (-pi, pi].
  const double pi = std::acos(-1.0);
  struct Case {
    double a[3], b[3];
    double expected;
  };
  const Case cases[] = {
      // Small differences about a tilted pose (the typical validation row).
      {{0.1, -0.05, 0.02}, {0.1 + 3e-5, -0.05 - 4e-5, 0.02}, 5e-5},
      // Across the wrap: alpha 3.1 and -3.1 differ by 2 pi - 6.2, not 6.2.
      {{3.1, 0.2, -3.0}, {-3.1, 0.2, 3.0}, std::hypot(2 * pi - 6.2, 2 * pi - 6.0)},
      // Half a turn of gamma: |difference| pi whichever sign it takes.
      {{0.0, 0.0, pi / 2}, {0.0, 0.0, -pi / 2}, pi},
      // Equal poses.
      {{-0.7, 1.1, 2.5}, {-0.7, 1.1, 2.5}, 0.0},
  };
  for (const Case& c : cases) {
    const PoseError error = ComputePoseError(PoseFromEuler(c.a[0], c.a[1], c.a[2]),
                                             PoseFromEuler(c.b[0], c.b[1], c.b[2]));
    CHECK(error.euler_rad == Approx(c.expected).margin(1e-12));
    CHECK(error.position_m == 0.0);
  }
  // A small difference is resolved far below the angles' own round-off: 1e-9 rad of alpha
  // about alpha = 0.3 to ~1e-7 relative, which a difference of two rounded angles
  // (each to ~3e-17 rad) also gives, and the rotation matrices' round-off (1e-16) bounds.
  const PoseError tiny =
      ComputePoseError(PoseFromEuler(0.3 + 1e-9, 0.0, 0.0), PoseFromEuler(0.3, 0.0, 0.0));
  CHECK(tiny.euler_rad == Approx(1e-9).epsilon(1e-6));
}

TEST_CASE("Pose error: at gimbal lock the Euler angles of the zero vector are taken as before") {
  // beta = pi/2: r12 = r22 = 0 exactly (set by hand: cos(pi/2) rounds to 6e-17), so alpha is
  // atan2(-r12, r22) of zeros, and the zeros' signs decide it: atan2(-0, -0) = -pi for `a`,
  // atan2(-0, 0) = -0 for `b`. The error is then that of EulerUVWFromRotation's angles,
  // wrapped: pi in alpha, although the two matrices are equal.
  Pose a, b;
  b.rotation << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  a.rotation = b.rotation;
  a.rotation(2, 2) = -0.0;
  const EulerUVW ea = EulerUVWFromRotation(a.rotation);
  const EulerUVW eb = EulerUVWFromRotation(b.rotation);
  Eigen::Vector3d expected;
  for (int k = 0; k < 3; ++k) expected[k] = WrapAngle(ea[k] - eb[k]);
  REQUIRE(expected.norm() == Approx(std::acos(-1.0)));
  CHECK(ComputePoseError(a, b).euler_rad == expected.norm());
}
