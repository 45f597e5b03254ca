#include "svg_writer.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace pkmcal::app::svg {
namespace {

constexpr double kLeft = 78, kRight = 150, kTop = 34, kBottom = 48, kBarBottom = 120;

struct Span {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // A span with room: a degenerate or empty one widened, the others padded by 5 %.
  Span Padded() const {
    Span s = *this;
    if (!(s.lo <= s.hi)) return {0.0, 1.0};
    if (s.hi - s.lo <= 1e-300 * std::max(1.0, std::abs(s.lo))) {
      const double d = s.lo == 0.0 ? 1.0 : 0.1 * std::abs(s.lo);
      return {s.lo - d, s.hi + d};
    }
    const double pad = 0.05 * (s.hi - s.lo);
    return {s.lo - pad, s.hi + pad};
  }
};

std::string Text(double x, double y, std::string_view text, std::string_view attributes = "") {
  return fmt::format("<text x=\"{}\" y=\"{}\"{}{}>{}</text>\n", Coordinate(x), Coordinate(y),
                     attributes.empty() ? "" : " ", attributes, XmlEscape(text));
}

std::string Label(double v) { return fmt::format("{:.3g}", v); }

}  // namespace

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') break;
        out += c;
    }
  }
  return out;
}

std::string Coordinate(double x) {
  if (!std::isfinite(x)) x = 0.0;
  std::string s = fmt::format("{:.2f}", x);
  if (s == "-0.00") s = "0.00";
  return s;
}

std::vector<double> NiceTicks(double lo, double hi, int count) {
  std::vector<double> ticks;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo) || count < 1) return ticks;
  const double raw = (hi - lo) / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first; k * step <= hi + 1e-9 * step; k += 1.0) {
    const double v = k * step;
    ticks.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

Plot::Plot(std::string title, std::string x_label, std::string y_label, int width, int height)
    : title_(std::move(title)),
      x_label_(std::move(x_label)),
      y_label_(std::move(y_label)),
      width_(width),
      height_(height) {}

void Plot::Polyline(std::vector<Point> points, std::string colour, std::string label) {
  series_.push_back({Series::kLine, std::move(points), {}, std::move(colour), std::move(label)});
}

void Plot::Scatter(std::vector<Point> points, std::string colour, std::string label,
                   std::vector<bool> marked) {
  marked.resize(points.size(), false);
  series_.push_back({Series::kScatter, std::move(points), std::move(marked), std::move(colour),
                     std::move(label)});
}

void Plot::Bars(std::vector<std::string> categories, std::vector<double> values,
                std::vector<double> errors, std::string colour) {
  if (values.size() != categories.size()) throw std::invalid_argument("Bars: sizes differ");
  errors.resize(values.size(), std::numeric_limits<double>::quiet_NaN());
  categories_ = std::move(categories);
  bar_values_ = std::move(values);
  bar_errors_ = std::move(errors);
  bar_colour_ = std::move(colour);
}

std::string Plot::Render() const {
  const bool bars = !categories_.empty();
  const double bottom = bars ? kBarBottom : kBottom;
  const double w = width_ - kLeft - kRight, h = height_ - kTop - bottom;
  auto y_of = [&](double y) {  // the axis coordinate of a value (log10 on a log axis)
    if (!log_y_) return y;
    return y > 0.0 ? std::log10(y) : std::numeric_limits<double>::quiet_NaN();
  };
  Span xs, ys;
  for (const Series& s : series_) {
    for (const Point& p : s.points) {
      if (!std::isfinite(p.x) || !std::isfinite(y_of(p.y))) continue;
      xs.Add(p.x);
      ys.Add(y_of(p.y));
    }
  }
  if (bars) {
    xs.Add(-0.5);
    xs.Add(static_cast<double>(categories_.size()) - 0.5);
    ys.Add(0.0);
    for (size_t k = 0; k < bar_values_.size(); ++k) {
      const double e = std::isfinite(bar_errors_[k]) ? std::abs(bar_errors_[k]) : 0.0;
      ys.Add(bar_values_[k] + e);
      ys.Add(bar_values_[k] - e);
    }
  }
  const Span x_span = bars ? xs : xs.Padded();
  const Span y_span = ys.Padded();
  auto px = [&](double x) { return kLeft + (x - x_span.lo) / (x_span.hi - x_span.lo) * w; };
  auto py = [&](double y) { return kTop + h - (y - y_span.lo) / (y_span.hi - y_span.lo) * h; };

  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"11\">\n",
      width_, height_);
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>\n", width_,
                     height_);
  out += Text(kLeft, 18, title_, "font-size=\"13\" font-weight=\"bold\"");
  // Axes and ticks.
  out += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n",
      Coordinate(kLeft), Coordinate(kTop), Coordinate(w), Coordinate(h));
  std::vector<double> y_ticks;
  if (log_y_) {
    for (double k = std::ceil(y_span.lo); k <= std::floor(y_span.hi); k += 1.0)
      y_ticks.push_back(k);
    if (y_ticks.size() < 2) {  // less than a decade: nice values, at their logarithms
      y_ticks.clear();
      for (const double v : NiceTicks(std::pow(10.0, y_span.lo), std::pow(10.0, y_span.hi), 6)) {
        if (v > 0.0) y_ticks.push_back(std::log10(v));
      }
    }
  } else {
    y_ticks = NiceTicks(y_span.lo, y_span.hi, 5);
  }
  for (const double t : y_ticks) {
    const double y = py(t);
    out += fmt::format("<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#ddd\"/>\n",
                       Coordinate(kLeft), Coordinate(y), Coordinate(kLeft + w), Coordinate(y));
    out += Text(kLeft - 4, y + 4, log_y_ ? fmt::format("{:.3g}", std::pow(10.0, t)) : Label(t),
                "text-anchor=\"end\"");
  }
  if (bars) {
    for (size_t k = 0; k < categories_.size(); ++k) {
      const double x = px(static_cast<double>(k));
      out += fmt::format(
          "<text x=\"{0}\" y=\"{1}\" text-anchor=\"end\" font-size=\"9\" "
          "transform=\"rotate(-60 {0} {1})\">{2}</text>\n",
          Coordinate(x + 3), Coordinate(kTop + h + 8), XmlEscape(categories_[k]));
    }
  } else {
    for (const double t : NiceTicks(x_span.lo, x_span.hi, 6)) {
      const double x = px(t);
      out += fmt::format("<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#444\"/>\n",
                         Coordinate(x), Coordinate(kTop + h), Coordinate(kTop + h + 4));
      out += Text(x, kTop + h + 16, Label(t), "text-anchor=\"middle\"");
    }
  }
  out += Text(kLeft + w / 2, height_ - 8, x_label_, "text-anchor=\"middle\"");
  out += fmt::format(
      "<text x=\"14\" y=\"{0}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {0})\">{1}"
      "</text>\n",
      Coordinate(kTop + h / 2), XmlEscape(y_label_));
  // Bars and error bars.
  if (bars) {
    const double half = std::max(1.0, 0.35 * w / static_cast<double>(categories_.size()));
    for (size_t k = 0; k < bar_values_.size(); ++k) {
      if (!std::isfinite(bar_values_[k])) continue;
      const double x = px(static_cast<double>(k));
      const double y0 = py(0.0), y1 = py(bar_values_[k]);
      out += fmt::format(
          "<rect class=\"bar\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>\n",
          Coordinate(x - half), Coordinate(std::min(y0, y1)), Coordinate(2 * half),
          Coordinate(std::abs(y1 - y0)), XmlEscape(bar_colour_));
      if (std::isfinite(bar_errors_[k])) {
        const double e = std::abs(bar_errors_[k]);
        const double top = py(bar_values_[k] + e), low = py(bar_values_[k] - e);
        out += fmt::format(
            "<path class=\"error-bar\" d=\"M{0} {1}V{2}M{3} {1}H{4}M{3} {2}H{4}\" "
            "stroke=\"black\" fill=\"none\"/>\n",
            Coordinate(x), Coordinate(top), Coordinate(low), Coordinate(x - half / 2),
            Coordinate(x + half / 2));
      }
    }
  }
  // Series and legend.
  double legend_y = kTop + 10;
  bool any_marked = false;
  for (const Series& s : series_) {
    std::string path;
    for (size_t k = 0; k < s.points.size(); ++k) {
      const Point& p = s.points[k];
      const double y = y_of(p.y);
      if (!std::isfinite(p.x) || !std::isfinite(y)) continue;
      if (s.kind == Series::kLine) {
        path +=
            fmt::format("{}{},{}", path.empty() ? "" : " ", Coordinate(px(p.x)), Coordinate(py(y)));
      } else if (s.marked[k]) {
        any_marked = true;
        out += fmt::format(
            "<g class=\"marked\"><circle cx=\"{0}\" cy=\"{1}\" r=\"5\" fill=\"none\" "
            "stroke=\"red\" stroke-width=\"1.5\"/><path d=\"M{2} {3}L{4} {5}M{2} {5}L{4} {3}\" "
            "stroke=\"red\"/></g>\n",
            Coordinate(px(p.x)), Coordinate(py(y)), Coordinate(px(p.x) - 3), Coordinate(py(y) - 3),
            Coordinate(px(p.x) + 3), Coordinate(py(y) + 3));
      } else {
        out += fmt::format("<circle class=\"point\" cx=\"{}\" cy=\"{}\" r=\"2\" fill=\"{}\"/>\n",
                           Coordinate(px(p.x)), Coordinate(py(y)), XmlEscape(s.colour));
      }
    }
    if (s.kind == Series::kLine && !path.empty()) {
      out += fmt::format(
          "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>\n", path,
          XmlEscape(s.colour));
    }
    if (!s.label.empty()) {
      out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{}\"/>\n",
                         Coordinate(kLeft + w + 10), Coordinate(legend_y - 9), XmlEscape(s.colour));
      out += Text(kLeft + w + 24, legend_y, s.label);
      legend_y += 15;
    }
  }
  if (any_marked) {
    out += fmt::format(
        "<circle cx=\"{}\" cy=\"{}\" r=\"5\" fill=\"none\" stroke=\"red\" stroke-width=\"1.5\"/>\n",
        Coordinate(kLeft + w + 15), Coordinate(legend_y - 4));
    out += Text(kLeft + w + 24, legend_y, "outlier");
  }
  out += "</svg>\n";
  return out;
}

std::string HeatColour(double t) {
  if (!std::isfinite(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0);
  // Stops of the ramp (r, g, b): our own dark-blue-to-yellow choice.
  static constexpr std::array<std::array<double, 3>, 5> kStops = {
      {{20, 30, 110}, {30, 110, 160}, {40, 170, 130}, {150, 210, 60}, {250, 230, 40}}};
  const double s = t * (kStops.size() - 1);
  const size_t i = std::min(static_cast<size_t>(s), kStops.size() - 2);
  const double f = s - static_cast<double>(i);
  int c[3];
  for (int k = 0; k < 3; ++k) {
    c[k] = static_cast<int>(std::lround(kStops[i][k] + f * (kStops[i + 1][k] - kStops[i][k])));
  }
  return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
}

std::string HeatMap(const std::string& title, const std::string& x_label,
                    const std::string& y_label, const std::string& value_label,
                    const std::vector<double>& xs, const std::vector<double>& ys,
                    const std::vector<std::vector<double>>& values, int width, int height) {
  if (xs.empty() || ys.empty() || values.size() != ys.size()) {
    throw std::invalid_argument("HeatMap: values must have one row per y");
  }
  for (const auto& row : values) {
    if (row.size() != xs.size()) throw std::invalid_argument("HeatMap: a row's size is not xs'");
  }
  Span v;
  for (const auto& row : values) {
    for (const double x : row) v.Add(x);
  }
  const double dx = xs.size() > 1 ? (xs.back() - xs.front()) / (xs.size() - 1) : 1.0;
  const double dy = ys.size() > 1 ? (ys.back() - ys.front()) / (ys.size() - 1) : 1.0;
  const double x0 = xs.front() - dx / 2, x1 = xs.back() + dx / 2;
  const double y0 = ys.front() - dy / 2, y1 = ys.back() + dy / 2;
  const double w = width - kLeft - kRight, h = height - kTop - kBottom;
  auto px = [&](double x) { return kLeft + (x - x0) / (x1 - x0) * w; };
  auto py = [&](double y) { return kTop + h - (y - y0) / (y1 - y0) * h; };
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"11\">\n",
      width, height);
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>\n", width,
                     height);
  out += Text(kLeft, 18, title, "font-size=\"13\" font-weight=\"bold\"");
  const double cell_w = w / static_cast<double>(xs.size()),
               cell_h = h / static_cast<double>(ys.size());
  for (size_t j = 0; j < ys.size(); ++j) {
    for (size_t i = 0; i < xs.size(); ++i) {
      const double value = values[j][i];
      const std::string colour = !std::isfinite(value) ? "#999999"
                                 : v.hi > v.lo         ? HeatColour((value - v.lo) / (v.hi - v.lo))
                                                       : HeatColour(0.5);
      out += fmt::format(
          "<rect class=\"cell\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\">"
          "<title>{}</title></rect>\n",
          Coordinate(px(xs[i]) - cell_w / 2), Coordinate(py(ys[j]) - cell_h / 2),
          Coordinate(cell_w), Coordinate(cell_h), colour,
          XmlEscape(fmt::format("({:.4g}, {:.4g}): {:.4g}", xs[i], ys[j], value)));
    }
  }
  out += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n",
      Coordinate(kLeft), Coordinate(kTop), Coordinate(w), Coordinate(h));
  for (const double t : NiceTicks(x0, x1, 5)) {
    out += Text(px(t), kTop + h + 16, Label(t), "text-anchor=\"middle\"");
  }
  for (const double t : NiceTicks(y0, y1, 5)) {
    out += Text(kLeft - 4, py(t) + 4, Label(t), "text-anchor=\"end\"");
  }
  out += Text(kLeft + w / 2, height - 8, x_label, "text-anchor=\"middle\"");
  out += fmt::format(
      "<text x=\"14\" y=\"{0}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {0})\">{1}"
      "</text>\n",
      Coordinate(kTop + h / 2), XmlEscape(y_label));
  // The colour bar: ten steps from the smallest value (bottom) to the largest (top).
  const double bar_x = kLeft + w + 20;
  for (int k = 0; k < 10; ++k) {
    out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"14\" height=\"{}\" fill=\"{}\"/>\n",
                       Coordinate(bar_x), Coordinate(kTop + h - (k + 1) * h / 10),
                       Coordinate(h / 10 + 0.5), HeatColour((k + 0.5) / 10));
  }
  const bool finite = v.lo <= v.hi;
  out += Text(bar_x + 18, kTop + 10, finite ? Label(v.hi) : "n/a");
  out += Text(bar_x + 18, kTop + h, finite ? Label(v.lo) : "n/a");
  out += Text(bar_x, kTop - 6, value_label);
  out += "</svg>\n";
  return out;
}

}  // namespace pkmcal::app::svg
