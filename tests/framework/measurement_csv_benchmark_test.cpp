// Benchmarks (hidden from ctest): ./pkmcal_tests "[!benchmark]" or "Measurement CSV reading*"
// The reader on text in memory as `pkmcal simulate` writes it (FormatMeasurementCsv, full
// precision): one call reads every row; rows per second = rows / the mean.
#include <stdlib.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "pkmcal/framework/measurement_csv.h"
#include "pkmcal/framework/rotation.h"

using namespace pkmcal;

namespace {

constexpr int kRows = 10000;

std::string SimulatedCsv(MeasurementForm form, int actuators) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v3 = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng)); };
  MeasurementSet set;
  set.form = form;
  for (int k = 0; k < kRows; ++k) {
    Measurement m;
    m.id = std::to_string(k + 1);
    m.inputs = 0.1 * Eigen::VectorXd::NullaryExpr(actuators, [&] { return u(rng); });
    if (form == MeasurementForm::kPose) {
      m.pose.position = 0.2 * v3();
      m.pose.rotation = RotationFromQuaternion(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)));
    } else {
      // Two triangles of reflectors about 0.1 m apart, almost surely not degenerate.
      m.points = ReflectorPoints{{v3(), v3(), v3()}, {v3(), v3(), v3()}};
    }
    set.rows.push_back(m);
  }
  return FormatMeasurementCsv(set, {"benchmark rows"});
}

}  // namespace

TEST_CASE("Measurement CSV reading benchmarks", "[!benchmark]") {
  const std::string pose3 = SimulatedCsv(MeasurementForm::kPose, 3);
  const std::string pose6 = SimulatedCsv(MeasurementForm::kPose, 6);
  const std::string points3 = SimulatedCsv(MeasurementForm::kPoints, 3);
  // The rows read back (a benchmark of a reader that refuses them would measure nothing).
  REQUIRE(ParseMeasurementCsv(pose3, "b.csv", 3).rows.size() == kRows);
  REQUIRE(ParseMeasurementCsv(pose6, "b.csv", 6).rows.size() == kRows);
  REQUIRE(ParseMeasurementCsv(points3, "b.csv", 3).rows.size() == kRows);
  BENCHMARK("read 10^4 pose-form rows, 3 actuators") {
    return ParseMeasurementCsv(pose3, "b.csv", 3);
  };
  BENCHMARK("read 10^4 pose-form rows, 6 actuators") {
    return ParseMeasurementCsv(pose6, "b.csv", 6);
  };
  BENCHMARK("read 10^4 points-form rows, 3 actuators") {
    return ParseMeasurementCsv(points3, "b.csv", 3);
  };
  // The same pose-form rows from a file (ReadMeasurementCsv: ReadTextFile, then the parser).
  std::string path = (std::filesystem::temp_directory_path() / "pkmcal-bench-XXXXXX").string();
  const int fd = mkstemp(path.data());
  REQUIRE(fd >= 0);
  close(fd);
  std::ofstream(path, std::ios::binary) << pose3;
  REQUIRE(ReadMeasurementCsv(path, 3).rows.size() == kRows);
  BENCHMARK("read a file of 10^4 pose-form rows, 3 actuators") {
    return ReadMeasurementCsv(path, 3);
  };
  std::filesystem::remove(path);
}
