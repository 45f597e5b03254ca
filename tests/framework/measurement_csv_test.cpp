#include "pkmcal/framework/measurement_csv.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <charconv>
#include <cstdio>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/rotation.h"

using namespace pkmcal;

namespace {

// Joins lines (GCC 12 warns falsely on `std::string + literal` at -O3: its bug 105329).
std::string Lines(std::initializer_list<const char*> lines) {
  std::string text;
  for (const char* line : lines) text.append(line).append("\n");
  return text;
}
const char* kHeader = "id,q1,q2,q3,x,y,z,qw,qx,qy,qz";
const char* kRow = "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0";

// The message of the InputError that parsing `text` throws ("" if none).
std::string ErrorOf(const std::string& text) {
  try {
    ParseMeasurementCsv(text, "m.csv", 3);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Measurement CSV: pose form with comments, blank lines, CRLF and free column order") {
  const std::string text =
      "# a comment\r\n\r\n  # indented comment\r\nqz,qy,qx,qw,z,y,x,q3,q2,q1\r\n"
      "0,0,0,1,0.8,0.02,0.01,0.3,0.2,0.1\r\n\r\n0,0,0.6,0.8,0.7,0,0,0,0,0\r\n";
  const MeasurementSet set = ParseMeasurementCsv(text, "m.csv", 3);
  REQUIRE(set.rows.size() == 2);
  CHECK(set.form == MeasurementForm::kPose);
  CHECK(set.rows[0].id == "1");  // default id: the 1-based data-row number
  CHECK(set.rows[1].id == "2");
  CHECK(set.rows[0].line == 5);
  CHECK(set.rows[1].line == 7);
  CHECK(set.rows[0].inputs.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  CHECK(set.rows[0].pose.position.isApprox(Eigen::Vector3d(0.01, 0.02, 0.8)));
  // (0.8, 0.6, 0, 0): a rotation of 2 atan2(0.6, 0.8) about x.
  CHECK(RotationAngleBetween(set.rows[1].pose.rotation, Eigen::Matrix3d::Identity()) ==
        Approx(2 * std::atan2(0.6, 0.8)));
}

TEST_CASE("Measurement CSV: write then read gives the same rows") {
  MeasurementSet set;
  set.form = MeasurementForm::kPose;
  for (int k = 0; k < 5; ++k) {
    Measurement m;
    m.id = fmt::format("r{}", k);
    m.inputs = Eigen::Vector3d(0.01 * k, -0.02 * k, 1.0 / 3.0);
    m.pose.rotation = RotationFromEulerUVW(0.1 * k, -0.2, 0.3);
    m.pose.position = {1.0 / 7.0, -0.5 * k, 0.8};
    set.rows.push_back(m);
  }
  const MeasurementSet back =
      ParseMeasurementCsv(FormatMeasurementCsv(set, {"made by a test"}), "w.csv", 3);
  REQUIRE(back.rows.size() == set.rows.size());
  for (size_t k = 0; k < set.rows.size(); ++k) {
    CHECK(back.rows[k].id == set.rows[k].id);
    CHECK(back.rows[k].inputs == set.rows[k].inputs);                // 17 digits: exact
    CHECK(back.rows[k].pose.position == set.rows[k].pose.position);  // exact
    CHECK((back.rows[k].pose.rotation - set.rows[k].pose.rotation).norm() < 1e-15);
  }
}

TEST_CASE("Measurement CSV: each refused input names file, line and column") {
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,abc,0.3,0.01,0.02,0.8,1,0,0,0"})) ==
        "m.csv:2:7: column 'q2': 'abc' is not a number");
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,,0.3,0.01,0.02,0.8,1,0,0,0"}))
            .rfind("m.csv:2:7: column 'q2': empty", 0) == 0);
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,nan,0.3,0.01,0.02,0.8,1,0,0,0"})).find("non-finite") !=
        std::string::npos);
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,inf,0.01,0.02,0.8,1,0,0,0"})).rfind("m.csv:2:11:", 0) ==
        0);
  CHECK(ErrorOf(Lines({kHeader, kRow, "a,0.1,0.2"})).rfind("m.csv:3:", 0) == 0);
  CHECK(ErrorOf(Lines({kHeader, kRow, "a,0.1,0.2"})).find("expected 11 fields") !=
        std::string::npos);
  CHECK(
      ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,7"})).rfind("m.csv:2:37:", 0) ==
      0);
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1.1,0,0,0"})).find("bad quaternion") !=
        std::string::npos);
  CHECK(ErrorOf(Lines({"id,q1,q2,x,y,z,qw,qx,qy,qz", kRow})).find("missing column 'q3'") !=
        std::string::npos);
  CHECK(ErrorOf("id,q1,q2,q3,q4,x,y,z,qw,qx,qy,qz\n").rfind("m.csv:1:13: unknown column 'q4'", 0) ==
        0);
  CHECK(
      ErrorOf("id,q1,q2,q3,x,x,y,z,qw,qx,qy,qz\n").rfind("m.csv:1:15: duplicated column 'x'", 0) ==
      0);
  CHECK(ErrorOf("id,q1,q2,q3\n").find("no pose columns") != std::string::npos);
  CHECK(ErrorOf("id,q1,q2,q3,x,y,z,qw,qx,qy,qz,m1x\n").find("both") != std::string::npos);
  CHECK(ErrorOf(Lines({kHeader})) == "m.csv: no data rows after the header");
  CHECK(ErrorOf("# only a comment\n").rfind("m.csv: no header", 0) == 0);
  // A quaternion off 1 by less than 1e-3 is normalised, not refused.
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1.0009,0,0,0"})).empty());
}

TEST_CASE("Measurement CSV: points form builds frames by Eqs. (22)-(23)") {
  // Platform triangle: the base triangle moved up by 0.8 m and turned 90 degrees about z.
  const char* header =
      "q1,q2,q3,m1x,m1y,m1z,m2x,m2y,m2z,m3x,m3y,m3z,n1x,n1y,n1z,n2x,n2y,n2z,n3x,n3y,n3z\n";
  const double c = std::cos(2 * M_PI / 3), s = std::sin(2 * M_PI / 3);
  char row[512];
  std::snprintf(row, sizeof row,
                "0,0,0,0,1,0.8,%.17g,%.17g,0.8,%.17g,%.17g,0.8,1,0,0,%.17g,%.17g,0,%.17g,%.17g,0\n",
                -s, c, s, c, c, s, c, -s);
  const MeasurementSet set = ParseMeasurementCsv(std::string(header).append(row), "p.csv", 3);
  REQUIRE(set.form == MeasurementForm::kPoints);
  const Pose& pose = set.rows[0].pose;
  CHECK((pose.position - Eigen::Vector3d(0, 0, 0.8)).norm() < 1e-15);
  CHECK((pose.rotation - Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix())
            .norm() < 1e-15);
  // Coincident platform points: refused at the m1x column of that line.
  std::snprintf(row, sizeof row,
                "0,0,0,0,1,0.8,0,1,0.8,%.17g,%.17g,0.8,1,0,0,%.17g,%.17g,0,%.17g,%.17g,0\n", s, c,
                c, s, c, -s);
  try {
    ParseMeasurementCsv(std::string(header).append(row), "p.csv", 3);
    FAIL("a degenerate triangle was accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).rfind("p.csv:2:7: degenerate platform", 0) == 0);
  }
  // Finite coordinates whose centroid overflows ((3 x 1e308) / 3 is inf): refused, not a pose
  // of NaNs (the fuzz harness's finiteness invariant).
  const std::string huge =
      std::string(header).append("0,0,0,1e308,0,0,1e308,1,0,1e308,0,1,1,0,0,0,1,0,0,0,1\n");
  try {
    ParseMeasurementCsv(huge, "p.csv", 3);
    FAIL("a row whose pose overflows was accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          "p.csv:2:7: reflector coordinates too large: the pose they give is not finite");
  }
}

TEST_CASE("Measurement CSV: an id starting with '#' is written where it is not a comment") {
  // "id: any text without commas" (interface.md): '#3' is an id in any column but the first.
  const MeasurementSet set =
      ParseMeasurementCsv(Lines({"q1,q2,q3,id,x,y,z,qw,qx,qy,qz", "0.1,0.2,0.3,#3,0,0,0.8,1,0,0,0",
                                 "0.1,0.2,0.3,b,0,0,0.8,1,0,0,0"}),
                          "m.csv", 3);
  REQUIRE(set.rows.size() == 2);
  const std::string written = FormatMeasurementCsv(set, {});
  CHECK(written.rfind("q1,id,q2,q3,x,y,z,qw,qx,qy,qz\n", 0) == 0);
  const MeasurementSet back = ParseMeasurementCsv(written, "w.csv", 3);
  REQUIRE(back.rows.size() == 2);
  CHECK(back.rows[0].id == "#3");
  CHECK(back.rows[1].id == "b");
  // Without such an id the id column stays first.
  MeasurementSet plain = back;
  std::string three(1, '3');  // (not `= "3"`: GCC 12's false -Wrestrict, its bug 105329)
  plain.rows[0].id.swap(three);
  CHECK(FormatMeasurementCsv(plain, {}).rfind("id,q1,q2,q3,x,", 0) == 0);
}

TEST_CASE("Measurement CSV: an id starting with '#' and ending in '\\r' survives a write-back") {
  // The bug this catches: the '#' id written in the last column, where its '\r' reads back
  // as a CRLF line end ('#\r' became '#', found by the fuzz harness; regression input
  // tests/fuzz/regressions/measurement_csv/hash-id-carriage-return.csv).
  const MeasurementSet set = ParseMeasurementCsv(
      "q1,q2,q3,x,y,z,qw,qx,qy,qz,id\n0.1,0.2,0.3,0,0,0.8,1,0,0,0,#\r\r\n", "m.csv", 3);
  REQUIRE(set.rows.size() == 1);
  REQUIRE(set.rows[0].id == "#\r");
  const MeasurementSet back = ParseMeasurementCsv(FormatMeasurementCsv(set, {}), "w.csv", 3);
  REQUIRE(back.rows.size() == 1);
  CHECK(back.rows[0].id == "#\r");
  CHECK(back.rows[0].inputs == set.rows[0].inputs);
}

TEST_CASE(
    "Measurement CSV: a short row is refused at the column just past its end (catches a wrong "
    "column in the message)") {
  // "a,0.1,0.2" is 9 characters: the missing fields start at column 10.
  CHECK(ErrorOf(Lines({kHeader, kRow, "a,0.1,0.2"})) ==
        "m.csv:3:10: expected 11 fields as in the header, found 3");
  // Leading blanks count as characters of the line: "  a,0.1" is 7, column 8.
  CHECK(ErrorOf(Lines({kHeader, "  a,0.1"})) ==
        "m.csv:2:8: expected 11 fields as in the header, found 2");
}

TEST_CASE(
    "Measurement CSV: trailing junk after a number is refused, naming file:line:col and the "
    "column (catches accepting a number's prefix)") {
  // q1 starts at column 3 ("a," before it).
  CHECK(ErrorOf(Lines({kHeader, "a,0.1x,0.2,0.3,0.01,0.02,0.8,1,0,0,0"})) ==
        "m.csv:2:3: column 'q1': '0.1x' is not a number");
  // z starts at column 25 ("a,0.1,0.2,0.3,0.01,0.02," is 24 characters).
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8e,1,0,0,0"})) ==
        "m.csv:2:25: column 'z': '0.8e' is not a number");
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8 7,1,0,0,0"})) ==
        "m.csv:2:25: column 'z': '0.8 7' is not a number");
  // The last field: qz starts at column 35.
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0;"})) ==
        "m.csv:2:35: column 'qz': '0;' is not a number");
}

TEST_CASE(
    "Measurement CSV: the quaternion-norm tolerance is 1e-3 both ways, refused at the qw "
    "column (catches another tolerance)") {
  // qw starts at column 29 ("a,0.1,0.2,0.3,0.01,0.02,0.8," is 28 characters). The norm counts
  // every component: (0.8, 0.6, 0, 0) scaled, and (0, 0, 0.6, 0.8) scaled.
  SECTION("just inside: accepted and normalised") {
    for (const char* row : {"a,0.1,0.2,0.3,0.01,0.02,0.8,0.80072,0.60054,0,0",     // norm 1.0009
                            "a,0.1,0.2,0.3,0.01,0.02,0.8,0.79928,0.59946,0,0",     // norm 0.9991
                            "a,0.1,0.2,0.3,0.01,0.02,0.8,0,0,0.60054,0.80072"}) {  // 1.0009
      CAPTURE(row);
      REQUIRE(ErrorOf(Lines({kHeader, row})).empty());
      const Eigen::Matrix3d R =
          ParseMeasurementCsv(Lines({kHeader, row}), "m.csv", 3).rows[0].pose.rotation;
      CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-14);
      CHECK(R.determinant() == Approx(1.0).epsilon(1e-14));
    }
    // (0.8, 0.6, 0, 0) normalised: 2 atan2(0.6, 0.8) about x, by hand.
    const Eigen::Matrix3d R =
        ParseMeasurementCsv(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,0.80072,0.60054,0,0"}),
                            "m.csv", 3)
            .rows[0]
            .pose.rotation;
    const double angle = 2 * std::atan2(0.6, 0.8);
    Eigen::Matrix3d expected;
    expected << 1, 0, 0, 0, std::cos(angle), -std::sin(angle), 0, std::sin(angle), std::cos(angle);
    CHECK((R - expected).norm() < 1e-12);
  }
  SECTION("just outside: refused at qw with the norm") {
    CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,0.80088,0.60066,0,0"})) ==
          "m.csv:2:29: bad quaternion: norm 1.0011 is off 1 by more than 1e-3");
    CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,0.79912,0.59934,0,0"})) ==
          "m.csv:2:29: bad quaternion: norm 0.9989 is off 1 by more than 1e-3");
    CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,0,0,0.60066,0.80088"})) ==
          "m.csv:2:29: bad quaternion: norm 1.0011 is off 1 by more than 1e-3");
  }
}

// The reader converts each field as it splits the row, and reads a row again field by field
// when that one pass declines (a '+', a blank inside, a non-ASCII id, a number the fast path
// cannot decide). Either way the values must be what std::from_chars gives for each field's
// text without its blanks: the second method here, on fields this test splits itself.
TEST_CASE("Measurement CSV: every row reads the values std::from_chars gives for its fields") {
  // Columns in a shuffled order; the value of each comes from its field by name.
  const std::vector<std::string> columns = {"qz", "x",  "q2", "id", "qw", "y",
                                            "q1", "qx", "z",  "q3", "qy"};
  std::string text;
  for (size_t c = 0; c < columns.size(); ++c) text.append(c ? "," : "").append(columns[c]);
  text.append("\n");
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const char* const formats[] = {"%.17g", "%.16g", "%.6e", "%.3f", "%+.9f", "%.20f", "%g"};
  const char* const pads[] = {"", " ", "\t", "  "};
  const char* const ids[] = {"r", "caf\xC3\xA9", "  id with blanks", "#1"};
  std::vector<std::vector<std::string>> fields_of_rows;
  const int rows = 400;
  for (int r = 0; r < rows; ++r) {
    // A unit quaternion written at full precision, so the norm check passes.
    Eigen::Vector4d q(unit(random), unit(random), unit(random), unit(random));
    q.normalize();
    std::vector<std::string> fields;
    std::string line;
    for (size_t c = 0; c < columns.size(); ++c) {
      std::string field;
      char buffer[64];
      if (columns[c] == "id") {
        field = fmt::format("{}{}", ids[r % 4], r);
      } else if (columns[c][0] == 'q' && columns[c].size() == 2 && columns[c][1] > '9') {
        const int k = std::string("wxyz").find(columns[c][1]);
        std::snprintf(buffer, sizeof buffer, "%.17g", q[k]);
        field = buffer;
      } else {
        std::snprintf(buffer, sizeof buffer, formats[(r + c) % 7], unit(random));
        field = buffer;
      }
      fields.push_back(field);
      const char* pad = pads[(r * 3 + c) % 4];
      line.append(c ? "," : "").append(pad).append(field).append(pads[(r + c) % 4]);
    }
    text.append(line).append(r % 5 == 0 ? "\r\n" : "\n");
    fields_of_rows.push_back(fields);
  }
  const MeasurementSet set = ParseMeasurementCsv(text, "m.csv", 3);
  REQUIRE(set.rows.size() == static_cast<size_t>(rows));
  auto value = [&](int r, const char* name) {
    for (size_t c = 0; c < columns.size(); ++c) {
      if (columns[c] != name) continue;
      std::string_view f = fields_of_rows[static_cast<size_t>(r)][c];
      if (f.front() == '+') f.remove_prefix(1);  // from_chars takes no '+'
      double v = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      REQUIRE(ec == std::errc());
      REQUIRE(end == f.data() + f.size());
      return v;
    }
    FAIL("no column " << name);
    return 0.0;
  };
  for (int r = 0; r < rows; ++r) {
    CAPTURE(r);
    const Measurement& m = set.rows[static_cast<size_t>(r)];
    std::string id = fields_of_rows[static_cast<size_t>(r)][3];
    while (id.front() == ' ') id.erase(0, 1);
    CHECK(m.id == id);
    CHECK(m.line == r + 2);
    CHECK(m.inputs == Eigen::Vector3d(value(r, "q1"), value(r, "q2"), value(r, "q3")));
    CHECK(m.pose.position == Eigen::Vector3d(value(r, "x"), value(r, "y"), value(r, "z")));
    const Eigen::Vector4d q(value(r, "qw"), value(r, "qx"), value(r, "qy"), value(r, "qz"));
    CHECK(m.pose.rotation == RotationFromQuaternion(q));
  }
}

TEST_CASE("Measurement CSV: a fault after good fields is named at its own column") {
  // The one-pass reader has converted the fields before the fault; the message must still
  // be the field-by-field reader's. Columns counted by hand: "a,0.1,0.2,0.3," is 14.
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,+-0"})) ==
        "m.csv:2:35: column 'qz': '+-0' is not a number");
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,1e999,0.02,0.8,1,0,0,0"})) ==
        "m.csv:2:15: column 'x': value '1e999' is out of range");
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3, 0.01 ,0.02,0.8,1,0,0,0,"})) ==
        "m.csv:2:39: expected 11 fields as in the header, found 12");
  CHECK(ErrorOf(Lines({kHeader, " ,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0"})) ==
        "m.csv:2:2: column 'id': empty value");
  CHECK(ErrorOf(Lines({kHeader, "ab\xFF,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0"})) ==
        "m.csv:2:3: column 'id': 'ab\\xFF' is not valid UTF-8 (byte 0xFF)");
  // Blanks before qw move its column: "a,0.1,0.2,0.3,0.01,0.02,0.8," is 28, two blanks.
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,  0.5,0,0,0"})) ==
        "m.csv:2:31: bad quaternion: norm 0.5 is off 1 by more than 1e-3");
}

TEST_CASE("Measurement CSV: line ends after the last field, an id there included") {
  // The id last: its line end may be "\n", "\r\n", blanks before either, or the end of the
  // text with or without a '\r'. A '\r' inside a line is kept (and is no blank).
  const std::string text =
      "q1,q2,q3,x,y,z,qw,qx,qy,qz,id\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,a\r\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,b  \r\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0, c\t\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,d\re\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,f\r\r\n"
      "0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0,g\r";
  const MeasurementSet set = ParseMeasurementCsv(text, "m.csv", 3);
  REQUIRE(set.rows.size() == 6);
  CHECK(set.rows[0].id == "a");
  CHECK(set.rows[1].id == "b");
  CHECK(set.rows[2].id == "c");
  CHECK(set.rows[3].id == "d\re");
  CHECK(set.rows[4].id == "f\r");
  CHECK(set.rows[5].id == "g");
  CHECK(set.rows[5].line == 7);
  // A number last: the same line ends; a '\r' that does not end the line is refused.
  const std::string numbers =
      "id,q1,q2,q3,x,y,z,qw,qx,qy,qz\n"
      "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0 \r\n"
      "b,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,-0\r";
  const MeasurementSet last = ParseMeasurementCsv(numbers, "m.csv", 3);
  REQUIRE(last.rows.size() == 2);
  CHECK(last.rows[1].pose.position == Eigen::Vector3d(0.01, 0.02, 0.8));
  CHECK(ErrorOf(Lines({kHeader, "a,0.1,0.2,0.3,0.01,0.02,0.8,1,0,0,0\r\r"})) ==
        "m.csv:2:35: column 'qz': '0\\x0D' is not a number");
}
