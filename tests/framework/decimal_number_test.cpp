#include "pkmcal/framework/decimal_number.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

using namespace pkmcal;

namespace {

// What std::from_chars reads from the whole of `text`, as bits; false if it refuses it.
bool FromChars(const std::string& text, std::uint64_t* bits) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  std::memcpy(bits, &value, sizeof value);
  return true;
}

// The fast path either declines or gives std::from_chars's bits; counts how often it read.
struct Agreement {
  long read = 0, declined = 0, disagreed = 0;
  std::string first_disagreement;
  void Check(const std::string& text) {
    double value = 0.0;
    if (!ParsePlainDecimal(text, &value)) {
      ++declined;
      return;
    }
    ++read;
    std::uint64_t fast = 0, reference = 0;
    std::memcpy(&fast, &value, sizeof value);
    if (!FromChars(text, &reference) || fast != reference) {
      if (disagreed++ == 0) first_disagreement = text;
    }
  }
};

std::string Printf(const char* format, double x) {
  char buffer[400];
  std::snprintf(buffer, sizeof buffer, format, x);
  return buffer;
}

}  // namespace

TEST_CASE("Plain decimals: the fast path reads what from_chars reads, bit for bit") {
  std::mt19937_64 random(20261218);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Agreement agreement, tracker;
  for (int i = 0; i < 300000; ++i) {
    double x = 0.0;
    switch (i % 3) {
      case 0: {  // any finite double: every exponent
        const std::uint64_t bits = random();
        std::memcpy(&x, &bits, sizeof x);
        if (!std::isfinite(x)) continue;
        break;
      }
      case 1:  // a tracker's coordinates: metres around the origin
        x = unit(random);
        break;
      default:  // small and large magnitudes
        x = std::ldexp(unit(random), static_cast<int>(random() % 140) - 70);
    }
    // A tracker's coordinates as pkmcal and most tools write them must take the fast path.
    Agreement& counted = i % 3 == 1 ? tracker : agreement;
    counted.Check(Printf("%.17g", x));
    counted.Check(fmt::format("{}", x));  // the shortest text that reads back
    for (const char* format : {"%.16g", "%.15g", "%.6g", "%.3e", "%.12f"}) {
      agreement.Check(Printf(format, x));
    }
    // Random digit strings: up to 19 digits, a point anywhere, an exponent or none.
    const int digits = 1 + static_cast<int>(random() % 19);
    const int point = static_cast<int>(random() % (digits + 1));
    std::string text = (random() & 1) ? "-" : "";
    for (int k = 0; k < digits; ++k) {
      if (k == point && k > 0) text += '.';
      text += static_cast<char>('0' + random() % 10);
    }
    if (random() % 3 == 0) text += fmt::format("e{}", static_cast<int>(random() % 70) - 35);
    agreement.Check(text);
  }
  INFO("first disagreement: " << agreement.first_disagreement << tracker.first_disagreement);
  CHECK(agreement.disagreed == 0);
  CHECK(tracker.disagreed == 0);
  // Of numbers in [-1, 1] at 17 or fewer digits, only exact ties may decline: a handful.
  CHECK(tracker.read == 200000 - tracker.declined);
  CHECK(tracker.declined < 20);
}

TEST_CASE("Plain decimals: exact halfway cases and their neighbours round to even") {
  // 2^53 + 1 lies halfway between 2^53 and 2^53 + 2: ties to even gives 2^53. Its
  // neighbours one unit in the 20th significant digit away round away from the tie.
  Agreement agreement;
  for (const char* text :
       {"9007199254740993", "9007199254740993.0", "9007199254740995", "900719925474099.3e1",
        "9007199254740992.9", "9007199254740993.1", "1.00000000000000011102230246251565", "0.5",
        "2.2250738585072014e-308", "1e23", "8.589973e9", "123456789012345678", "4.9e-324"}) {
    agreement.Check(text);
  }
  CHECK(agreement.disagreed == 0);
  // The exact tie is exact in extended precision too: its low bits are the halfway pattern,
  // so the fast path leaves it to from_chars; one unit above it is decided, and rounds up.
  double value = 0.0;
  CHECK_FALSE(ParsePlainDecimal("9007199254740993", &value));
  REQUIRE(ParsePlainDecimal("9007199254740993.1", &value));
  CHECK(value == 9007199254740994.0);
}

TEST_CASE("Plain decimals: signs, zeros and the forms left to from_chars") {
  double value = 7.0;
  CHECK(ParsePlainDecimal("-0", &value));
  CHECK(value == 0.0);
  CHECK(std::signbit(value));
  CHECK(ParsePlainDecimal("0.000", &value));
  CHECK(!std::signbit(value));
  CHECK(ParsePlainDecimal("-1.25e+2", &value));
  CHECK(value == -125.0);
  CHECK(ParsePlainDecimal("0.1", &value));
  CHECK(value == 0.1);
  // 19 digits after the leading zeros, below 2^63: read (and exact: m < 2^53 here).
  CHECK(ParsePlainDecimal("-0.0000000000000000001234567", &value));
  CHECK(value == -1.234567e-19);
  CHECK(ParsePlainDecimal("00012345678.87654321", &value));
  CHECK(value == 12345678.87654321);
  // Declined, so the caller's from_chars (and its error messages) decide.
  for (const char* text : {"",
                           "-",
                           "+1",
                           "+-1",
                           "--1",
                           "1.",
                           ".5",
                           "-.5",
                           "1e",
                           "1e+",
                           "1e12345",
                           "1x",
                           " 1",
                           "1 ",
                           "nan",
                           "inf",
                           "-inf",
                           "0x1p3",
                           "1,5",
                           "1.2.3",
                           "12345678901234567890",
                           "9999999999999999999",
                           "0.00012345678901234567890",
                           "1e28",
                           "1e-28",
                           "e5",
                           "1e5.0"}) {
    value = 7.0;
    INFO(text);
    CHECK_FALSE(ParsePlainDecimal(text, &value));
    CHECK(value == 7.0);
  }
}

// The bug a fuzzer found (tests/fuzz/regressions/measurement_csv/exponent-overflow.csv): an
// exponent of ten or more digits overflowed the int it was summed in (undefined behaviour,
// caught by UBSan) before its length was checked. Such exponents decline; from_chars reads
// them (to infinity or zero, which the CSV reader then refuses or keeps as from_chars says).
TEST_CASE("Plain decimals: exponents of many digits decline without overflow") {
  double value = 0.0;
  for (const char* text : {"1e7348016750", "0.5e-99999999999", "2E+12345", "1e99999"}) {
    INFO(text);
    CHECK_FALSE(ParsePlainDecimal(text, &value));
  }
  // Four digits are still read when the power is in range; zero takes any short exponent.
  REQUIRE(ParsePlainDecimal("1.5e0010", &value));
  CHECK(value == 1.5e10);
  REQUIRE(ParsePlainDecimal("0e1234", &value));
  CHECK(value == 0.0);
}

// The prefix form reads a number and stops before what follows it: the number then is the text
// up to that point, read exactly as ParsePlainDecimal reads it alone, and std::from_chars
// (the second method) gives the same bits.
TEST_CASE("Plain decimals: the prefix form stops at the separator with the field's value") {
  std::mt19937_64 random(20261219);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  long read = 0, checked = 0, wrong = 0;
  std::string first_wrong;
  const char* const separators[] = {",", " ,", "\t", "", ";", "  "};
  for (int i = 0; i < 60000; ++i) {
    const double x = std::ldexp(unit(random), static_cast<int>(random() % 40) - 20);
    const char* const formats[] = {"%.17g", "%.16g", "%.6e", "%.3f", "%.12f", "%g"};
    const std::string number = Printf(formats[i % 6], x);
    const std::string separator = separators[(i / 6) % 6];
    // What follows the separator: more digits, as the next field of a row would start.
    const std::string text = number + separator + "7.25,1";
    const char* const begin = text.data();
    const char* const end = begin + (separator.empty() ? number.size() : text.size());
    double prefix = 0.0;
    const char* const stop = ParsePlainDecimalPrefix(begin, end, &prefix);
    double whole = 0.0;
    const bool alone = ParsePlainDecimal(number, &whole);
    ++checked;
    bool ok = alone ? stop == begin + number.size() : stop != begin + number.size();
    if (alone) {
      ++read;
      std::uint64_t a = 0, b = 0;
      std::memcpy(&a, &prefix, sizeof a);
      ok = ok && FromChars(number, &b) && a == b;
    }
    if (!ok && wrong++ == 0) first_wrong = text;
  }
  INFO("first wrong: " << first_wrong);
  CHECK(wrong == 0);
  CHECK(read > checked * 9 / 10);  // nearly all of them take the fast path
  // Hand-made cases: where it stops, and what it refuses.
  double value = 0.0;
  const std::string row = "-0.0125, 3e-4,x";
  const char* p = ParsePlainDecimalPrefix(row.data(), row.data() + row.size(), &value);
  REQUIRE(p == row.data() + 7);
  CHECK(value == -0.0125);
  p = ParsePlainDecimalPrefix(row.data() + 9, row.data() + row.size(), &value);
  REQUIRE(p == row.data() + 13);
  CHECK(value == 3e-4);
  for (const char* bad : {"1e,", "1.,", "+1,", ".5,", "-,", ",", "1e12345,"}) {
    INFO(bad);
    const std::string s = bad;
    CHECK(ParsePlainDecimalPrefix(s.data(), s.data() + s.size(), &value) == nullptr);
  }
  // A number the fast path cannot decide (an exact tie) declines here too.
  const std::string tie = "9007199254740993,1";
  CHECK(ParsePlainDecimalPrefix(tie.data(), tie.data() + tie.size(), &value) == nullptr);
}
