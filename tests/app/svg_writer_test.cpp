// The report's SVG writer (app/svg_writer.h): escaping, ticks, the heat map's colours and cell
// geometry on a known grid, marked points, bars with error bars and log axes. Expected values
// are worked out by hand from the layout constants documented below.
#include "../../app/svg_writer.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace svg = pkmcal::app::svg;

namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The numeric attribute `name` of the element that starts at or before `at`.
double Attribute(const std::string& text, size_t at, const std::string& name) {
  const size_t start = text.rfind('<', at);
  const size_t key = text.find(" " + name + "=\"", start);
  REQUIRE(key != std::string::npos);
  return std::stod(text.substr(key + name.size() + 3));
}

// The value of the first `points="..."` of a <polyline> in `svg` ("" if there is none).
std::string FirstPolylinePoints(const std::string& svg) {
  const std::string key = "<polyline points=\"";
  const size_t begin = svg.find(key);
  if (begin == std::string::npos) return "";
  const size_t start = begin + key.size();
  return svg.substr(start, svg.find('"', start) - start);
}

// The first error bar's path `d="Mx y1Vy2..."` in `svg`: y1 and y2.
std::pair<double, double> FirstVerticalPath(const std::string& svg) {
  const std::string key = "class=\"error-bar\" d=\"M";
  const size_t begin = svg.find(key);
  REQUIRE(begin != std::string::npos);
  const size_t space = svg.find(' ', begin + key.size());
  const size_t v = svg.find('V', space);
  REQUIRE(space != std::string::npos);
  REQUIRE(v != std::string::npos);
  return {std::stod(svg.substr(space + 1, v - space - 1)), std::stod(svg.substr(v + 1))};
}

}  // namespace

TEST_CASE("SVG: text is escaped for XML") {
  CHECK(svg::XmlEscape("a<b & \"c\" 'd'>") == "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;");
  CHECK(svg::XmlEscape(std::string("x\x01y\tz")) == "xy\tz");  // control characters dropped
  svg::Plot plot("<title & more>", "x</text>", "y", 400, 200);
  plot.Polyline({{0, 0}, {1, 1}}, "black", "a<b");
  const std::string out = plot.Render();
  CHECK(out.find("<title & more>") == std::string::npos);
  CHECK(out.find("&lt;title &amp; more&gt;") != std::string::npos);
  CHECK(out.find("x&lt;/text&gt;") != std::string::npos);
  CHECK(out.find("a&lt;b") != std::string::npos);
}

TEST_CASE("SVG: nice ticks are 1, 2 or 5 times a power of ten inside the range") {
  const std::vector<double> unit = svg::NiceTicks(0.0, 1.0, 5);
  REQUIRE(unit.size() == 6);
  for (size_t k = 0; k < unit.size(); ++k) CHECK(unit[k] == Approx(0.2 * k).margin(1e-12));
  const std::vector<double> wide = svg::NiceTicks(-3.0, 7.0, 5);  // raw step 2
  CHECK(wide == std::vector<double>{-2.0, 0.0, 2.0, 4.0, 6.0});
  CHECK(svg::NiceTicks(1.0, 1.0).empty());
  CHECK(svg::NiceTicks(0.0, NAN).empty());
}

TEST_CASE("SVG: the heat map's ramp runs through its stops") {
  CHECK(svg::HeatColour(0.0) == "#141e6e");    // (20, 30, 110)
  CHECK(svg::HeatColour(0.25) == "#1e6ea0");   // the second stop (30, 110, 160)
  CHECK(svg::HeatColour(0.125) == "#194687");  // halfway: (25, 70, 135)
  CHECK(svg::HeatColour(1.0) == "#fae628");    // (250, 230, 40)
  CHECK(svg::HeatColour(2.0) == "#fae628");    // clamped
  CHECK(svg::HeatColour(-1.0) == "#141e6e");
}

TEST_CASE("SVG: a heat map of a known grid") {
  // 3 x 2 cells; the plot area of a 480 x 400 map is 480 - 78 - 150 = 252 wide and
  // 400 - 34 - 48 = 318 high, from (78, 34): cells 84 x 159, y increasing upwards.
  const std::vector<double> xs{0.0, 1.0, 2.0}, ys{10.0, 20.0};
  const std::vector<std::vector<double>> values{{1, 2, 3}, {4, 5, NAN}};
  const std::string out = svg::HeatMap("map", "q1", "q2", "sigma", xs, ys, values);
  CHECK(Count(out, "class=\"cell\"") == 6);
  struct Cell {
    std::string title, colour;
    double x, y;
  };
  // min 1 -> t 0, max 5 -> t 1, 2 -> t 0.25; the NaN cell grey.
  for (const Cell& c :
       {Cell{"(0, 10): 1", "#141e6e", 78, 193}, Cell{"(1, 10): 2", "#1e6ea0", 162, 193},
        Cell{"(1, 20): 5", "#fae628", 162, 34}, Cell{"(2, 20): nan", "#999999", 246, 34}}) {
    const size_t at = out.find("<title>" + c.title + "</title>");
    REQUIRE(at != std::string::npos);
    const size_t rect = out.rfind("<rect", at);
    CHECK(Attribute(out, rect + 1, "x") == Approx(c.x));
    CHECK(Attribute(out, rect + 1, "y") == Approx(c.y));
    CHECK(Attribute(out, rect + 1, "width") == Approx(84));
    CHECK(Attribute(out, rect + 1, "height") == Approx(159));
    CHECK(out.substr(rect, at - rect).find("fill=\"" + c.colour + "\"") != std::string::npos);
  }
  CHECK_THROWS_AS(svg::HeatMap("m", "x", "y", "v", xs, ys, {{1, 2, 3}}), std::invalid_argument);
  CHECK_THROWS_AS(svg::HeatMap("m", "x", "y", "v", xs, ys, {{1, 2}, {3, 4}}),
                  std::invalid_argument);
}

TEST_CASE("SVG: scatter marks points, polylines skip non-finite values") {
  svg::Plot plot("t", "x", "y");
  plot.Scatter({{1, 1}, {2, 2}, {3, 3}}, "blue", "rows", {false, true, false});
  plot.Polyline({{1, 1}, {2, NAN}, {3, 2}}, "green", "line");
  const std::string out = plot.Render();
  CHECK(Count(out, "class=\"marked\"") == 1);
  CHECK(Count(out, "class=\"point\"") == 2);
  CHECK(out.find(">outlier<") != std::string::npos);  // in the legend
  const std::string points = FirstPolylinePoints(out);
  REQUIRE(!points.empty());
  CHECK(Count(points, ",") == 2);  // two of the three points
}

TEST_CASE("SVG: bars with error bars are drawn to scale") {
  svg::Plot plot("t", "", "deviation");
  plot.Bars({"a", "b"}, {1.0, -2.0}, {0.5, NAN}, "grey");
  const std::string out = plot.Render();
  CHECK(Count(out, "class=\"bar\"") == 2);
  CHECK(Count(out, "class=\"error-bar\"") == 1);
  const size_t first = out.find("class=\"bar\"");
  const size_t second = out.find("class=\"bar\"", first + 1);
  const double h1 = Attribute(out, first, "height"), h2 = Attribute(out, second, "height");
  CHECK(h2 / h1 == Approx(2.0).epsilon(0.01));  // |-2| / |1| (coordinates rounded to 0.01)
  // The error bar spans 2 x 0.5 = one bar height: d="Mx top Vlow ...".
  const auto [top, low] = FirstVerticalPath(out);
  CHECK(low - top == Approx(h1).epsilon(0.01));
  CHECK_THROWS_AS(plot.Bars({"a"}, {1.0, 2.0}, {}, "grey"), std::invalid_argument);
}

TEST_CASE("SVG: a log axis labels its decades and leaves out values <= 0") {
  svg::Plot plot("t", "x", "y");
  plot.SetLogY(true);
  plot.Polyline({{0, 1e-3}, {1, 1e-5}, {2, 0.0}}, "black", "");
  const std::string out = plot.Render();
  for (const char* label : {">1e-05<", ">0.0001<", ">0.001<"}) {
    CHECK(out.find(label) != std::string::npos);
  }
  const std::string points = FirstPolylinePoints(out);
  REQUIRE(!points.empty());
  CHECK(Count(points, ",") == 2);
}

TEST_CASE("SVG: a log axis spanning less than a decade labels nice values") {
  svg::Plot plot("t", "x", "y");
  plot.SetLogY(true);
  plot.Polyline({{0, 2.1e-5}, {1, 2.9e-5}}, "black", "");
  const std::string out = plot.Render();
  // The padded span is 10^[log10(2.1e-5) - 0.007, log10(2.9e-5) + 0.007] = [2.066e-5,
  // 2.946e-5]; six steps of 1.47e-6 round up to 2e-6.
  for (const char* label : {">2.2e-05<", ">2.4e-05<", ">2.6e-05<", ">2.8e-05<"}) {
    CHECK(out.find(label) != std::string::npos);
  }
}
