#include "benchmarks/prs3_fused_floor.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>
#include <vector>

#include "pkmcal/constraints/plane_frame.h"
#include "pkmcal/framework/manifold.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal::floor {
namespace {

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int N>
using Mat = Eigen::Matrix<double, N, N>;

// The contract's stopping rule and the line search of pkmcal's Gauss-Newton, restated.
constexpr int kMaxIterations = 50;
constexpr double kStepTolerance = 1e-10, kRelativeRmsTolerance = 1e-12;
constexpr double kTolerableRise = 1e-4;
constexpr int kMaxHalvings = 40;

template <int N>
bool Converged(const Vec<N>& step, double before, double after) {
  if (step.template lpNorm<Eigen::Infinity>() < kStepTolerance) return true;
  return std::abs(before - after) / std::max(before, 1e-300) < kRelativeRmsTolerance;
}

// The fallback of SolveLower, at dynamic size: one instantiation of the QR for every N (the
// fixed-size QR of 4, 6 and 10 unknowns was about half of this file's compile time,
// docs/testing.md), and it only runs when LDLT fails, off the timed fast path.
Eigen::VectorXd SolveByQr(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  return A.colPivHouseholderQr().solve(b);
}

// A x = b with A's lower triangle filled: LDLT, or QR of the full matrix when A is not
// positive definite.
template <int N>
Vec<N> SolveLower(const Mat<N>& A, const Vec<N>& b) {
  const Eigen::LDLT<Mat<N>, Eigen::Lower> ldlt(A);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
    const Vec<N> x = ldlt.solve(b);
    if (x.allFinite()) return x;
  }
  Mat<N> full = A;
  full.template triangularView<Eigen::StrictlyUpper>() = A.transpose();
  return SolveByQr(full, b);
}

// The rank-one update of the normal equations by one Jacobian row j and residual r (lower
// triangle).
template <int N>
inline void AddRow(const Vec<N>& j, double r, Mat<N>* A, Vec<N>* g) {
  for (int c = 0; c < N; ++c) {
    for (int i = c; i < N; ++i) (*A)(i, c) += j[i] * j[c];
  }
  *g += r * j;
}

// Gauss-Newton on `model`: Accumulate(A, g) returns |r|^2 and sets A (lower) and g to J^T J
// and J^T r at the current point; Plus, Save and Restore move it.
template <int N, class Model>
bool GaussNewton(Model& model, int rows, int* iterations) {
  Mat<N> A;
  Vec<N> g;
  double rms = std::sqrt(model.Accumulate(&A, &g) / rows);
  for (int k = 0; k < kMaxIterations; ++k) {
    const Vec<N> step = -SolveLower<N>(A, g);
    if (!step.allFinite()) return false;
    const typename Model::State saved = model.Save();
    model.Plus(step);
    ++*iterations;
    double new_rms = std::sqrt(model.Accumulate(&A, &g) / rows);
    double fraction = 1.0;
    int halvings = 0;
    while (!std::isfinite(new_rms) || (fraction == 1.0 ? new_rms > rms * (1.0 + kTolerableRise) &&
                                                             !Converged<N>(step, rms, new_rms)
                                                       : new_rms >= rms)) {
      if (halvings == kMaxHalvings) {
        model.Restore(saved);
        return false;
      }
      fraction *= 0.5;
      ++halvings;
      model.Restore(saved);
      model.Plus(fraction * step);
      new_rms = std::sqrt(model.Accumulate(&A, &g) / rows);
    }
    if (fraction == 1.0 && Converged<N>(step, rms, new_rms)) return true;
    rms = new_rms;
  }
  return false;
}

// The tangent basis of a unit vector: pkmcal's own, so that both round alike (the stopping
// rule's relative RMS change is decided near the residuals' round-off).
Eigen::Matrix<double, 3, 2> Basis(const Eigen::Vector3d& x) {
  return UnitVectorManifold::TangentBasis(x);
}

// v^T B and u.v summed term by term in order, as pkmcal's chain rule sums them.
inline Eigen::Vector2d Tangent(const Eigen::Vector3d& v, const Eigen::Matrix<double, 3, 2>& B) {
  return {v[0] * B(0, 0) + v[1] * B(1, 0) + v[2] * B(2, 0),
          v[0] * B(0, 1) + v[1] * B(1, 1) + v[2] * B(2, 1)};
}
inline double Dot(const Eigen::RowVector3d& u, const Eigen::Vector3d& v) {
  return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

// Step 1 (Eqs. 8-11): r = n.(R s + p) - d over n (unit, 2 tangent), d, s.
struct PlaneModel {
  const MeasurementSet* data;
  Eigen::Vector3d n, s;
  double d;
  struct State {
    Eigen::Vector3d n, s;
    double d;
  };
  State Save() const { return {n, s, d}; }
  void Restore(const State& state) { n = state.n, s = state.s, d = state.d; }
  void Plus(const Vec<6>& step) {
    n = (n + Basis(n) * step.head<2>()).normalized();
    d += step[2];
    s += step.tail<3>();
  }
  double Accumulate(Mat<6>* A, Vec<6>* g) const {
    A->setZero();
    g->setZero();
    const Eigen::Matrix<double, 3, 2> B = Basis(n);
    double squares = 0.0;
    Vec<6> j;
    j[2] = -1.0;
    for (const Measurement& m : data->rows) {
      const Eigen::Vector3d x = m.pose.rotation * s + m.pose.position;
      const double r = n.dot(x) - d;
      j.head<2>() = Tangent(x, B);
      j.tail<3>() = (n.transpose() * m.pose.rotation).transpose();
      AddRow<6>(j, r, A, g);
      squares += r * r;
    }
    return squares;
  }
};

// Step 2 (Eqs. 12-14) in the limb plane: r = |r_Q + q [cos phi, sin phi] - r_S| - l.
struct LinkageModel {
  const std::vector<Eigen::Vector2d>* joints;
  const MeasurementSet* data;
  int actuator;
  Eigen::Vector2d r_Q;
  double phi, l;
  struct State {
    Eigen::Vector2d r_Q;
    double phi, l;
  };
  State Save() const { return {r_Q, phi, l}; }
  void Restore(const State& state) { r_Q = state.r_Q, phi = state.phi, l = state.l; }
  void Plus(const Vec<4>& step) {
    r_Q += step.head<2>();
    phi = WrapAngle(phi + step[2]);
    l += step[3];
  }
  double Accumulate(Mat<4>* A, Vec<4>* g) const {
    A->setZero();
    g->setZero();
    const Eigen::Vector2d direction(std::cos(phi), std::sin(phi));
    const Eigen::Vector2d normal(-direction.y(), direction.x());
    double squares = 0.0;
    Vec<4> j;
    j[3] = -1.0;
    for (size_t k = 0; k < joints->size(); ++k) {
      const double q = data->rows[k].inputs[actuator];
      const Eigen::Vector2d e = r_Q + q * direction - (*joints)[k];
      const double length = e.norm();
      const double r = length - l;
      const Eigen::Vector2d unit = e / length;
      j.head<2>() = unit;
      j[2] = q * unit.dot(normal);
      AddRow<4>(j, r, A, g);
      squares += r * r;
    }
    return squares;
  }
};

// The refinement: every row's plane residual and sphere residual
// |R s + p - Q - q qhat| - l over n (2), d, s (3), Q in the plane (2), qhat in it (1), l.
struct RefinementModel {
  const MeasurementSet* data;
  int actuator;
  Eigen::Vector3d axis;  // the limb plane's normal when the stage starts
  Eigen::Matrix<double, 3, 2> plane;
  Eigen::Vector3d n, s, Q, qhat;
  double d, l;
  struct State {
    Eigen::Vector3d n, s, Q, qhat;
    double d, l;
  };
  State Save() const { return {n, s, Q, qhat, d, l}; }
  void Restore(const State& state) {
    n = state.n, s = state.s, Q = state.Q, qhat = state.qhat, d = state.d, l = state.l;
  }
  void Plus(const Vec<10>& step) {
    n = (n + Basis(n) * step.head<2>()).normalized();
    d += step[2];
    s += step.segment<3>(3);
    Q += plane * step.segment<2>(6);
    qhat = Eigen::AngleAxisd(step[8], axis).toRotationMatrix() * qhat;
    l += step[9];
  }
  double Accumulate(Mat<10>* A, Vec<10>* g) const {
    A->setZero();
    g->setZero();
    const Eigen::Matrix<double, 3, 2> B = Basis(n);
    const Eigen::Vector3d turn = axis.cross(qhat);
    double squares = 0.0;
    Vec<6> plane_row;  // over n, d, s: the first six coordinates
    plane_row[2] = -1.0;
    Vec<7> sphere_row;  // over s, Q, qhat, l: the last seven
    sphere_row[6] = -1.0;
    Mat<6> A_plane = Mat<6>::Zero();
    Mat<7> A_sphere = Mat<7>::Zero();
    Vec<6> g_plane = Vec<6>::Zero();
    Vec<7> g_sphere = Vec<7>::Zero();
    for (const Measurement& m : data->rows) {
      const Eigen::Vector3d x = m.pose.rotation * s + m.pose.position;
      const double r_plane = n.dot(x) - d;
      plane_row.head<2>() = Tangent(x, B);
      plane_row.tail<3>() = (n.transpose() * m.pose.rotation).transpose();
      AddRow<6>(plane_row, r_plane, &A_plane, &g_plane);
      const double q = m.inputs[actuator];
      const Eigen::Vector3d e = x - Q - q * qhat;
      const double length = e.norm();
      const double r_sphere = length - l;
      const Eigen::RowVector3d unit = e.transpose() / length;
      sphere_row.head<3>() = (unit * m.pose.rotation).transpose();
      sphere_row.segment<2>(3) = Tangent(-unit.transpose(), plane);
      sphere_row[5] = Dot(-q * unit, turn);
      AddRow<7>(sphere_row, r_sphere, &A_sphere, &g_sphere);
      squares += r_plane * r_plane + r_sphere * r_sphere;
    }
    // The two row kinds share s (coordinates 3-5).
    A->topLeftCorner<6, 6>() = A_plane;
    A->bottomRightCorner<7, 7>() += A_sphere;
    g->head<6>() = g_plane;
    g->tail<7>() += g_sphere;
    return squares;
  }
};

}  // namespace

FusedResult FusedCalibration(const prs3::Prs3Geometry& start, const MeasurementSet& data,
                             bool refine) {
  FusedResult result;
  result.geometry = start;
  const int rows = static_cast<int>(data.rows.size());
  std::vector<Eigen::Vector2d> joints(data.rows.size());
  for (int limb = 0; limb < 3; ++limb) {
    prs3::Prs3Limb& g = result.geometry.limbs[limb];
    PlaneModel plane{&data, g.n, g.s, g.d};
    result.converged &= GaussNewton<6>(plane, rows, &result.updates[limb]);
    g.n = plane.n, g.s = plane.s, g.d = plane.d;
  }
  for (int limb = 0; limb < 3; ++limb) {
    prs3::Prs3Limb& g = result.geometry.limbs[limb];
    // The limb plane's frame {O_i} (Eq. 12), x towards the slider's foot point.
    const Pose frame = PlaneFrame(g.n, g.d, Eigen::Vector3d(g.Q.x(), g.Q.y(), 0.0));
    const Pose to_local = frame.Inverse();
    for (int k = 0; k < rows; ++k) {
      joints[k] = to_local.Apply(data.rows[k].pose.Apply(g.s)).head<2>();
    }
    const Eigen::Vector3d Q_local = to_local.Apply(g.Q);
    const Eigen::Vector3d qhat_local = to_local.rotation * g.qhat;
    LinkageModel linkage{
        &joints, &data, limb, Q_local.head<2>(), std::atan2(qhat_local.y(), qhat_local.x()), g.l};
    result.converged &= GaussNewton<4>(linkage, rows, &result.updates[3 + limb]);
    g.Q = frame.Apply(Eigen::Vector3d(linkage.r_Q.x(), linkage.r_Q.y(), 0.0));
    g.qhat = frame.rotation * Eigen::Vector3d(std::cos(linkage.phi), std::sin(linkage.phi), 0.0);
    g.l = linkage.l;
  }
  for (int k = 0; k < 6; ++k) result.iterations += result.updates[k];
  if (!refine) return result;
  for (int limb = 0; limb < 3; ++limb) {
    prs3::Prs3Limb& g = result.geometry.limbs[limb];
    const Eigen::Vector3d axis = g.n.normalized();
    RefinementModel model{&data, limb, axis, Basis(axis), g.n, g.s, g.Q, g.qhat, g.d, g.l};
    result.converged &= GaussNewton<10>(model, 2 * rows, &result.updates[6 + limb]);
    g.n = model.n, g.d = model.d, g.s = model.s, g.Q = model.Q, g.qhat = model.qhat;
    g.l = model.l;
    result.iterations += result.updates[6 + limb];
  }
  return result;
}

}  // namespace pkmcal::floor
