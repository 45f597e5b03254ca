// D-optimal selection of rows (pose_selection.h) on small linear models whose optimum is known
// by hand, and against a brute-force search over every subset.
#include "pkmcal/framework/pose_selection.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/random_stream.h"

using namespace pkmcal;

namespace {

// One part whose candidate rows are the polynomial basis [1, x, ..., x^degree] at each x.
DesignPart Polynomial(const std::vector<double>& x, int degree) {
  DesignPart part;
  part.label = "polynomial";
  part.parameters = degree + 1;
  part.residuals_per_row = 1;
  part.base = Eigen::MatrixXd::Zero(degree + 1, degree + 1);
  for (const double xi : x) {
    Eigen::MatrixXd row(1, degree + 1);
    for (int k = 0; k <= degree; ++k) row(0, k) = std::pow(xi, k);
    part.rows.push_back(row);
  }
  return part;
}

std::vector<double> Even(int count) {
  std::vector<double> x;
  for (int i = 0; i < count; ++i) x.push_back(-1.0 + 2.0 * i / (count - 1));
  return x;
}

}  // namespace

TEST_CASE("D-optimal line fit takes the two ends", "[pose-selection]") {
  // det [[2, x1 + x2], [x1 + x2, x1^2 + x2^2]] = (x1 - x2)^2: largest at x = -1 and 1.
  const std::vector<DesignPart> parts = {Polynomial(Even(5), 1)};
  RandomStream random(3);
  CHECK(SelectDOptimal(parts, 2, random) == std::vector<int>{0, 4});
  CHECK(RowsNeeded(parts) == 2);
}

TEST_CASE("D-optimal quadratic fit takes -1, 0 and 1", "[pose-selection]") {
  // Three rows: det = Vandermonde determinant squared, ((x2-x1)(x3-x1)(x3-x2))^2, largest at
  // -1, 0, 1 on [-1, 1], where it is (1 * 2 * 1)^2 = 4.
  const std::vector<DesignPart> parts = {Polynomial(Even(11), 2)};
  RandomStream random(5);
  const std::vector<int> chosen = SelectDOptimal(parts, 3, random);
  CHECK(chosen == std::vector<int>{0, 5, 10});
  // The criterion is the log det in units where the mean row's information has unit
  // diagonal: columns scaled by 1/d_k, d_k^2 = mean of x^(2k) over the 11 points.
  double m0 = 1.0, m1 = 0.0, m2 = 0.0;
  for (const double x : Even(11)) m1 += x * x / 11, m2 += std::pow(x, 4) / 11;
  const double expected = std::log(4.0 / (m0 * m1 * m2));
  CHECK(DesignCriterion(parts, chosen) == Approx(expected).epsilon(1e-6));
  CHECK(DesignDetermines(parts, chosen));
  // Two rows cannot determine three parameters.
  std::string which;
  CHECK_FALSE(DesignDetermines(parts, {0, 10}, &which));
  CHECK(which == "polynomial");
}

TEST_CASE("Greedy and exchange reach the brute-force optimum of a two-part design",
          "[pose-selection]") {
  // Two parts, as a plan's stages: 3 parameters with 2 residuals per row, and 2 parameters
  // with one; 12 random candidates, 5 chosen. Brute force over all 792 subsets.
  RandomStream random(11);
  const int candidates = 12;
  std::vector<DesignPart> parts(2);
  const int n[2] = {3, 2}, b[2] = {2, 1};
  for (int l = 0; l < 2; ++l) {
    parts[l].label = l == 0 ? "first" : "second";
    parts[l].parameters = n[l];
    parts[l].residuals_per_row = b[l];
    parts[l].base = Eigen::MatrixXd::Zero(n[l], n[l]);
    for (int i = 0; i < candidates; ++i) {
      Eigen::MatrixXd J(b[l], n[l]);
      for (int r = 0; r < b[l]; ++r)
        for (int c = 0; c < n[l]; ++c) J(r, c) = random.Gaussian() * (c + 1) * 0.01;
      parts[l].rows.push_back(J);
    }
  }
  double best = -1e300;
  std::vector<int> best_set;
  for (int mask = 0; mask < (1 << candidates); ++mask) {
    if (__builtin_popcount(static_cast<unsigned>(mask)) != 5) continue;
    std::vector<int> set;
    for (int i = 0; i < candidates; ++i)
      if (mask & (1 << i)) set.push_back(i);
    const double value = DesignCriterion(parts, set);
    if (value > best) best = value, best_set = set;
  }
  RandomStream search(1);
  const std::vector<int> chosen = SelectDOptimal(parts, 5, search);
  CHECK(chosen == best_set);
  CHECK(DesignCriterion(parts, chosen) == Approx(best).epsilon(1e-12));
  CHECK(RowsNeeded(parts) == 2);  // ceil(3 / 2) and ceil(2 / 1)
}

TEST_CASE("A part of weight 0 stays out of the criterion", "[pose-selection]") {
  // Part A: a line fit over x in {-1, -0.5, 0, 0.5, 1} (optimum {-1, 1}); part B: one
  // parameter whose rows 1.1 - |x| favour the centre. With B weighed, the best pair (brute
  // force below) is another; with B at weight 0 the pair is A's own optimum, and B, always
  // determined, needs no second search.
  std::vector<DesignPart> parts = {Polynomial(Even(5), 1), DesignPart{}};
  parts[1].label = "centre";
  parts[1].parameters = 1;
  parts[1].residuals_per_row = 1;
  parts[1].base = Eigen::MatrixXd::Zero(1, 1);
  for (const double x : Even(5))
    parts[1].rows.push_back(Eigen::MatrixXd::Constant(1, 1, 1.1 - std::abs(x)));
  double best = -1e300;
  std::vector<int> best_pair;
  for (int a = 0; a < 5; ++a)
    for (int b = a + 1; b < 5; ++b) {
      const double value = DesignCriterion(parts, {a, b});
      if (value > best) best = value, best_pair = {a, b};
    }
  REQUIRE(best_pair != std::vector<int>({0, 4}));
  RandomStream random(1);
  CHECK(SelectDOptimal(parts, 2, random) == best_pair);
  parts[1].weight = 0.0;
  CHECK(SelectDOptimal(parts, 2, random) == std::vector<int>({0, 4}));
  CHECK(DesignCriterion(parts, {0, 4}) ==
        Approx(DesignCriterion({parts[0]}, {0, 4})).epsilon(1e-12));
}

TEST_CASE("RowsNeeded names the part that needs the most rows", "[pose-selection]") {
  std::vector<DesignPart> parts(2);
  parts[0].label = "a";
  parts[0].parameters = 7;
  parts[0].residuals_per_row = 3;  // 3 rows
  parts[1].label = "b";
  parts[1].parameters = 4;
  parts[1].residuals_per_row = 1;  // 4 rows
  std::string which;
  CHECK(RowsNeeded(parts, &which) == 4);
  CHECK(which == "b");
}

TEST_CASE("Selection refuses more rows than candidates", "[pose-selection]") {
  const std::vector<DesignPart> parts = {Polynomial(Even(3), 1)};
  RandomStream random(1);
  CHECK_THROWS_AS(SelectDOptimal(parts, 4, random), Error);
}

TEST_CASE("RegularDesign puts the grid on the nearest candidates and tops it up",
          "[pose-selection]") {
  // Candidates: a 5 x 5 grid over [-1, 1]^2. Ten rows: the 3 x 3 grid (levels -1, 0, 1, which
  // are candidates: indices 5 a + b with a, b in {0, 2, 4}) and one more drawn.
  std::vector<Eigen::VectorXd> candidates;
  std::vector<int> usable;
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 5; ++b) {
      candidates.push_back(Eigen::Vector2d(-1.0 + 0.5 * a, -1.0 + 0.5 * b));
      usable.push_back(5 * a + b);
    }
  RandomStream random(2);
  const std::vector<int> design = RegularDesign(candidates, usable, 10, random);
  REQUIRE(design.size() == 10);
  int on_grid = 0;
  for (const int i : design) {
    if ((i / 5) % 2 == 0 && (i % 5) % 2 == 0) ++on_grid;
  }
  CHECK(on_grid == 9);
  for (size_t k = 1; k < design.size(); ++k) CHECK(design[k - 1] < design[k]);
}

TEST_CASE(
    "Pose-optimal (I-optimal) selection: the criterion by hand, the search against every "
    "subset",
    "[pose-selection]") {
  // A line fit y = a + b x with its prediction's mean squared error over validation points v:
  // trace(A M^-1), A = mean_v [1 v]^T [1 v]. With the rows x = -1 and 1, M = diag(2, 2), and
  // over v = -1, 0, 1, A = diag(1, 2/3): the criterion is 1/2 + 1/3 = 5/6 (ridge aside).
  DesignPart part = Polynomial(Even(5), 1);
  part.position_weight = Eigen::MatrixXd::Zero(2, 2);
  for (const double v : {-1.0, 0.0, 1.0}) {
    Eigen::Vector2d d(1.0, v);
    part.position_weight += d * d.transpose() / 3.0;
  }
  part.orientation_weight = Eigen::MatrixXd::Zero(2, 2);
  CHECK(PoseCriterion({part}, {0, 4}) == Approx(5.0 / 6.0).epsilon(1e-6));
  // The orientation weight counts L^2 times: with O = A and L = 2, 5 times the position's.
  part.orientation_weight = part.position_weight;
  CHECK(PoseCriterion({part}, {0, 4}, 2.0) == Approx(5.0 * 5.0 / 6.0).epsilon(1e-6));
  part.orientation_weight.setZero();
  // A quadratic over 9 points, validation weighted toward x = 0.5: the search's 4 rows must be
  // the best 4-subset of an exhaustive search with the criterion formed directly.
  DesignPart quadratic = Polynomial(Even(9), 2);
  quadratic.position_weight = Eigen::MatrixXd::Zero(3, 3);
  for (const double v : {0.2, 0.4, 0.5, 0.6, 0.9}) {
    Eigen::Vector3d d(1.0, v, v * v);
    quadratic.position_weight += d * d.transpose() / 5.0;
  }
  const auto direct = [&](const std::vector<int>& set) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (const int i : set)
      M += quadratic.rows[static_cast<size_t>(i)].transpose() *
           quadratic.rows[static_cast<size_t>(i)];
    return (quadratic.position_weight * M.inverse()).trace();
  };
  double best = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 9; ++a)
    for (int b = a + 1; b < 9; ++b)
      for (int c = b + 1; c < 9; ++c)
        for (int d = c + 1; d < 9; ++d) best = std::min(best, direct({a, b, c, d}));
  RandomStream random(3);
  const std::vector<int> chosen = SelectPoseOptimal({quadratic}, 4, random);
  REQUIRE(chosen.size() == 4);
  CHECK(direct(chosen) == Approx(best).epsilon(1e-9));
  // It never does worse than the D-optimal start on its own criterion.
  RandomStream d_random(3);
  CHECK(direct(chosen) <= direct(SelectDOptimal({quadratic}, 4, d_random)) + 1e-12);
  // Without pose weights: the D-optimal set.
  RandomStream r1(5), r2(5);
  CHECK(SelectPoseOptimal({Polynomial(Even(9), 2)}, 4, r1) ==
        SelectDOptimal({Polynomial(Even(9), 2)}, 4, r2));
}
