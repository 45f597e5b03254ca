#pragma once
// A small SVG writer for `pkmcal report` (docs/report.md): one plot of axes with ticks and
// labels, polylines, scatter points (some marked), bars with error bars; and a heat map of a
// grid. Every text is escaped for XML; non-finite values (and values <= 0 on a log axis) are
// left out. The output is a standalone <svg> element, fit to inline in XHTML.

#include <string>
#include <string_view>
#include <vector>

namespace pkmcal::app::svg {

/// `text` with &, <, >, " and ' as XML entities, and control characters other than tab and
/// newline (not allowed in XML 1.0) dropped.
std::string XmlEscape(std::string_view text);

/// A number as SVG attributes write it: 2 decimals, no exponent.
std::string Coordinate(double x);

/// "Nice" tick values covering [lo, hi]: about `count` steps of 1, 2 or 5 times a power of 10.
std::vector<double> NiceTicks(double lo, double hi, int count = 5);

struct Point {
  double x = 0.0, y = 0.0;
};

class Plot {
 public:
  Plot(std::string title, std::string x_label, std::string y_label, int width = 640,
       int height = 300);
  void SetLogY(bool log_y) { log_y_ = log_y; }
  void Polyline(std::vector<Point> points, std::string colour, std::string label);
  /// Points; those with marked[k] true drawn as a red ring with a cross and labelled
  /// `marked_label` in the legend.
  void Scatter(std::vector<Point> points, std::string colour, std::string label,
               std::vector<bool> marked = {});
  /// One bar per category (x = 0, 1, ...) from 0 to values[k], with an error bar of
  /// ±errors[k] where errors[k] is finite (errors may be empty).
  void Bars(std::vector<std::string> categories, std::vector<double> values,
            std::vector<double> errors, std::string colour);
  std::string Render() const;

 private:
  struct Series {
    enum Kind { kLine, kScatter } kind;
    std::vector<Point> points;
    std::vector<bool> marked;
    std::string colour, label;
  };
  std::string title_, x_label_, y_label_;
  int width_, height_;
  bool log_y_ = false;
  std::vector<Series> series_;
  std::vector<std::string> categories_;
  std::vector<double> bar_values_, bar_errors_;
  std::string bar_colour_;
};

/// The colour of t in [0, 1] (clamped) on the heat map's ramp, "#rrggbb": dark blue at 0
/// through teal and green to yellow at 1.
std::string HeatColour(double t);

/// A heat map of values[j][i] at (xs[i], ys[j]) (xs and ys increasing, evenly spaced): one cell
/// per value centred on its point, coloured from the smallest finite value (HeatColour(0)) to
/// the largest (HeatColour(1)), a non-finite value grey; with a colour bar labelled
/// `value_label`. Throws std::invalid_argument if the sizes do not match.
std::string HeatMap(const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::string& value_label,
                    const std::vector<double>& xs, const std::vector<double>& ys,
                    const std::vector<std::vector<double>>& values, int width = 480,
                    int height = 400);

}  // namespace pkmcal::app::svg
