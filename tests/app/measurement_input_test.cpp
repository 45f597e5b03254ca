// app/measurement_input.h and ReadMeasurementCsv's progress callback: the bytes told add up to
// the file, the result and errors are those of the plain reader, and the progress line shows
// only for a large file on a terminal (forced here) and is erased at the end.
#include "../../app/measurement_input.h"

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/measurement_csv.h"

namespace {

// A pose-form file of `rows` rows of a 3-input mechanism in a fresh folder, removed at the end.
class CsvFile {
 public:
  explicit CsvFile(int rows) {
    char name[] = "/tmp/pkmcal-input-test.XXXXXX";
    REQUIRE(mkdtemp(name) != nullptr);
    folder_ = name;
    path_ = folder_ + "/rows.csv";
    std::ofstream out(path_);
    out << "id,q1,q2,q3,x,y,z,qw,qx,qy,qz\n";
    for (int i = 0; i < rows; ++i) {
      out << "r" << i << "," << (i % 7) * 0.01 << ",0.02,0.03," << (i % 11) * 0.001
          << ",0.2,0.3,1,0,0,0\n";
    }
  }
  ~CsvFile() { std::filesystem::remove_all(folder_); }
  const std::string& path() const { return path_; }
  std::uint64_t bytes() const { return std::filesystem::file_size(path_); }

 private:
  std::string folder_, path_;
};

std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) text += static_cast<char>(c);
  return text;
}

constexpr std::uint64_t kMiB = std::uint64_t{1} << 20;

}  // namespace

TEST_CASE("ReadMeasurementCsv tells its progress piece by piece, up to the file's size",
          "[progress][csv]") {
  const CsvFile file(80000);  // ~3.4 MB: several 1 MiB pieces
  const std::uint64_t size = file.bytes();
  REQUIRE(size > 3 * kMiB);
  std::vector<std::uint64_t> told;
  const pkmcal::MeasurementSet set =
      pkmcal::ReadMeasurementCsv(file.path(), 3, [&](std::uint64_t parsed, std::uint64_t total) {
        CHECK(total == size);
        told.push_back(parsed);
      });
  REQUIRE(told.size() >= 4);  // ceil(size / 1 MiB) pieces at least
  for (size_t i = 1; i < told.size(); ++i) CHECK(told[i] > told[i - 1]);
  CHECK(told.back() == size);
  // The result is the plain reader's.
  const pkmcal::MeasurementSet plain = pkmcal::ReadMeasurementCsv(file.path(), 3);
  REQUIRE(set.rows.size() == 80000);
  REQUIRE(plain.rows.size() == set.rows.size());
  CHECK(set.rows[79999].id == "r79999");
  CHECK(set.rows[79999].inputs[0] == plain.rows[79999].inputs[0]);
  CHECK(set.rows[79999].inputs[0] == 79999 % 7 * 0.01);
}

TEST_CASE("Reading with progress draws MiB read of the total and erases the line",
          "[progress][csv]") {
  const CsvFile file(80000);
  const long total_mib = static_cast<long>((file.bytes() + kMiB - 1) / kMiB);
  std::FILE* stream = std::tmpfile();
  REQUIRE(stream != nullptr);
  const pkmcal::MeasurementSet set =
      pkmcal::app::ReadMeasurementsShowingProgress(file.path(), 3, stream, true, 0);
  CHECK(set.rows.size() == 80000);
  const std::string text = Contents(stream);
  // The first piece ends at the last line end inside the first MiB: 0 whole MiB read.
  CHECK(text.find("reading " + file.path() + ": MiB 0/" + std::to_string(total_mib)) !=
        std::string::npos);
  CHECK(text.back() == '\r');  // erased
  std::fclose(stream);
}

TEST_CASE("Reading with progress is quiet off a terminal and for small files", "[progress][csv]") {
  const CsvFile file(80000);
  std::FILE* stream = std::tmpfile();
  REQUIRE(stream != nullptr);
  // Not a terminal, not forced.
  CHECK(pkmcal::app::ReadMeasurementsShowingProgress(file.path(), 3, stream).rows.size() == 80000);
  // Forced, but the file is below the threshold.
  CHECK(pkmcal::app::ReadMeasurementsShowingProgress(file.path(), 3, stream, true, file.bytes() + 1)
            .rows.size() == 80000);
  CHECK(Contents(stream).empty());
  std::fclose(stream);
}

TEST_CASE("Reading with progress fails as the plain reader does", "[progress][csv]") {
  char name[] = "/tmp/pkmcal-input-test.XXXXXX";
  REQUIRE(mkdtemp(name) != nullptr);
  const std::string path = std::string(name) + "/bad.csv";
  {
    std::ofstream out(path);
    out << "id,q1,q2,q3,x,y,z,qw,qx,qy,qz\nr0,0,0,0,0,0,0.3,1,0,0,0\nr1,0,0,x,0,0,0.3,1,0,0,0\n";
  }
  std::string plain, shown;
  try {
    pkmcal::ReadMeasurementCsv(path, 3);
  } catch (const pkmcal::InputError& e) {
    plain = e.what();
  }
  std::FILE* stream = std::tmpfile();
  REQUIRE(stream != nullptr);
  try {
    pkmcal::app::ReadMeasurementsShowingProgress(path, 3, stream, true, 0);
  } catch (const pkmcal::InputError& e) {
    shown = e.what();
  }
  CHECK(plain == path + ":3:8: column 'q3': 'x' is not a number");
  CHECK(shown == plain);
  std::fclose(stream);
  std::filesystem::remove_all(name);
}
