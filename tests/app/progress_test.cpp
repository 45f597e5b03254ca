// app/progress.h: quiet unless its stream is a terminal.
#include "../../app/progress.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <string>

namespace {

std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) text += static_cast<char>(c);
  return text;
}

}  // namespace

TEST_CASE("Progress prints nothing when its stream is not a terminal", "[progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  {
    pkmcal::app::Progress progress("test", file);
    CHECK_FALSE(progress.enabled());
    progress.Update("step", 1, 10);
    progress.Update("step", 2, 10);
    progress.Clear();
  }
  CHECK(Contents(file).empty());
  std::fclose(file);
}

TEST_CASE("Progress draws and erases its line when forced", "[progress]") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  {
    pkmcal::app::Progress progress("test", file, true);
    CHECK(progress.enabled());
    progress.Update("step", 1, 10);
  }  // the destructor erases the line
  const std::string text = Contents(file);
  CHECK(text.find("test: step 1/10") != std::string::npos);
  CHECK(text.back() == '\r');
  std::fclose(file);
}
