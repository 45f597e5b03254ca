// NormalMatrix(J) against the plain product J^T J, on the shapes limb-wise problems have:
// terms stacked in row bands, blocks seen by some terms only, columns that are all zero.

#include <catch2/catch.hpp>

#include "pkmcal/constraints/point_on_plane.h"
#include "pkmcal/constraints/point_on_sphere.h"
#include "pkmcal/framework/least_squares_problem.h"
#include "pkmcal/framework/random_stream.h"

namespace pkmcal {
namespace {

TEST_CASE("NormalMatrix: equals J^T J on banded, dense and degenerate Jacobians",
          "[least_squares]") {
  RandomStream random(17);
  auto fill = [&](Eigen::MatrixXd& J, int row0, int rows, int col0, int cols) {
    for (int i = row0; i < row0 + rows; ++i) {
      for (int j = col0; j < col0 + cols; ++j) J(i, j) = random.Gaussian();
    }
  };
  // Two terms of 108 rows: the first over columns 0-5, the second over columns 3-11.
  Eigen::MatrixXd banded = Eigen::MatrixXd::Zero(216, 12);
  fill(banded, 0, 108, 0, 6);
  fill(banded, 108, 108, 3, 9);
  banded(50, 9) = 0.5;  // a stray entry outside its band
  // Dense, and one with an all-zero column and a zero row inside a band.
  Eigen::MatrixXd dense(40, 7);
  fill(dense, 0, 40, 0, 7);
  Eigen::MatrixXd degenerate = Eigen::MatrixXd::Zero(30, 5);
  fill(degenerate, 0, 30, 0, 2);
  fill(degenerate, 10, 20, 3, 2);
  degenerate.row(15).setZero();
  for (const Eigen::MatrixXd* J : {&banded, &dense, &degenerate}) {
    const Eigen::MatrixXd expected = J->transpose() * *J;
    const Eigen::MatrixXd normal = NormalMatrix(*J);
    CAPTURE(J->rows(), J->cols());
    CHECK((normal - expected).norm() <= 1e-13 * expected.norm());
    CHECK(normal == normal.transpose());
  }
  CHECK(NormalMatrix(degenerate).col(2).isZero(0.0));
  CHECK(NormalMatrix(Eigen::MatrixXd::Zero(4, 0)).size() == 0);
}

// A whole-term constraint (no RowRangeEvaluation) over many blocks: r_k = sum_b c_kb . x_b,
// one residual per row, its Jacobian the coefficients.
class WideLinear final : public Constraint {
 public:
  WideLinear(int rows, int blocks, RandomStream& random) : rows_(rows), blocks_(blocks) {
    for (int k = 0; k < rows * blocks * 3; ++k) c_.push_back(random.Gaussian());
  }
  std::string Name() const override { return "wide-linear"; }
  int NumResiduals() const override { return rows_; }
  std::vector<int> BlockSizes() const override { return std::vector<int>(blocks_, 3); }
  std::vector<std::string> BlockRoles() const override {
    return std::vector<std::string>(blocks_, "x");
  }
  void Evaluate(const double* const* blocks, double* residuals,
                double* const* jacobians) const override {
    for (int k = 0; k < rows_; ++k) {
      residuals[k] = 0.0;
      for (int b = 0; b < blocks_; ++b) {
        for (int j = 0; j < 3; ++j) {
          const double c = c_[(k * blocks_ + b) * 3 + j];
          residuals[k] += c * blocks[b][j];
          if (jacobians && jacobians[b]) jacobians[b][3 * k + j] = c;
        }
      }
    }
  }

 private:
  int rows_, blocks_;
  std::vector<double> c_;
};

// The normal equations accumulated without J (NormalEquationsInPlace, row blocks of row-range
// constraints, the fixed-size kernels, the wide-term path) against J^T J and J^T r of the
// stored Jacobian of the same problem: manifolds (a unit vector), a fixed block, two terms
// sharing a block, more rows than one row block, and a term of 21 columns.
TEST_CASE("NormalEquationsInPlace: equals J^T J and J^T r of the stored Jacobian",
          "[least_squares]") {
  RandomStream random(5);
  std::vector<Pose> poses;
  std::vector<double> inputs;
  for (int k = 0; k < 150; ++k) {
    Pose pose;
    pose.rotation =
        ExpRotation(Eigen::Vector3d(random.Gaussian(), random.Gaussian(), random.Gaussian()) * 0.2);
    pose.position = Eigen::Vector3d(random.Gaussian(), random.Gaussian(), random.Gaussian());
    poses.push_back(pose);
    inputs.push_back(0.1 * random.Gaussian());
  }
  const auto build = [&](ParameterStore& store, LeastSquaresProblem& problem, bool fix_d) {
    store.AddUnitVector("n", Eigen::Vector3d(0.3, -0.5, 0.8));
    store.AddScalar("d", 0.1);
    store.AddEuclidean("s", Eigen::Vector3d(0.2, 0.1, -0.1));
    store.AddEuclidean("Q", Eigen::Vector3d(0.5, -0.2, 0.3));
    store.AddUnitVector("qhat", Eigen::Vector3d(0.1, 0.2, 1.0));
    store.AddScalar("l", 0.6);
    for (int b = 0; b < 7; ++b)
      store.AddEuclidean("x" + std::to_string(b), Eigen::Vector3d(b, 1, -b));
    problem.AddTerm(std::make_shared<PointOnPlane>(poses), {"n", "d", "s"});
    problem.AddTerm(std::make_shared<PointOnSlidingSphere>(poses, inputs), {"s", "Q", "qhat", "l"});
    RandomStream coefficients(9);
    problem.AddTerm(std::make_shared<WideLinear>(40, 7, coefficients),
                    {"x0", "x1", "x2", "x3", "x4", "x5", "x6"});
    for (const char* name :
         {"n", "d", "s", "Q", "qhat", "l", "x0", "x1", "x2", "x3", "x4", "x5", "x6"}) {
      if (!(fix_d && std::string(name) == "d")) problem.SetFree(name);
    }
  };
  for (const bool fix_d : {false, true}) {
    CAPTURE(fix_d);
    ParameterStore store_a, store_b;
    LeastSquaresProblem accumulated(&store_a), stored(&store_b);
    build(store_a, accumulated, fix_d);
    build(store_b, stored, fix_d);
    const LeastSquaresProblem::NormalRef equations = accumulated.NormalEquationsInPlace();
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    stored.Evaluate(&r, &J);
    const Eigen::MatrixXd expected = J.transpose() * J;
    const Eigen::VectorXd gradient = J.transpose() * r;
    REQUIRE(equations.normal.rows() == expected.rows());
    CHECK(equations.residuals == r);
    CHECK((equations.normal - expected).norm() <= 1e-13 * expected.norm());
    CHECK((equations.gradient - gradient).norm() <= 1e-13 * gradient.norm());
    CHECK(equations.normal == equations.normal.transpose());
  }
}

}  // namespace
}  // namespace pkmcal
