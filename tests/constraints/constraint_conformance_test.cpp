// Constraint conformance: every constraint runs the same checks (after GTSAM's
// EXPECT_CORRECT_FACTOR_JACOBIANS): analytic Jacobians against central finite differences of
// Evaluate in ambient coordinates, null Jacobian pointers allowed in any combination, and the
// declared sizes and roles consistent. Then closed-form residuals built by hand.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "pkmcal/constraints/planar_point_on_circle.h"
#include "pkmcal/constraints/point_on_line.h"
#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/constraint.h"
#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;

namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::Vector3d RandomUnitVector(RandomStream& random) {
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(random.Gaussian(), random.Gaussian(), random.Gaussian());
  } while (v.norm() < 1e-3);
  return v.normalized();
}

Eigen::Vector3d RandomVector(RandomStream& random, double half_width) {
  return Eigen::Vector3d(random.Uniform(-half_width, half_width),
                         random.Uniform(-half_width, half_width),
                         random.Uniform(-half_width, half_width));
}

Pose RandomPose(RandomStream& random) {
  Pose pose;
  pose.rotation =
      Eigen::AngleAxisd(random.Uniform(0.0, 3.1), RandomUnitVector(random)).toRotationMatrix();
  pose.position = RandomVector(random, 0.3) + Eigen::Vector3d(0, 0, 0.8);
  return pose;
}

Eigen::VectorXd Scalar(double value) { return Eigen::VectorXd::Constant(1, value); }

struct Evaluation {
  Eigen::VectorXd residuals;
  std::vector<RowMajor> jacobians;  // empty matrices for blocks not requested
};

/// Evaluates with Jacobians for the blocks where `wanted` is true (all null if `wanted` is
/// empty: the jacobians argument itself is null). Jacobian buffers are filled with NaN first,
/// so an entry the constraint forgets to write shows.
Evaluation Evaluate(const Constraint& constraint, const std::vector<Eigen::VectorXd>& blocks,
                    const std::vector<bool>& wanted) {
  const int m = constraint.NumResiduals();
  std::vector<const double*> values;
  for (const Eigen::VectorXd& b : blocks) values.push_back(b.data());
  Evaluation result;
  result.residuals = Eigen::VectorXd::Constant(m, std::numeric_limits<double>::quiet_NaN());
  result.jacobians.resize(blocks.size());
  std::vector<double*> pointers(blocks.size(), nullptr);
  for (size_t k = 0; k < blocks.size() && !wanted.empty(); ++k) {
    if (!wanted[k]) continue;
    result.jacobians[k] =
        RowMajor::Constant(m, blocks[k].size(), std::numeric_limits<double>::quiet_NaN());
    pointers[k] = result.jacobians[k].data();
  }
  constraint.Evaluate(values.data(), result.residuals.data(),
                      wanted.empty() ? nullptr : pointers.data());
  return result;
}

/// The conformance routine, for one constraint at one point.
void CheckConstraint(const Constraint& constraint, const std::vector<Eigen::VectorXd>& blocks) {
  INFO("constraint " << constraint.Name());
  CHECK(!constraint.Name().empty());

  // Declared shapes agree with each other and with the blocks.
  const int m = constraint.NumResiduals();
  const std::vector<int> sizes = constraint.BlockSizes();
  const std::vector<std::string> roles = constraint.BlockRoles();
  REQUIRE(m >= 1);
  REQUIRE(sizes.size() == roles.size());
  REQUIRE(sizes.size() == blocks.size());
  std::set<std::string> distinct;
  for (size_t k = 0; k < sizes.size(); ++k) {
    INFO("block " << k << " (" << roles[k] << ")");
    CHECK(sizes[k] >= 1);
    CHECK(!roles[k].empty());
    CHECK(distinct.insert(roles[k]).second);
    REQUIRE(blocks[k].size() == sizes[k]);
  }
  const size_t n = blocks.size();

  // All Jacobians: every entry written, residuals finite.
  const Evaluation full = Evaluate(constraint, blocks, std::vector<bool>(n, true));
  REQUIRE(full.residuals.allFinite());
  for (size_t k = 0; k < n; ++k) {
    INFO("Jacobian of block " << roles[k] << " =\n" << full.jacobians[k]);
    REQUIRE(full.jacobians[k].rows() == m);
    REQUIRE(full.jacobians[k].cols() == sizes[k]);
    REQUIRE(full.jacobians[k].allFinite());
  }

  // A null jacobians argument, and every combination of null and wanted blocks, give the same
  // residuals and the same wanted Jacobians.
  {
    const Evaluation none = Evaluate(constraint, blocks, {});
    CHECK((none.residuals - full.residuals).lpNorm<Eigen::Infinity>() == 0.0);
  }
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    std::vector<bool> wanted(n);
    for (size_t k = 0; k < n; ++k) wanted[k] = (mask >> k) & 1u;
    INFO("Jacobian mask " << mask);
    const Evaluation part = Evaluate(constraint, blocks, wanted);
    CHECK((part.residuals - full.residuals).lpNorm<Eigen::Infinity>() == 0.0);
    for (size_t k = 0; k < n; ++k) {
      if (!wanted[k]) continue;
      INFO("block " << roles[k]);
      CHECK((part.jacobians[k] - full.jacobians[k]).lpNorm<Eigen::Infinity>() == 0.0);
    }
  }

  // Central finite differences of the residuals, one ambient coordinate at a time.
  const double h = 1e-6;
  for (size_t k = 0; k < n; ++k) {
    RowMajor numeric(m, sizes[k]);
    for (int j = 0; j < sizes[k]; ++j) {
      std::vector<Eigen::VectorXd> up = blocks, down = blocks;
      up[k][j] += h;
      down[k][j] -= h;
      numeric.col(j) =
          (Evaluate(constraint, up, {}).residuals - Evaluate(constraint, down, {}).residuals) /
          (2.0 * h);
    }
    const double scale = std::max(1.0, full.jacobians[k].lpNorm<Eigen::Infinity>());
    INFO("block " << roles[k] << ": analytic =\n"
                  << full.jacobians[k] << "\nfinite differences =\n"
                  << numeric);
    CHECK((full.jacobians[k] - numeric).lpNorm<Eigen::Infinity>() <= 1e-7 * scale);
  }
}

}  // namespace

TEST_CASE("PointOnPlane: analytic Jacobians match finite differences", "[constraints]") {
  RandomStream random(101);
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {
        RandomUnitVector(random), Scalar(random.Uniform(-1, 1)), RandomVector(random, 0.2)};
    CheckConstraint(PointOnPlane(RandomPose(random)), blocks);
    // A batch of measurements: one residual each.
    std::vector<Pose> poses;
    for (int k = 0; k < 5; ++k) poses.push_back(RandomPose(random));
    const PointOnPlane batch(poses);
    REQUIRE(batch.NumResiduals() == 5);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 5; ++k) {
      CHECK(r[k] == Evaluate(PointOnPlane(poses[k]), blocks, {}).residuals[0]);
    }
  }
}

TEST_CASE("PointOnSlidingSphere: analytic Jacobians match finite differences", "[constraints]") {
  RandomStream random(102);
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {
        RandomVector(random, 0.2), RandomVector(random, 0.3), RandomUnitVector(random),
        Scalar(random.Uniform(0.2, 0.8))};
    CheckConstraint(PointOnSlidingSphere(RandomPose(random), random.Uniform(-0.1, 0.1)), blocks);
    std::vector<Pose> poses;
    std::vector<double> inputs;
    for (int k = 0; k < 5; ++k) {
      poses.push_back(RandomPose(random));
      inputs.push_back(random.Uniform(-0.1, 0.1));
    }
    const PointOnSlidingSphere batch(poses, inputs);
    REQUIRE(batch.NumResiduals() == 5);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 5; ++k) {
      CHECK(r[k] == Evaluate(PointOnSlidingSphere(poses[k], inputs[k]), blocks, {}).residuals[0]);
    }
  }
}

TEST_CASE("PointOnGrowingSphere: analytic Jacobians match finite differences", "[constraints]") {
  RandomStream random(103);
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {
        RandomVector(random, 0.2), RandomVector(random, 0.3), Scalar(random.Uniform(0.2, 0.8))};
    CheckConstraint(PointOnGrowingSphere(RandomPose(random), random.Uniform(-0.1, 0.1)), blocks);
    std::vector<Pose> poses;
    std::vector<double> inputs;
    for (int k = 0; k < 5; ++k) {
      poses.push_back(RandomPose(random));
      inputs.push_back(random.Uniform(-0.1, 0.1));
    }
    const PointOnGrowingSphere batch(poses, inputs);
    REQUIRE(batch.NumResiduals() == 5);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 5; ++k) {
      CHECK(r[k] == Evaluate(PointOnGrowingSphere(poses[k], inputs[k]), blocks, {}).residuals[0]);
    }
  }
}

TEST_CASE("PlanarPointOnSlidingCircle: analytic Jacobians match finite differences",
          "[constraints]") {
  RandomStream random(104);
  auto random_point = [&] {
    return Eigen::Vector2d(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
  };
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {Eigen::VectorXd(random_point()),
                                                 Scalar(random.Uniform(-M_PI, M_PI)),
                                                 Scalar(random.Uniform(0.2, 0.8))};
    CheckConstraint(PlanarPointOnSlidingCircle(random_point(), random.Uniform(-0.1, 0.1)), blocks);
    std::vector<Eigen::Vector2d> points;
    std::vector<double> inputs;
    for (int k = 0; k < 5; ++k) {
      points.push_back(random_point());
      inputs.push_back(random.Uniform(-0.1, 0.1));
    }
    const PlanarPointOnSlidingCircle batch(points, inputs);
    REQUIRE(batch.NumResiduals() == 5);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 5; ++k) {
      CHECK(r[k] ==
            Evaluate(PlanarPointOnSlidingCircle(points[k], inputs[k]), blocks, {}).residuals[0]);
    }
  }
}

TEST_CASE("PointOnLine: analytic Jacobians match finite differences", "[constraints]") {
  RandomStream random(105);
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {
        RandomVector(random, 0.2), RandomVector(random, 0.5), RandomUnitVector(random)};
    CheckConstraint(PointOnLine(RandomPose(random)), blocks);
    std::vector<Pose> poses;
    for (int k = 0; k < 4; ++k) poses.push_back(RandomPose(random));
    const PointOnLine batch(poses);
    REQUIRE(batch.NumResiduals() == 12);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 4; ++k) {
      CHECK(r.segment<3>(3 * k) == Evaluate(PointOnLine(poses[k]), blocks, {}).residuals);
    }
  }
}

TEST_CASE("Batched constraints refuse a different number of inputs and measurements",
          "[constraints]") {
  const std::vector<Pose> poses(3);
  const std::vector<double> two_inputs = {0.0, 0.01};
  CHECK_THROWS(PointOnSlidingSphere(poses, two_inputs));
  CHECK_THROWS(PointOnGrowingSphere(poses, two_inputs));
  CHECK_THROWS(PlanarPointOnSlidingCircle(std::vector<Eigen::Vector2d>(3), two_inputs));
}

namespace {

/// A pose and a tool point with R s + p = target (R and s random, p solved for).
struct PlacedPoint {
  Pose pose;
  Eigen::Vector3d s;
};
PlacedPoint PlacePoint(RandomStream& random, const Eigen::Vector3d& target) {
  PlacedPoint placed;
  placed.pose.rotation =
      Eigen::AngleAxisd(random.Uniform(0.0, 3.1), RandomUnitVector(random)).toRotationMatrix();
  placed.s = RandomVector(random, 0.2);
  placed.pose.position = target - placed.pose.rotation * placed.s;
  return placed;
}

/// A unit vector orthogonal to the unit vector u.
Eigen::Vector3d Orthogonal(RandomStream& random, const Eigen::Vector3d& u) {
  Eigen::Vector3d v;
  do {
    v = RandomUnitVector(random);
    v -= v.dot(u) * u;
  } while (v.norm() < 1e-2);
  return v.normalized();
}

double EvaluateScalar(const Constraint& c, const std::vector<Eigen::VectorXd>& blocks) {
  return Evaluate(c, blocks, {}).residuals[0];
}

}  // namespace

TEST_CASE("PointOnPlane: the residual is the signed distance of R s + p from the plane",
          "[constraints]") {
  RandomStream random(201);
  for (int trial = 0; trial < 50; ++trial) {
    // The plane through c0 with unit normal n; the point t along n from c0, plus an
    // in-plane offset.
    const Eigen::Vector3d n = RandomUnitVector(random);
    const Eigen::Vector3d c0 = RandomVector(random, 1.0);
    const double t = random.Uniform(-0.1, 0.1);
    const Eigen::Vector3d target = c0 + t * n + random.Uniform(-0.5, 0.5) * Orthogonal(random, n);
    const PlacedPoint placed = PlacePoint(random, target);
    const PointOnPlane constraint(placed.pose);
    const double r = EvaluateScalar(constraint, {n, Scalar(n.dot(c0)), placed.s});
    CHECK(r == Approx(t).margin(1e-14));
  }
}

TEST_CASE("PointOnSlidingSphere: zero residual at distance l from Q + q qhat", "[constraints]") {
  RandomStream random(202);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d Q = RandomVector(random, 0.5), qhat = RandomUnitVector(random);
    const double q = random.Uniform(-0.075, 0.075), l = random.Uniform(0.2, 0.8);
    const Eigen::Vector3d direction = RandomUnitVector(random);
    const Eigen::Vector3d centre = Q + q * qhat;
    {
      const PlacedPoint placed = PlacePoint(random, centre + l * direction);
      const PointOnSlidingSphere constraint(placed.pose, q);
      CHECK(std::abs(EvaluateScalar(constraint, {placed.s, Q, qhat, Scalar(l)})) < 1e-14);
    }
    {
      // Moved radially by t: the residual is t.
      const double t = random.Uniform(-0.05, 0.05);
      const PlacedPoint placed = PlacePoint(random, centre + (l + t) * direction);
      const PointOnSlidingSphere constraint(placed.pose, q);
      CHECK(EvaluateScalar(constraint, {placed.s, Q, qhat, Scalar(l)}) == Approx(t).margin(1e-14));
    }
  }
}

TEST_CASE("PointOnGrowingSphere: zero residual at distance L + q from A", "[constraints]") {
  RandomStream random(203);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d A = RandomVector(random, 0.5);
    const double q = random.Uniform(-0.075, 0.075), L = random.Uniform(0.2, 0.8);
    const Eigen::Vector3d direction = RandomUnitVector(random);
    const double t = random.Uniform(-0.05, 0.05);
    const PlacedPoint on = PlacePoint(random, A + (L + q) * direction);
    CHECK(std::abs(EvaluateScalar(PointOnGrowingSphere(on.pose, q), {on.s, A, Scalar(L)})) < 1e-14);
    const PlacedPoint off = PlacePoint(random, A + (L + q + t) * direction);
    CHECK(EvaluateScalar(PointOnGrowingSphere(off.pose, q), {off.s, A, Scalar(L)}) ==
          Approx(t).margin(1e-14));
  }
}

TEST_CASE("PlanarPointOnSlidingCircle agrees with PointOnSlidingSphere in the z = 0 plane",
          "[constraints]") {
  RandomStream random(204);
  for (int trial = 0; trial < 50; ++trial) {
    INFO("trial " << trial);
    // Everything in z = 0: a pose turning about z, a tool point with z = 0.
    Pose pose;
    pose.rotation =
        Eigen::AngleAxisd(random.Uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.position = Eigen::Vector3d(random.Uniform(-0.3, 0.3), random.Uniform(-0.3, 0.3), 0.0);
    const Eigen::Vector3d s(random.Uniform(-0.2, 0.2), random.Uniform(-0.2, 0.2), 0.0);
    const Eigen::Vector2d r_Q(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
    const double phi = random.Uniform(-M_PI, M_PI), q = random.Uniform(-0.1, 0.1),
                 l = random.Uniform(0.1, 0.8);
    const Eigen::Vector3d Q(r_Q.x(), r_Q.y(), 0.0);
    const Eigen::Vector3d qhat(std::cos(phi), std::sin(phi), 0.0);
    const Eigen::Vector2d point = pose.Apply(s).head<2>();

    const PlanarPointOnSlidingCircle planar(point, q);
    const PointOnSlidingSphere spatial(pose, q);
    const Evaluation a = Evaluate(planar, {r_Q, Scalar(phi), Scalar(l)}, {true, true, true});
    const Evaluation b = Evaluate(spatial, {s, Q, qhat, Scalar(l)}, {true, true, true, true});
    CHECK(a.residuals[0] == Approx(b.residuals[0]).margin(1e-14));
    // r_Q is the x, y part of Q; phi enters through qhat = (cos phi, sin phi, 0); l is l.
    CHECK(a.jacobians[0](0, 0) == Approx(b.jacobians[1](0, 0)).margin(1e-12));
    CHECK(a.jacobians[0](0, 1) == Approx(b.jacobians[1](0, 1)).margin(1e-12));
    const Eigen::Vector3d dqhat_dphi(-std::sin(phi), std::cos(phi), 0.0);
    const double chain = (b.jacobians[2] * dqhat_dphi)(0, 0);
    CHECK(a.jacobians[1](0, 0) == Approx(chain).margin(1e-12));
    CHECK(a.jacobians[2](0, 0) == Approx(b.jacobians[3](0, 0)).margin(1e-15));
  }
}

TEST_CASE("PointOnLine: the residual is the offset from the line, its norm the distance",
          "[constraints]") {
  RandomStream random(205);
  for (int trial = 0; trial < 50; ++trial) {
    INFO("trial " << trial);
    const Eigen::Vector3d c = RandomVector(random, 0.5), u = RandomUnitVector(random);
    const double along = random.Uniform(-1.0, 1.0), distance = random.Uniform(0.0, 0.1);
    const Eigen::Vector3d v = Orthogonal(random, u);
    const PlacedPoint placed = PlacePoint(random, c + along * u + distance * v);
    const PointOnLine constraint(placed.pose);
    const Eigen::VectorXd r = Evaluate(constraint, {placed.s, c, u}, {}).residuals;
    REQUIRE(r.size() == 3);
    CHECK(r.norm() == Approx(distance).margin(1e-14));
    CHECK((r - distance * v).lpNorm<Eigen::Infinity>() < 1e-14);
    CHECK(std::abs(r.dot(u)) < 1e-14);
    // A point on the line: zero.
    const PlacedPoint on = PlacePoint(random, c + along * u);
    CHECK(Evaluate(PointOnLine(on.pose), {on.s, c, u}, {}).residuals.norm() < 1e-14);
  }
}

TEST_CASE("PlanarPointOnGrowingCircle: analytic Jacobians match finite differences",
          "[constraints]") {
  RandomStream random(106);
  auto random_point = [&] {
    return Eigen::Vector2d(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
  };
  for (int trial = 0; trial < 25; ++trial) {
    INFO("trial " << trial);
    const std::vector<Eigen::VectorXd> blocks = {Eigen::VectorXd(random_point()),
                                                 Scalar(random.Uniform(0.2, 0.8))};
    CheckConstraint(PlanarPointOnGrowingCircle(random_point(), random.Uniform(-0.1, 0.1)), blocks);
    std::vector<Eigen::Vector2d> points;
    std::vector<double> inputs;
    for (int k = 0; k < 5; ++k) {
      points.push_back(random_point());
      inputs.push_back(random.Uniform(-0.1, 0.1));
    }
    const PlanarPointOnGrowingCircle batch(points, inputs);
    REQUIRE(batch.NumResiduals() == 5);
    CheckConstraint(batch, blocks);
    const Eigen::VectorXd r = Evaluate(batch, blocks, {}).residuals;
    for (int k = 0; k < 5; ++k) {
      CHECK(r[k] ==
            Evaluate(PlanarPointOnGrowingCircle(points[k], inputs[k]), blocks, {}).residuals[0]);
    }
  }
  const std::vector<double> two_inputs = {0.0, 0.01};
  CHECK_THROWS(PlanarPointOnGrowingCircle(std::vector<Eigen::Vector2d>(3), two_inputs));
}

TEST_CASE("PlanarPointOnGrowingCircle: zero residual at distance L + q from r_A", "[constraints]") {
  RandomStream random(205);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d r_A(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
    const double q = random.Uniform(-0.075, 0.075), L = random.Uniform(0.2, 0.8);
    const double angle = random.Uniform(-M_PI, M_PI), t = random.Uniform(-0.05, 0.05);
    const Eigen::Vector2d direction(std::cos(angle), std::sin(angle));
    const std::vector<Eigen::VectorXd> blocks = {Eigen::VectorXd(r_A), Scalar(L)};
    CHECK(std::abs(Evaluate(PlanarPointOnGrowingCircle(r_A + (L + q) * direction, q), blocks, {})
                       .residuals[0]) < 1e-14);
    CHECK(Evaluate(PlanarPointOnGrowingCircle(r_A + (L + q + t) * direction, q), blocks, {})
              .residuals[0] == Approx(t).margin(1e-14));
  }
}

TEST_CASE("PlanarPointOnGrowingCircle agrees with PointOnGrowingSphere in the z = 0 plane",
          "[constraints]") {
  RandomStream random(206);
  for (int trial = 0; trial < 50; ++trial) {
    INFO("trial " << trial);
    Pose pose;
    pose.rotation =
        Eigen::AngleAxisd(random.Uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.position = Eigen::Vector3d(random.Uniform(-0.3, 0.3), random.Uniform(-0.3, 0.3), 0.0);
    const Eigen::Vector3d s(random.Uniform(-0.2, 0.2), random.Uniform(-0.2, 0.2), 0.0);
    const Eigen::Vector2d r_A(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
    const double q = random.Uniform(-0.1, 0.1), L = random.Uniform(0.1, 0.8);
    const Eigen::Vector3d A(r_A.x(), r_A.y(), 0.0);

    const PlanarPointOnGrowingCircle planar(pose.Apply(s).head<2>(), q);
    const PointOnGrowingSphere spatial(pose, q);
    const Evaluation a = Evaluate(planar, {r_A, Scalar(L)}, {true, true});
    const Evaluation b = Evaluate(spatial, {s, A, Scalar(L)}, {true, true, true});
    CHECK(a.residuals[0] == Approx(b.residuals[0]).margin(1e-14));
    // r_A is the x, y part of A; L is L.
    CHECK(a.jacobians[0](0, 0) == Approx(b.jacobians[1](0, 0)).margin(1e-12));
    CHECK(a.jacobians[0](0, 1) == Approx(b.jacobians[1](0, 1)).margin(1e-12));
    CHECK(a.jacobians[1](0, 0) == Approx(b.jacobians[2](0, 0)).margin(1e-15));
  }
}

// Every constraint that takes an actuator input also takes its gain g as a last block: the
// gain block's Jacobian against finite differences, and the residuals at gain g equal those
// of the same constraint without the gain at the inputs g q (the definition of the gain).
TEST_CASE("Actuated constraints take a gain block: d r / d g and r(g, q) = r(1, g q)",
          "[constraints][gains]") {
  RandomStream random(106);
  auto random_point = [&] {
    return Eigen::Vector2d(random.Uniform(-0.5, 0.5), random.Uniform(-0.5, 0.5));
  };
  for (int trial = 0; trial < 10; ++trial) {
    INFO("trial " << trial);
    std::vector<Pose> poses;
    std::vector<Eigen::Vector2d> points;
    std::vector<double> inputs, scaled;
    const double gain = random.Uniform(0.9, 1.1);
    for (int k = 0; k < 5; ++k) {
      poses.push_back(RandomPose(random));
      points.push_back(random_point());
      inputs.push_back(random.Uniform(-0.1, 0.1));
      scaled.push_back(gain * inputs.back());
    }
    auto with = [&](std::vector<Eigen::VectorXd> blocks, double g) {
      blocks.push_back(Scalar(g));
      return blocks;
    };
    auto check = [&](const Constraint& gained, const Constraint& plain_scaled,
                     const Constraint& plain, const std::vector<Eigen::VectorXd>& blocks) {
      INFO(gained.Name());
      CHECK(gained.BlockSizes().size() == plain.BlockSizes().size() + 1);
      CHECK(gained.BlockRoles().back() == "gain");
      CheckConstraint(gained, with(blocks, gain));
      const Eigen::VectorXd r = Evaluate(gained, with(blocks, gain), {}).residuals;
      const Eigen::VectorXd expected = Evaluate(plain_scaled, blocks, {}).residuals;
      CHECK((r - expected).lpNorm<Eigen::Infinity>() <= 1e-15);
      // At g = 1 the gained constraint is the plain one, to the bit.
      CHECK((Evaluate(gained, with(blocks, 1.0), {}).residuals -
             Evaluate(plain, blocks, {}).residuals)
                .lpNorm<Eigen::Infinity>() == 0.0);
    };
    const std::vector<Eigen::VectorXd> sliding = {
        RandomVector(random, 0.2), RandomVector(random, 0.3), RandomUnitVector(random),
        Scalar(random.Uniform(0.2, 0.8))};
    check(PointOnSlidingSphere(poses, inputs, true), PointOnSlidingSphere(poses, scaled),
          PointOnSlidingSphere(poses, inputs), sliding);
    const std::vector<Eigen::VectorXd> growing = {
        RandomVector(random, 0.2), RandomVector(random, 0.3), Scalar(random.Uniform(0.2, 0.8))};
    check(PointOnGrowingSphere(poses, inputs, true), PointOnGrowingSphere(poses, scaled),
          PointOnGrowingSphere(poses, inputs), growing);
    const std::vector<Eigen::VectorXd> planar_sliding = {Eigen::VectorXd(random_point()),
                                                         Scalar(random.Uniform(-M_PI, M_PI)),
                                                         Scalar(random.Uniform(0.2, 0.8))};
    check(PlanarPointOnSlidingCircle(points, inputs, true),
          PlanarPointOnSlidingCircle(points, scaled), PlanarPointOnSlidingCircle(points, inputs),
          planar_sliding);
    const std::vector<Eigen::VectorXd> planar_growing = {Eigen::VectorXd(random_point()),
                                                         Scalar(random.Uniform(0.2, 0.8))};
    check(PlanarPointOnGrowingCircle(points, inputs, true),
          PlanarPointOnGrowingCircle(points, scaled), PlanarPointOnGrowingCircle(points, inputs),
          planar_growing);
  }
}
