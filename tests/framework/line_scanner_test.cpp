#include "pkmcal/framework/line_scanner.h"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

using namespace pkmcal;

namespace {

// Every line of `text` as "NUMBER:TEXT".
std::vector<std::string> Lines(std::string_view text) {
  std::vector<std::string> out;
  LineScanner scanner(text);
  for (TextLine line; scanner.Next(&line);) {
    out.push_back(std::to_string(line.number) + ":" + std::string(line.text));
  }
  return out;
}

using V = std::vector<std::string>;

}  // namespace

TEST_CASE("Line scanner: line ends, numbers, the byte-order mark") {
  CHECK(Lines("").empty());
  CHECK(Lines("\n") == V{"1:"});
  CHECK(Lines("a") == V{"1:a"});
  CHECK(Lines("a\n") == V{"1:a"});  // no empty line after the last line end
  CHECK(Lines("a\nb") == V{"1:a", "2:b"});
  CHECK(Lines("a\r\n\r\nb\r\n") == V{"1:a", "2:", "3:b"});
  CHECK(Lines("a\rb\n") == V{"1:a\rb"});  // a '\r' inside a line stays
  CHECK(Lines("a\r") == V{"1:a"});        // one that ends the text's last line goes
  CHECK(Lines("\xEF\xBB\xBFid,q1\n1,2\n") == V{"1:id,q1", "2:1,2"});
  CHECK(Lines("x\n\xEF\xBB\xBFy") == V{"1:x", "2:\xEF\xBB\xBFy"});  // a mark only at the start
  CHECK(Lines("\xEF\xBB\xBF") == V{});
}

TEST_CASE("Line scanner: lines are views into the text; line numbers are 64-bit") {
  const std::string text = "first\nsecond";
  LineScanner scanner(text);
  TextLine line;
  REQUIRE(scanner.Next(&line));
  CHECK(line.text.data() == text.data());
  REQUIRE(scanner.Next(&line));
  CHECK(line.text.data() == text.data() + 6);
  CHECK(!scanner.Next(&line));
  CHECK(!scanner.Next(&line));  // and stays at the end
  static_assert(sizeof(TextLine::number) == 8, "line numbers are 64-bit");
}
