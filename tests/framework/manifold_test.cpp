// Manifold conformance: every manifold runs the same axioms (manifold.h's contracts, after
// Ceres' manifold_test_utils.h), on random points from fixed seeds. The expected values are
// the axioms themselves (round trips), the geometric definition of each manifold (unit norm,
// orthonormal rotation, in-plane point) and central finite differences of Plus.
#include "pkmcal/framework/manifold.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;

namespace {

Eigen::Vector3d RandomUnitVector(RandomStream& random) {
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(random.Gaussian(), random.Gaussian(), random.Gaussian());
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// A random vector of `size` components with norm uniform in [0, max_norm].
Eigen::VectorXd RandomStep(RandomStream& random, int size, double max_norm) {
  Eigen::VectorXd d(size);
  for (int k = 0; k < size; ++k) d[k] = random.Gaussian();
  if (d.norm() == 0.0) d[0] = 1.0;
  return d.normalized() * random.Uniform(0.0, max_norm);
}

/// A random unit vector orthogonal to the unit vector `axis`.
Eigen::Vector3d RandomOrthogonalUnitVector(RandomStream& random, const Eigen::Vector3d& axis) {
  Eigen::Vector3d v;
  do {
    v = RandomUnitVector(random);
    v -= v.dot(axis) * axis;
  } while (v.norm() < 1e-2);
  return v.normalized();
}

/// The angle x + t, brought into (-pi, pi] by whole turns (independent of WrapAngle).
double AddAngle(double x, double t) {
  double y = x + t;
  while (y > M_PI) y -= 2.0 * M_PI;
  while (y <= -M_PI) y += 2.0 * M_PI;
  return y;
}

struct ManifoldCase {
  std::string name;
  std::shared_ptr<const Manifold> manifold;
  /// A random point on the manifold.
  std::function<Eigen::VectorXd(RandomStream&)> point;
  /// A random point on the manifold near x (within ~0.1), made without the manifold's Plus.
  std::function<Eigen::VectorXd(RandomStream&, const Eigen::VectorXd& x)> near;
  /// How far y is from the manifold that x lies on (0 when y is on it).
  std::function<double(const Eigen::VectorXd& x, const Eigen::VectorXd& y)> violation;
};

std::vector<ManifoldCase> AllManifolds(RandomStream& setup) {
  std::vector<ManifoldCase> cases;

  for (int size : {1, 2, 3, 6}) {
    cases.push_back({"euclidean R" + std::to_string(size),
                     std::make_shared<EuclideanManifold>(size),
                     [size](RandomStream& r) {
                       Eigen::VectorXd x(size);
                       for (int k = 0; k < size; ++k) x[k] = r.Uniform(-2.0, 2.0);
                       return x;
                     },
                     [size](RandomStream& r, const Eigen::VectorXd& x) {
                       Eigen::VectorXd y = x;
                       for (int k = 0; k < size; ++k) y[k] += r.Uniform(-0.05, 0.05);
                       return y;
                     },
                     [](const Eigen::VectorXd&, const Eigen::VectorXd& y) {
                       return y.allFinite() ? 0.0 : 1.0;
                     }});
  }

  cases.push_back(
      {"angle", std::make_shared<AngleManifold>(),
       [](RandomStream& r) { return Eigen::VectorXd::Constant(1, r.Uniform(-M_PI, M_PI)); },
       [](RandomStream& r, const Eigen::VectorXd& x) {
         return Eigen::VectorXd::Constant(1, AddAngle(x[0], r.Uniform(-0.1, 0.1)));
       },
       [](const Eigen::VectorXd&, const Eigen::VectorXd& y) {
         // Inside (-pi, pi]: the distance outside the interval, or 1 for -pi itself.
         if (y[0] > M_PI) return y[0] - M_PI;
         if (y[0] <= -M_PI) return 1.0 + (-M_PI - y[0]);
         return 0.0;
       }});

  cases.push_back(
      {"unit vector (S2)", std::make_shared<UnitVectorManifold>(),
       [](RandomStream& r) { return Eigen::VectorXd(RandomUnitVector(r)); },
       [](RandomStream& r, const Eigen::VectorXd& x) {
         Eigen::Vector3d y = Eigen::Vector3d(x);
         for (int k = 0; k < 3; ++k) y[k] += r.Uniform(-0.05, 0.05);
         return Eigen::VectorXd(y.normalized());
       },
       [](const Eigen::VectorXd&, const Eigen::VectorXd& y) { return std::abs(y.norm() - 1.0); }});

  cases.push_back(
      {"rotation (SO3)", std::make_shared<RotationManifold>(),
       [](RandomStream& r) {
         const Eigen::Matrix3d R =
             Eigen::AngleAxisd(r.Uniform(0.0, 3.1), RandomUnitVector(r)).toRotationMatrix();
         return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(R.data(), 9));
       },
       [](RandomStream& r, const Eigen::VectorXd& x) {
         const Eigen::Matrix3d X = Eigen::Map<const Eigen::Matrix3d>(x.data());
         const Eigen::Matrix3d Y =
             Eigen::AngleAxisd(r.Uniform(0.0, 0.1), RandomUnitVector(r)).toRotationMatrix() * X;
         return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(Y.data(), 9));
       },
       [](const Eigen::VectorXd&, const Eigen::VectorXd& y) {
         const Eigen::Matrix3d Y = Eigen::Map<const Eigen::Matrix3d>(y.data());
         return (Y.transpose() * Y - Eigen::Matrix3d::Identity()).norm() +
                std::abs(Y.determinant() - 1.0);
       }});

  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = RandomUnitVector(setup);
    // The manifold normalises its axis: give it a scaled one.
    const double scale = setup.Uniform(0.5, 3.0);
    cases.push_back(
        {"direction in a plane " + std::to_string(k + 1),
         std::make_shared<DirectionInPlaneManifold>(scale * axis),
         [axis](RandomStream& r) { return Eigen::VectorXd(RandomOrthogonalUnitVector(r, axis)); },
         [axis](RandomStream& r, const Eigen::VectorXd& x) {
           // Turn x about the axis by hand: x cos t + (axis x x) sin t.
           const double t = r.Uniform(-0.1, 0.1);
           const Eigen::Vector3d v(x);
           return Eigen::VectorXd(v * std::cos(t) + axis.cross(v) * std::sin(t));
         },
         [axis](const Eigen::VectorXd&, const Eigen::VectorXd& y) {
           return std::abs(y.norm() - 1.0) + std::abs(axis.dot(Eigen::Vector3d(y)));
         }});
  }

  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d normal = RandomUnitVector(setup);
    const double scale = setup.Uniform(0.5, 3.0);
    cases.push_back({"point in a plane " + std::to_string(k + 1),
                     std::make_shared<PointInPlaneManifold>(scale * normal),
                     [](RandomStream& r) {
                       return Eigen::VectorXd(
                           Eigen::Vector3d(r.Uniform(-2, 2), r.Uniform(-2, 2), r.Uniform(-2, 2)));
                     },
                     [normal](RandomStream& r, const Eigen::VectorXd& x) {
                       Eigen::Vector3d v(r.Uniform(-0.05, 0.05), r.Uniform(-0.05, 0.05),
                                         r.Uniform(-0.05, 0.05));
                       v -= v.dot(normal) * normal;
                       return Eigen::VectorXd(Eigen::Vector3d(x) + v);
                     },
                     [normal](const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
                       return std::abs(normal.dot(Eigen::Vector3d(y - x)));
                     }});
  }
  return cases;
}

/// The conformance routine: every axiom of manifold.h on `trials` random points.
void CheckManifoldAxioms(const ManifoldCase& c, RandomStream& random, int trials) {
  const Manifold& m = *c.manifold;
  const int ambient = m.AmbientSize(), tangent = m.TangentSize();
  INFO("manifold: " << c.name << " (" << m.Name() << ")");
  REQUIRE(ambient >= 1);
  REQUIRE(tangent >= 1);
  REQUIRE(tangent <= ambient);
  CHECK(!m.Name().empty());

  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd x = c.point(random);
    INFO("trial " << trial << ", x = " << x.transpose());
    REQUIRE(x.size() == ambient);
    REQUIRE(c.violation(x, x) < 1e-12);  // the generator's own point is on the manifold

    // Sizes of everything the manifold returns.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(tangent);
    const Eigen::VectorXd x0 = m.Plus(x, zero);
    REQUIRE(x0.size() == ambient);
    const Eigen::MatrixXd J = m.PlusJacobian(x);
    REQUIRE(J.rows() == ambient);
    REQUIRE(J.cols() == tangent);
    REQUIRE(m.Minus(x, x).size() == tangent);

    // Plus(x, 0) = x and Minus(x, x) = 0.
    CHECK((x0 - x).lpNorm<Eigen::Infinity>() < 1e-14);
    CHECK(m.Minus(x, x).lpNorm<Eigen::Infinity>() < 1e-14);

    // Plus stays on the manifold, for small and for large steps.
    for (double max_norm : {0.1, 1.0, 3.0}) {
      const Eigen::VectorXd d = RandomStep(random, tangent, max_norm);
      const Eigen::VectorXd y = m.Plus(x, d);
      INFO("d = " << d.transpose() << ", Plus(x, d) = " << y.transpose());
      REQUIRE(y.size() == ambient);
      CHECK(c.violation(x, y) < 1e-12);
    }

    // Minus(Plus(x, d), x) = d for |d| <= 0.1.
    {
      const Eigen::VectorXd d = RandomStep(random, tangent, 0.1);
      const Eigen::VectorXd back = m.Minus(m.Plus(x, d), x);
      INFO("d = " << d.transpose() << ", Minus(Plus(x, d), x) = " << back.transpose());
      REQUIRE(back.size() == tangent);
      CHECK((back - d).lpNorm<Eigen::Infinity>() < 1e-12);
    }

    // Plus(x, Minus(y, x)) = y for y near x (y made without Plus).
    {
      const Eigen::VectorXd y = c.near(random, x);
      REQUIRE(c.violation(x, y) < 1e-12);
      const Eigen::VectorXd delta = m.Minus(y, x);
      REQUIRE(delta.size() == tangent);
      const Eigen::VectorXd again = m.Plus(x, delta);
      INFO("y = " << y.transpose() << ", Plus(x, Minus(y, x)) = " << again.transpose());
      CHECK((again - y).lpNorm<Eigen::Infinity>() < 1e-12);
    }

    // PlusJacobian = central finite differences of Plus(x, .) at 0.
    {
      const double h = 1e-6;
      Eigen::MatrixXd numeric(ambient, tangent);
      for (int k = 0; k < tangent; ++k) {
        const Eigen::VectorXd e = h * Eigen::VectorXd::Unit(tangent, k);
        numeric.col(k) = (m.Plus(x, e) - m.Plus(x, -e)) / (2.0 * h);
      }
      INFO("PlusJacobian =\n" << J << "\nfinite differences =\n" << numeric);
      CHECK((J - numeric).lpNorm<Eigen::Infinity>() < 1e-8);
      // The tangent directions are independent: the Jacobian has full column rank.
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
      CHECK(svd.singularValues()[tangent - 1] > 1e-6 * svd.singularValues()[0]);
    }
  }
}

}  // namespace

TEST_CASE("Manifolds: every manifold satisfies the Plus, Minus and PlusJacobian axioms",
          "[manifold]") {
  RandomStream setup(2024);
  const std::vector<ManifoldCase> cases = AllManifolds(setup);
  REQUIRE(cases.size() == 13);
  RandomStream random(97);
  for (const ManifoldCase& c : cases) CheckManifoldAxioms(c, random, 40);
}

TEST_CASE("UnitVectorManifold: tangent basis is orthonormal and orthogonal to x near each axis",
          "[manifold]") {
  RandomStream random(31);
  std::vector<Eigen::Vector3d> points;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      const Eigen::Vector3d e = sign * Eigen::Vector3d::Unit(axis);
      points.push_back(e);
      for (double eps : {1e-12, 1e-8, 1e-4, 1e-2}) {
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d wobble(random.Uniform(-1, 1), random.Uniform(-1, 1),
                                       random.Uniform(-1, 1));
          points.push_back((e + eps * wobble).normalized());
        }
      }
    }
  }
  // Ties between components, where the choice of the helper axis flips.
  points.push_back(Eigen::Vector3d(1, 1, 0).normalized());
  points.push_back(Eigen::Vector3d(1, 1, 1).normalized());
  points.push_back(Eigen::Vector3d(-1, 1, -1).normalized());
  points.push_back(Eigen::Vector3d(0, 1, 1e-300).normalized());

  const UnitVectorManifold manifold;
  for (const Eigen::Vector3d& x : points) {
    INFO("x = " << x.transpose());
    const Eigen::Matrix<double, 3, 2> B = UnitVectorManifold::TangentBasis(x);
    REQUIRE(B.allFinite());
    CHECK((B.transpose() * B - Eigen::Matrix2d::Identity()).lpNorm<Eigen::Infinity>() < 1e-14);
    CHECK((B.transpose() * x).lpNorm<Eigen::Infinity>() < 1e-14);
    // Together with x, B spans R^3 (a right-handed frame is not required, only a frame).
    Eigen::Matrix3d frame;
    frame << x, B;
    CHECK(std::abs(std::abs(frame.determinant()) - 1.0) < 1e-14);
    // The manifold's Jacobian is the basis (the derivative of the normalisation at unit x).
    CHECK((manifold.PlusJacobian(x) - Eigen::MatrixXd(B)).lpNorm<Eigen::Infinity>() < 1e-15);
  }
}

TEST_CASE("AngleManifold: Plus and Minus wrap angles above -pi and up to pi", "[manifold]") {
  const AngleManifold manifold;
  auto plus = [&](double x, double d) {
    return manifold.Plus(Eigen::VectorXd::Constant(1, x), Eigen::VectorXd::Constant(1, d))[0];
  };
  auto minus = [&](double y, double x) {
    return manifold.Minus(Eigen::VectorXd::Constant(1, y), Eigen::VectorXd::Constant(1, x))[0];
  };
  // Crossing +pi and -pi.
  CHECK(plus(M_PI - 0.05, 0.1) == Approx(-M_PI + 0.05).margin(1e-14));
  CHECK(plus(-M_PI + 0.05, -0.1) == Approx(M_PI - 0.05).margin(1e-14));
  // pi itself is in the interval, -pi is not.
  CHECK(plus(M_PI, 0.0) == M_PI);
  CHECK(plus(-M_PI, 0.0) == M_PI);
  CHECK(plus(0.0, -M_PI) == M_PI);
  CHECK(plus(0.0, M_PI) == M_PI);
  // The short way round, across the cut.
  CHECK(minus(-M_PI + 0.05, M_PI - 0.05) == Approx(0.1).margin(1e-14));
  CHECK(minus(M_PI - 0.05, -M_PI + 0.05) == Approx(-0.1).margin(1e-14));
  // Several whole turns.
  CHECK(plus(0.5, 6.0 * M_PI) == Approx(0.5).margin(1e-13));
  CHECK(plus(0.5, -10.0 * M_PI) == Approx(0.5).margin(1e-13));

  RandomStream random(41);
  for (int k = 0; k < 500; ++k) {
    const double x = random.Uniform(-M_PI, M_PI), d = random.Uniform(-30.0, 30.0);
    const double y = plus(x, d);
    INFO("x = " << x << ", d = " << d << ", Plus = " << y);
    CHECK(y > -M_PI);
    CHECK(y <= M_PI);
    // The same angle as x + d.
    CHECK(std::cos(y) == Approx(std::cos(x + d)).margin(1e-12));
    CHECK(std::sin(y) == Approx(std::sin(x + d)).margin(1e-12));
    const double m = minus(y, x);
    CHECK(m > -M_PI);
    CHECK(m <= M_PI);
    CHECK(m == Approx(AddAngle(0.0, d)).margin(1e-12));
  }
}
