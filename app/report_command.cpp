#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/pose_uncertainty.h"
#include "report_covariance.h"
#include "report_html.h"
#include "svg_writer.h"

// Names here live in their own namespace: the app is a unity build.
namespace pkmcal::app::report_page {

constexpr const char* kColours[] = {"#1f5fa8", "#d9731a", "#2e9e44", "#9b3fb5",
                                    "#8c564b", "#c2417f", "#5f6b6d", "#a8a21f"};
std::string Colour(size_t k) { return kColours[k % (sizeof(kColours) / sizeof(kColours[0]))]; }

double Num(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}
double NumAt(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) ? Num(j[key]) : std::numeric_limits<double>::quiet_NaN();
}
std::string Str(const nlohmann::json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number_integer()) return std::to_string(j.get<long long>());
  return {};
}
std::string StrAt(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) ? Str(j[key]) : std::string();
}
const nlohmann::json& ArrayAt(const nlohmann::json& j, const char* key) {
  static const nlohmann::json empty = nlohmann::json::array();
  return j.is_object() && j.contains(key) && j[key].is_array() ? j[key] : empty;
}
std::string E(std::string_view text) { return svg::XmlEscape(text); }
std::string Sci(double x) { return std::isfinite(x) ? fmt::format("{:.4e}", x) : "&#8211;"; }
std::string G(double x) { return std::isfinite(x) ? fmt::format("{:.6g}", x) : "&#8211;"; }

// An SVG inlined in HTML needs no namespace declaration (and the page names no URL at all).
std::string Inline(std::string svg_text) {
  const std::string xmlns = " xmlns=\"http://www.w3.org/2000/svg\"";
  if (const size_t at = svg_text.find(xmlns); at != std::string::npos)
    svg_text.erase(at, xmlns.size());
  return "<div class=\"plot\">" + svg_text + "</div>\n";
}

std::string StageTable(const nlohmann::json& report) {
  std::string out =
      "<table><tr><th>stage</th><th>limb</th><th>iterations</th><th>start rms [m]</th>"
      "<th>final rms [m]</th><th>condition</th><th>termination</th></tr>\n";
  for (const nlohmann::json& stage : ArrayAt(report, "stages")) {
    for (const nlohmann::json& limb : ArrayAt(stage, "limbs")) {
      const nlohmann::json& history = ArrayAt(limb, "rms_history_m");
      out += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></"
          "tr>\n",
          E(StrAt(stage, "name")), E(StrAt(limb, "limb")), E(StrAt(limb, "iterations")),
          Sci(history.empty() ? std::numeric_limits<double>::quiet_NaN() : Num(history[0])),
          Sci(NumAt(limb, "rms_m")), Sci(NumAt(limb, "condition")), E(StrAt(limb, "termination")));
    }
  }
  return out + "</table>\n";
}

std::string ResidualSection(const nlohmann::json& report) {
  std::string out = "<h2>Residuals per row and limb</h2>\n";
  if (!report.contains("residuals") || !report["residuals"].is_object()) {
    return out + "<p>The report records no per-row residuals (written by an older pkmcal).</p>\n";
  }
  const nlohmann::json& blocks = ArrayAt(report["residuals"], "blocks");
  const nlohmann::json& rows = ArrayAt(report["residuals"], "rows");
  std::set<long long> outlier_lines;
  for (const nlohmann::json& o : ArrayAt(report, "outliers")) {
    const double line = NumAt(o, "line");
    if (std::isfinite(line)) outlier_lines.insert(static_cast<long long>(line));
  }
  out +=
      "<p>The norm of each row's residual block in each sub-problem at the final estimate "
      "(m; rad in an angular stage), against the row's place in the file";
  out += report.contains("outliers") ? "; rows found to be blunders are ringed in red.</p>\n"
                                     : ".</p>\n";
  // One plot per stage, a series per limb.
  std::vector<std::string> stage_order;
  std::map<std::string, std::vector<size_t>> by_stage;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const std::string name = StrAt(blocks[b], "stage");
    if (!by_stage.count(name)) stage_order.push_back(name);
    by_stage[name].push_back(b);
  }
  for (const std::string& stage : stage_order) {
    svg::Plot plot("stage " + stage, "data row", "|r| of the row");
    for (size_t s = 0; s < by_stage[stage].size(); ++s) {
      const size_t b = by_stage[stage][s];
      std::vector<svg::Point> points;
      std::vector<bool> marked;
      for (size_t k = 0; k < rows.size(); ++k) {
        const nlohmann::json& norms = ArrayAt(rows[k], "norms");
        points.push_back({static_cast<double>(k + 1), b < norms.size() ? Num(norms[b]) : NAN});
        const double line = NumAt(rows[k], "line");
        marked.push_back(std::isfinite(line) &&
                         outlier_lines.count(static_cast<long long>(line)) > 0);
      }
      plot.Scatter(std::move(points), Colour(s), "limb " + StrAt(blocks[b], "limb"),
                   std::move(marked));
    }
    out += Inline(plot.Render());
  }
  if (report.contains("outliers")) {
    const nlohmann::json& outliers = ArrayAt(report, "outliers");
    out += fmt::format("<h3>Outliers ({})</h3>\n", outliers.size());
    if (outliers.empty()) {
      out += "<p>None.</p>\n";
    } else {
      out +=
          "<table><tr><th>id</th><th>line</th><th>stage</th><th>limb</th>"
          "<th>residual</th></tr>\n";
      for (const nlohmann::json& o : outliers) {
        const double r =
            o.contains("residual_m") ? NumAt(o, "residual_m") : NumAt(o, "residual_rad");
        out += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                           E(StrAt(o, "id")), E(StrAt(o, "line")), E(StrAt(o, "stage")),
                           E(StrAt(o, "limb")), Sci(r));
      }
      out += "</table>\n";
    }
  }
  return out;
}

std::string ConvergenceSection(const nlohmann::json& report) {
  std::string out =
      "<h2>Convergence</h2>\n<p>RMS residual after each update, per sub-problem "
      "(iteration 0: the start).</p>\n";
  for (const nlohmann::json& stage : ArrayAt(report, "stages")) {
    svg::Plot plot("stage " + StrAt(stage, "name"), "iteration", "rms [m]");
    plot.SetLogY(true);
    size_t s = 0;
    for (const nlohmann::json& limb : ArrayAt(stage, "limbs")) {
      std::vector<svg::Point> points;
      const nlohmann::json& history = ArrayAt(limb, "rms_history_m");
      for (size_t k = 0; k < history.size(); ++k) {
        points.push_back({static_cast<double>(k), Num(history[k])});
      }
      plot.Polyline(std::move(points), Colour(s++), "limb " + StrAt(limb, "limb"));
    }
    out += Inline(plot.Render());
  }
  return out;
}

std::string ParameterSection(const nlohmann::json& report) {
  std::string out = "<h2>Parameters: deviations from nominal</h2>\n";
  if (!report.contains("parameters") || !report["parameters"].is_array()) {
    return out + "<p>The report records no parameter values (written by an older pkmcal).</p>\n";
  }
  out +=
      "<p>Identified minus nominal, per component (m for lengths and positions, rad for "
      "angles, plain for unit-vector components), with error bars of one standard "
      "deviation where the standard deviations are in the same coordinates (not for unit "
      "vectors, whose deviations are in tangent coordinates: see the table).</p>\n";
  std::vector<std::string> stage_order;
  std::map<std::string, std::vector<const nlohmann::json*>> by_stage;
  for (const nlohmann::json& p : report["parameters"]) {
    const std::string stage = StrAt(p, "stage");
    if (!by_stage.count(stage)) stage_order.push_back(stage);
    by_stage[stage].push_back(&p);
  }
  std::string table =
      "<table><tr><th>parameter</th><th>nominal</th><th>identified</th><th>deviation</th>"
      "<th>std dev</th></tr>\n";
  for (const std::string& stage : stage_order) {
    std::vector<std::string> names;
    std::vector<double> values, errors;
    for (const nlohmann::json* p : by_stage[stage]) {
      const nlohmann::json& nominal = ArrayAt(*p, "nominal");
      const nlohmann::json& identified = ArrayAt(*p, "identified");
      const nlohmann::json& sd = ArrayAt(*p, "std_dev");
      const bool same = sd.size() == identified.size();
      const std::string name = StrAt(*p, "name");
      for (size_t k = 0; k < identified.size(); ++k) {
        const double deviation = k < nominal.size() ? Num(identified[k]) - Num(nominal[k]) : NAN;
        const std::string label = identified.size() > 1 ? fmt::format("{}[{}]", name, k) : name;
        names.push_back(label);
        values.push_back(deviation);
        errors.push_back(same ? Num(sd[k]) : NAN);
        table += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", E(label),
            G(k < nominal.size() ? Num(nominal[k]) : NAN), G(Num(identified[k])), Sci(deviation),
            same ? Sci(Num(sd[k])) : (k < sd.size() ? Sci(Num(sd[k])) + " (tangent)" : "&#8211;"));
      }
    }
    if (names.empty()) continue;
    const int width = std::max(480, 240 + 14 * static_cast<int>(names.size()));
    svg::Plot plot("identified in stage " + stage, "", "deviation", width, 340);
    plot.Bars(std::move(names), std::move(values), std::move(errors), "#6b8fc9");
    out += Inline(plot.Render());
  }
  return out + table + "</table>\n";
}

std::string SingularValueSection(const nlohmann::json& report) {
  std::string out =
      "<h2>Singular values</h2>\n<p>Of each sub-problem's Jacobian, largest "
      "first.</p>\n";
  svg::Plot plot("singular values", "index", "singular value", 640, 320);
  plot.SetLogY(true);
  size_t s = 0;
  for (const nlohmann::json& stage : ArrayAt(report, "stages")) {
    for (const nlohmann::json& limb : ArrayAt(stage, "limbs")) {
      std::vector<svg::Point> points;
      const nlohmann::json& values = ArrayAt(limb, "singular_values");
      for (size_t k = 0; k < values.size(); ++k) {
        points.push_back({static_cast<double>(k + 1), Num(values[k])});
      }
      plot.Polyline(std::move(points), Colour(s++),
                    StrAt(stage, "name") + " " + StrAt(limb, "limb"));
    }
  }
  return out + Inline(plot.Render());
}

std::string ErrorSummary(const std::string& what, const nlohmann::json& v) {
  std::string out = "<tr><td>" + E(what) + "</td>";
  for (const char* key : {"position_error_m", "orientation_error_rad"}) {
    const nlohmann::json& s = v.is_object() && v.contains(key) ? v[key] : nlohmann::json();
    out += fmt::format("<td>{}</td><td>{}</td><td>{}</td>", Sci(NumAt(s, "mean")),
                       Sci(NumAt(s, "rms")), Sci(NumAt(s, "max")));
  }
  return out + "</tr>\n";
}

std::string BeforeAfterSection(const nlohmann::json& before, const nlohmann::json& after) {
  std::string out = "<h2>Errors before and after calibration</h2>\n";
  out +=
      "<table><tr><th>model</th><th>position mean [m]</th><th>rms</th><th>max</th>"
      "<th>orientation mean [rad]</th><th>rms</th><th>max</th></tr>\n";
  out += ErrorSummary("nominal (before)", before) + ErrorSummary("calibrated (after)", after);
  out += "</table>\n";
  using Axis = std::pair<const char*, const char*>;
  for (const auto& [key, unit] :
       {Axis{"position_error_m", "m"}, Axis{"orientation_error_rad", "rad"}}) {
    svg::Plot plot(std::string(key) == "position_error_m" ? "position error per row"
                                                          : "orientation error per row",
                   "data row", std::string("error [") + unit + "]");
    plot.SetLogY(true);
    size_t s = 0;
    using Model = std::pair<const char*, const nlohmann::json*>;
    for (const auto& [label, v] : {Model{"before", &before}, Model{"after", &after}}) {
      std::vector<svg::Point> points;
      const nlohmann::json& rows = ArrayAt(*v, "rows");
      for (size_t k = 0; k < rows.size(); ++k) {
        points.push_back({static_cast<double>(k + 1), NumAt(rows[k], key)});
      }
      plot.Scatter(std::move(points), Colour(s++), label);
    }
    out += Inline(plot.Render());
  }
  return out;
}

}  // namespace pkmcal::app::report_page

namespace pkmcal::app {

PositionSigmaAt PositionSigmaFromCovariance(const Mechanism& model, const nlohmann::json& report) {
  // The report's own file was read and checked before; a malformed covariance draws no map.
  ParameterCovariance covariance;
  try {
    covariance = CovarianceFromReport(report, "report", model.name());
    PredictPoseSigmas(model, covariance, {});  // the names must be the model's plan's
  } catch (const Error&) {
    return {};
  }
  return [&model, covariance](const Eigen::VectorXd& inputs) -> std::optional<double> {
    const std::vector<PoseSigma> sigma = PredictPoseSigmas(model, covariance, {inputs});
    if (sigma.empty() || !sigma.front().converged) return std::nullopt;
    return sigma.front().position_m;
  };
}

std::string PredictedErrorMapSvg(const Mechanism& model, double range,
                                 const PositionSigmaAt& sigma_at, int levels) {
  const int n = model.num_actuators();
  std::vector<double> axis;
  for (int k = 0; k < levels; ++k) {
    axis.push_back(levels == 1 ? 0.0 : -range + 2.0 * range * k / (levels - 1));
  }
  std::vector<std::vector<double>> values(axis.size(), std::vector<double>(axis.size()));
  for (size_t j = 0; j < axis.size(); ++j) {
    for (size_t i = 0; i < axis.size(); ++i) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
      q[0] = axis[i];
      if (n > 1) q[1] = axis[j];
      const std::optional<double> sigma = sigma_at(q);
      values[j][i] = sigma ? *sigma : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return svg::HeatMap("predicted position error (other inputs 0)", "q1", "q2", "sigma [m]", axis,
                      axis, values);
}

std::string ReportHtml(const ReportPage& page) {
  using namespace report_page;
  const nlohmann::json& report = *page.report;
  const std::string title =
      fmt::format("pkmcal calibration report: {}", StrAt(report, "mechanism"));
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>" + E(title) +
      "</title>\n<style>\nbody{font-family:sans-serif;margin:2em;max-width:70em}"
      "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
      "text-align:right}th{background:#eee}.plot{margin:1em 0}\n</style>\n</head>\n<body>\n";
  out += "<h1>" + E(title) + "</h1>\n";
  out += fmt::format("<p>Report {}; model {}; optimizer {}.", E(page.report_path),
                     E(page.model_path), E(StrAt(report, "optimizer")));
  if (report.contains("rows_used")) out += " Rows used: " + E(StrAt(report, "rows_used")) + ".";
  out += "</p>\n<h2>Stages</h2>\n" + StageTable(report);
  out += ResidualSection(report);
  out += ConvergenceSection(report);
  out += ParameterSection(report);
  out += SingularValueSection(report);
  if (page.before && page.after) out += BeforeAfterSection(*page.before, *page.after);
  if (report.contains("covariance")) {
    out += "<h2>Predicted error map</h2>\n";
    const PositionSigmaAt sigma_at = PositionSigmaFromCovariance(*page.model, report);
    if (sigma_at) {
      out += "<p>Position error predicted from the parameter covariance over q1 and q2.</p>\n";
      out += Inline(PredictedErrorMapSvg(*page.model, page.input_range, sigma_at));
    } else {
      out += "<p>The report's covariance does not name this model's parameters: no map.</p>\n";
    }
  }
  return out + "</body>\n</html>\n";
}

namespace {

// A JSON input file, or InputError "FILE:LINE:COL: invalid JSON: ...".
nlohmann::json ReadJsonInput(const std::string& path) {
  const std::string text = ReadTextFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const size_t byte = std::min(e.byte > 0 ? e.byte - 1 : 0, text.size());
    size_t line = 1, column = 1;
    for (size_t k = 0; k < byte; ++k) {
      if (text[k] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    throw InputError(fmt::format("{}:{}:{}: invalid JSON", path, line, column));
  } catch (const nlohmann::json::exception&) {
    throw InputError(fmt::format("{}: invalid JSON", path));
  }
}

void CheckCalibrateReport(const nlohmann::json& j, const std::string& path) {
  const bool ok = j.is_object() && j.contains("mechanism") && j["mechanism"].is_string() &&
                  j.contains("stages") && j["stages"].is_array() &&
                  std::all_of(j["stages"].begin(), j["stages"].end(), [](const nlohmann::json& s) {
                    return s.is_object() && s.contains("limbs") && s["limbs"].is_array();
                  });
  if (!ok) {
    throw InputError(fmt::format("{}: not a calibrate report (no mechanism and stages)", path));
  }
}

void CheckValidateRows(const nlohmann::json& j, const std::string& path) {
  if (!j.is_object() || !j.contains("rows") || !j["rows"].is_array()) {
    throw InputError(fmt::format("{}: not a `validate --json --rows` output (no rows)", path));
  }
}

}  // namespace

int RunReport(const MechanismRegistry& registry, const ReportOptions& options) {
  if (options.before.empty() != options.after.empty()) {
    throw UsageError("--before and --after go together");
  }
  const std::vector<std::string> inputs =
      CommandInputs(registry, {options.report, options.model, options.before, options.after});
  CheckOutputs({options.html}, inputs);
  const nlohmann::json report = ReadJsonInput(options.report);
  CheckCalibrateReport(report, options.report);
  const LoadedModel model = LoadModel(registry, options.model);
  if (report["mechanism"].get<std::string>() != model.mechanism->name()) {
    throw InputError(fmt::format("{}: a model of the {}, but {} reports on the {}", options.model,
                                 model.mechanism->name(), options.report,
                                 Excerpt(report["mechanism"].get<std::string>())));
  }
  nlohmann::json before, after;
  if (!options.before.empty()) {
    before = ReadJsonInput(options.before);
    CheckValidateRows(before, options.before);
    after = ReadJsonInput(options.after);
    CheckValidateRows(after, options.after);
  }
  ReportPage page;
  page.report_path = options.report;
  page.model_path = options.model;
  page.report = &report;
  page.model = model.mechanism.get();
  page.input_range = registry.Find(model.mechanism->name()).default_input_range;
  if (!options.before.empty()) {
    page.before = &before;
    page.after = &after;
  }
  WriteOutputs({{options.html, ReportHtml(page)}}, inputs);
  fmt::print("wrote {}\n", options.html);
  return 0;
}

}  // namespace pkmcal::app
