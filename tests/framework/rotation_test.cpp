#include "pkmcal/framework/rotation.h"

#include <Eigen/SVD>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "pkmcal/framework/pose.h"
#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;

TEST_CASE("RotationFromEulerUVW: the seed's Eq. (4) is Rot(u,a) Rot(v,b) Rot(w,g)") {
  RandomStream random(11);
  for (int k = 0; k < 50; ++k) {
    const double a = random.Uniform(-3, 3), b = random.Uniform(-1.5, 1.5),
                 g = random.Uniform(-3, 3);
    const Eigen::Matrix3d expected = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(g, Eigen::Vector3d::UnitZ()))
                                         .toRotationMatrix();
    CHECK((RotationFromEulerUVW(a, b, g) - expected).norm() < 1e-15);
  }
}

TEST_CASE("EulerUVWFromRotation: inverts Eq. (4) away from beta = +-pi/2") {
  RandomStream random(12);
  for (int k = 0; k < 200; ++k) {
    const EulerUVW angles(random.Uniform(-3.1, 3.1), random.Uniform(-1.5, 1.5),
                          random.Uniform(-3.1, 3.1));
    CHECK((EulerUVWFromRotation(RotationFromEulerUVW(angles)) - angles).norm() < 1e-13);
  }
}

TEST_CASE("Quaternions: Hamilton, scalar first, rotating {T} into {S}") {
  // (cos 45deg, 0, 0, sin 45deg) turns the x axis onto the y axis.
  const double h = std::sqrt(0.5);
  const Eigen::Matrix3d R = RotationFromQuaternion(Eigen::Vector4d(h, 0, 0, h));
  CHECK((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-15);
  // Not normalised on input: normalised first.
  CHECK((RotationFromQuaternion(Eigen::Vector4d(2 * h, 0, 0, 2 * h)) - R).norm() < 1e-15);
  // Written with w >= 0, and round trip.
  RandomStream random(13);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Matrix3d Rk = RotationFromEulerUVW(
        random.Uniform(-3, 3), random.Uniform(-1.5, 1.5), random.Uniform(-3, 3));
    const Eigen::Vector4d q = QuaternionFromRotation(Rk);
    CHECK(q[0] >= 0.0);
    CHECK(std::abs(q.norm() - 1.0) < 1e-15);
    CHECK((RotationFromQuaternion(q) - Rk).norm() < 1e-14);
  }
}

TEST_CASE("RotationAngleBetween: exact for tiny angles, where acos of the trace fails") {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Matrix3d a = RotationFromEulerUVW(0.3, -0.2, 0.1);
  for (double angle : {1e-12, 1e-10, 1e-8, 1e-5, 0.1, 1.0, 3.0}) {
    const Eigen::Matrix3d b = a * Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    const double robust = RotationAngleBetween(a, b);
    CAPTURE(angle, robust);
    // Round-off in a^T b (~1e-16 per entry) bounds the accuracy in absolute terms.
    CHECK(robust == Approx(angle).epsilon(1e-9).margin(1e-15));
  }
  // The acos-of-trace formula loses the small angle entirely: what the robust form avoids.
  const Eigen::Matrix3d b = a * Eigen::AngleAxisd(1e-10, axis).toRotationMatrix();
  const double trace_form =
      std::acos(std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0));
  CAPTURE(trace_form);
  CHECK(std::abs(trace_form - 1e-10) > 0.5e-10);
}

TEST_CASE("ExpRotation and LogRotation are inverse, and agree with angle-axis") {
  RandomStream random(14);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d omega(random.Uniform(-1.5, 1.5), random.Uniform(-1.5, 1.5),
                                random.Uniform(-1.5, 1.5));
    const Eigen::Matrix3d R = ExpRotation(omega);
    CHECK((R - Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix()).norm() <
          1e-14);
    CHECK((LogRotation(R) - omega).norm() < 1e-13);
  }
  const Eigen::Vector3d tiny(1e-12, -2e-12, 3e-12);
  CHECK((LogRotation(ExpRotation(tiny)) - tiny).norm() < 1e-24);
}

TEST_CASE("RetractPose and PoseDifference are inverse") {
  Pose from;
  from.rotation = RotationFromEulerUVW(0.2, -0.4, 1.0);
  from.position = {0.1, -0.2, 0.8};
  Vector6d delta;
  delta << 0.01, -0.02, 0.03, 0.1, -0.05, 0.2;
  const Pose to = RetractPose(from, delta);
  CHECK((PoseDifference(from, to) - delta).norm() < 1e-14);
  // The rotation part is a left (base-frame) perturbation.
  CHECK((to.rotation - ExpRotation(delta.tail<3>()) * from.rotation).norm() < 1e-15);
}

TEST_CASE("WrapAngle maps angles above -pi and up to pi") {
  CHECK(WrapAngle(M_PI) == Approx(M_PI));
  CHECK(WrapAngle(-M_PI) == Approx(M_PI));
  CHECK(WrapAngle(1.5 * M_PI) == Approx(-0.5 * M_PI));
  CHECK(WrapAngle(-0.25) == Approx(-0.25));
  CHECK(WrapAngle(7 * M_PI + 0.1) == Approx(-M_PI + 0.1));
}

TEST_CASE("NearestRotation: the polar factor") {
  const Eigen::Matrix3d R = RotationFromEulerUVW(0.5, 0.2, -0.7);
  CHECK((NearestRotation(3.0 * R) - R).norm() < 1e-14);
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 1e-3;
  const Eigen::Matrix3d fixed = NearestRotation(noisy);
  CHECK((fixed.transpose() * fixed - Eigen::Matrix3d::Identity()).norm() < 1e-14);
  CHECK(fixed.determinant() == Approx(1.0));
}

TEST_CASE("NearestRotation: stretched rotations and reflections") {
  // R S with S symmetric positive definite has the polar factor R (closed form).
  const Eigen::Matrix3d R = RotationFromEulerUVW(-1.1, 0.4, 2.5);
  const Eigen::Matrix3d Q = RotationFromEulerUVW(0.3, -0.8, 0.9);
  const Eigen::Matrix3d S = Q * Eigen::Vector3d(5.0, 0.7, 0.02).asDiagonal() * Q.transpose();
  CHECK((NearestRotation(R * S) - R).norm() < 1e-13);
  CHECK((NearestRotation(1e-6 * R * S) - R).norm() < 1e-13);
  // R diag(3, 2, -0.5): the nearest proper rotation flips the weakest direction back: R.
  const Eigen::Matrix3d flipped = R * Eigen::Vector3d(3.0, 2.0, -0.5).asDiagonal();
  CHECK((NearestRotation(flipped) - R).norm() < 1e-13);
  // Rank-deficient: still a proper rotation.
  const Eigen::Matrix3d flat = R * Eigen::Vector3d(1.0, 1.0, 0.0).asDiagonal();
  const Eigen::Matrix3d fixed = NearestRotation(flat);
  CHECK((fixed.transpose() * fixed - Eigen::Matrix3d::Identity()).norm() < 1e-13);
  CHECK(fixed.determinant() == Approx(1.0));
  CHECK((fixed.leftCols<2>() - R.leftCols<2>()).norm() < 1e-13);
}

TEST_CASE("NearestRotation: agrees with the SVD's U diag(1, 1, det(U V^T)) V^T") {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix3d m;
    for (int k = 0; k < 9; ++k) m(k) = uniform(random);
    if (trial % 3 == 0) m.col(2) = 0.3 * m.col(0) - 0.8 * m.col(1);  // rank 2
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Vector3d s = svd.singularValues();
    if (s[1] - s[2] < 1e-3 * s[0]) continue;  // the answer is ill-determined there
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d expected = svd.matrixU() * d * svd.matrixV().transpose();
    INFO("trial " << trial);
    CHECK((NearestRotation(m) - expected).norm() < 1e-11);
  }
}
