// NormalMatrix(J) against the plain product J^T J, on the shapes limb-wise problems have:
// terms stacked in row bands, blocks seen by some terms only, columns that are all zero.

#include <catch2/catch.hpp>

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

}  // namespace
}  // namespace pkmcal
