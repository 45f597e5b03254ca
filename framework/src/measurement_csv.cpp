#include "pkmcal/framework/measurement_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <new>
#include <optional>
#include <string_view>

#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/decimal_number.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/line_scanner.h"
#include "pkmcal/framework/rotation.h"

namespace pkmcal {
namespace {

constexpr const char* kPoseColumns[] = {"x", "y", "z", "qw", "qx", "qy", "qz"};
constexpr const char* kPointColumns[] = {"m1x", "m1y", "m1z", "m2x", "m2y", "m2z",
                                         "m3x", "m3y", "m3z", "n1x", "n1y", "n1z",
                                         "n2x", "n2y", "n2z", "n3x", "n3y", "n3z"};

bool IsContent(std::string_view line) {
  const std::string_view trimmed = TrimBlanks(line);
  return !trimmed.empty() && trimmed.front() != '#';
}

// An upper bound of the data rows of `text` whose header has `fields` fields: the lines it
// has, and what it can hold (each of a row's fields holds a value and ends in a comma or the
// line end). The line ends are counted in blocks of 240 bytes into a byte-wide count, a loop
// the compiler turns into 16-byte compares: ~0.2 instructions a byte, for any line length.
size_t MostRows(std::string_view text, size_t fields) {
  size_t newlines = 0;
  for (size_t start = 0; start < text.size(); start += 240) {
    const std::string_view block = text.substr(start, 240);
    unsigned char in_block = 0;  // at most 240
    for (const char c : block) in_block += c == '\n';
    newlines += in_block;
  }
  return std::min(newlines + 1, text.size() / (2 * fields));
}

// The header is resolved once: which field holds the id and each value the rows need (the
// inputs q1..qN, then the pose's seven or the points' eighteen coordinates, in the order of
// kPoseColumns / kPointColumns), so a row is read by index with no name looked up.
class Parser {
 public:
  Parser(const std::string& source, int num_actuators)
      : source_(source), num_actuators_(num_actuators) {
    set_.source = source;
  }

  [[noreturn]] void Fail(std::int64_t line, std::int64_t column, const std::string& what) const {
    throw InputError(FormatLocation(source_, line, column) + what);
  }

  // Reads the lines of `piece`, a whole text or a piece of one that ends at a line end
  // (TextFilePieces), numbered on from the pieces before it. `total_bytes` is the size of
  // the whole text if known (0 if not), to reserve the rows once the header is read.
  //
  // Lines are taken as LineScanner takes them (a line ends at '\n', a '\r' before it is
  // dropped). A data line is first read in one pass by ScanRow, which finds its end as it
  // goes; a line it declines (a comment, a blank, a row with anything unusual) is cut at its
  // line end and read by the general path, with every check and message.
  void Feed(std::string_view piece, std::uint64_t total_bytes) {
    const char* p = piece.data();
    const char* const end = p + piece.size();
    if (lines_before_ == 0 && !fed_ && piece.substr(0, 3) == "\xEF\xBB\xBF") p += 3;
    fed_ = true;
    std::int64_t number = lines_before_;
    while (p != end) {
      ++number;
      std::string_view line;
      if (have_header_) {
        if (const char* const next = ScanRow(p, end, &line)) {
          p = next;
          Measurement& m = set_.rows.emplace_back();
          BuildRow(line, number, set_.rows.size(), set_.form, &m);
          continue;
        }
      }
      const char* const newline =
          static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
      line = std::string_view(p, static_cast<size_t>((newline ? newline : end) - p));
      p = newline ? newline + 1 : end;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (!IsContent(line)) continue;
      if (!have_header_) {
        ReadHeader(line, number, &set_.form);
        have_header_ = true;
        Reserve(piece, total_bytes);
        continue;
      }
      SplitRow(line, number);
      Measurement& m = set_.rows.emplace_back();
      BuildRow(line, number, set_.rows.size(), set_.form, &m);
    }
    lines_before_ = number;
  }

  MeasurementSet Finish() {
    if (!have_header_) Fail(0, 0, "no header line (the file is empty or only comments)");
    if (set_.rows.empty()) Fail(0, 0, "no data rows after the header");
    return std::move(set_);
  }

 private:
  // The rows are counted (in the whole text) or estimated (from the piece, scaled to the
  // file's size, with a quarter to spare) first, so that they are stored once, without
  // regrowing the vector; an estimate that falls short lets it grow. A reservation the
  // machine refuses (a large file of junk lines) is no error: the rows then grow as they are
  // read, and the first bad line is refused as usual. Reserved and untouched memory is not
  // resident.
  void Reserve(std::string_view piece, std::uint64_t total_bytes) {
    size_t rows = MostRows(piece, header_.size());
    if (total_bytes > piece.size() && !piece.empty()) {
      const double scale = static_cast<double>(total_bytes) / static_cast<double>(piece.size());
      const size_t bound = static_cast<size_t>(total_bytes / (2 * header_.size())) + 1;
      rows = std::min(bound, static_cast<size_t>(1.25 * scale * static_cast<double>(rows)) + 16);
    }
    try {
      set_.rows.reserve(rows);
    } catch (const std::bad_alloc&) {
    }
  }

  void ReadHeader(std::string_view line, std::int64_t line_number, MeasurementForm* form) {
    SplitCsvFields(line, &header_);
    std::map<std::string, int> known;  // column name -> role index
    known["id"] = 0;
    for (int i = 1; i <= num_actuators_; ++i) known[fmt::format("q{}", i)] = 0;
    for (const char* name : kPoseColumns) known[name] = 0;
    for (const char* name : kPointColumns) known[name] = 0;

    std::map<std::string, int> seen;
    bool any_pose = false, any_points = false;
    for (size_t i = 0; i < header_.size(); ++i) {
      const std::string name(header_[i].text);
      if (name.empty()) Fail(line_number, header_[i].column, "empty column name in the header");
      if (!known.count(name)) {
        Fail(line_number, header_[i].column,
             fmt::format("unknown column '{}' (expected id, q1..q{}, and x,y,z,qw,qx,qy,qz or "
                         "m1x..n3z){}",
                         Excerpt(name), num_actuators_, MissingSuffix(name)));
      }
      if (seen.count(name)) {
        Fail(line_number, header_[i].column,
             fmt::format("duplicated column '{}' (first at field {})", Excerpt(name),
                         seen[name] + 1));
      }
      seen[name] = static_cast<int>(i);
      for (const char* p : kPoseColumns) any_pose |= name == p;
      for (const char* p : kPointColumns) any_points |= name == p;
    }
    if (any_pose && any_points) {
      Fail(line_number, 1, "both pose-form (x..qz) and points-form (m1x..n3z) columns");
    }
    if (!any_pose && !any_points) {
      Fail(line_number, 1, "no pose columns: need x,y,z,qw,qx,qy,qz or m1x..n3z");
    }
    *form = any_pose ? MeasurementForm::kPose : MeasurementForm::kPoints;
    auto require = [&](const std::string& name) {
      if (!seen.count(name)) Fail(line_number, 1, fmt::format("missing column '{}'", name));
      names_.push_back(name);
      field_of_.push_back(static_cast<size_t>(seen[name]));
    };
    for (int i = 1; i <= num_actuators_; ++i) require(fmt::format("q{}", i));
    if (*form == MeasurementForm::kPose) {
      for (const char* name : kPoseColumns) require(name);
    } else {
      for (const char* name : kPointColumns) require(name);
    }
    if (seen.count("id")) id_field_ = static_cast<size_t>(seen["id"]);
    values_.resize(field_of_.size());
    // What each field holds, for ScanRow: a value's index, or kIdSlot.
    slot_of_.assign(header_.size(), kNoSlot);
    for (size_t k = 0; k < field_of_.size(); ++k) slot_of_[field_of_[k]] = static_cast<int>(k);
    if (id_field_) slot_of_[*id_field_] = kIdSlot;
    scan_ = std::none_of(slot_of_.begin(), slot_of_.end(), [](int s) { return s == kNoSlot; });
  }

  // For an unknown column, names the required columns the header lacks, to help with typos.
  std::string MissingSuffix(const std::string&) const {
    std::vector<std::string> names;
    for (const CsvField& f : header_) names.emplace_back(f.text);
    auto has = [&](const std::string& n) {
      for (const auto& name : names)
        if (name == n) return true;
      return false;
    };
    std::string missing;
    for (int i = 1; i <= num_actuators_; ++i) {
      const std::string q = fmt::format("q{}", i);
      if (!has(q)) missing += (missing.empty() ? "" : ", ") + q;
    }
    return missing.empty() ? "" : fmt::format("; missing column '{}'", missing);
  }

  // The value `k` (an index into names_ and field_of_) of the row split into fields_.
  double Number(size_t k, std::int64_t line_number) const {
    const CsvField& f = fields_[field_of_[k]];
    double value = 0.0;
    // A plain decimal is read by the fast path, which gives from_chars's double or declines
    // (and is never out of range or non-finite); the rest, errors included, as before.
    if (ParsePlainDecimal(f.text, &value)) return value;
    const std::string& name = names_[k];
    if (f.text.empty()) Fail(line_number, f.column, fmt::format("column '{}': empty value", name));
    std::string_view digits = f.text;
    // One sign at most: from_chars takes a '-' but no '+', so a '+' is dropped first, and
    // a second sign after it ("+-0.1") is refused rather than read as -0.1.
    if (digits.front() == '+') digits.remove_prefix(1);
    const bool second_sign = !digits.empty() && (digits.front() == '+' || digits.front() == '-') &&
                             f.text.front() == '+';
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (second_sign || ec != std::errc() || end != digits.data() + digits.size()) {
      if (ec == std::errc::result_out_of_range) {
        Fail(line_number, f.column,
             fmt::format("column '{}': value '{}' is out of range", name, Excerpt(f.text)));
      }
      Fail(line_number, f.column,
           fmt::format("column '{}': '{}' is not a number", name, Excerpt(f.text)));
    }
    if (!std::isfinite(value)) {
      Fail(line_number, f.column,
           fmt::format("column '{}': non-finite value '{}'", name, Excerpt(f.text)));
    }
    return value;
  }

  // The column of the value `k` in `line` (for a message: the line is split again, as
  // ScanRow does not keep the columns).
  std::int64_t ColumnOf(std::string_view line, size_t k) {
    SplitCsvFields(line, &fields_);
    return fields_[field_of_[k]].column;
  }

  // The fast path of a row: one pass over the line that starts at `start` (in a text that ends
  // at `end`), which converts each value as it goes (ParsePlainDecimalPrefix) and checks
  // what follows it (blanks, then a comma or, after the last field, the line end), into
  // values_ and id_. Returns the start of the next line, with the line (as LineScanner cuts
  // it) in `*line`; or nullptr. Only a row every check of SplitRow passes can pass here,
  // with the same values (each field's text is the number the prefix read, without the
  // blanks around it); anything else -- a line that starts with a blank or '#', a field the
  // fast number path declines, a wrong field count, an empty id, an id with bytes outside
  // printable ASCII -- returns nullptr, and the line is read again by the general path,
  // which gives the values or the message.
  // (Flattened: the number path is inlined into the loop over the fields.)
  [[gnu::flatten]] const char* ScanRow(const char* const start, const char* const end,
                                       std::string_view* line) {
    if (!scan_ || start == end || IsBlank(*start) || *start == '#' || *start == '\n' ||
        *start == '\r') {
      return nullptr;
    }
    const char* p = start;
    const size_t fields = slot_of_.size();
    for (size_t i = 0;; ++i) {
      while (p != end && IsBlank(*p)) ++p;
      const int slot = slot_of_[i];
      if (slot >= 0) {
        p = ParsePlainDecimalPrefix(p, end, &values_[static_cast<size_t>(slot)]);
        if (p == nullptr) return nullptr;
        while (p != end && IsBlank(*p)) ++p;
      } else {
        const char* const begin = p;
        while (p != end && *p != ',' && *p != '\n') ++p;
        // A '\r' that ends the line is not the id's (p then stays on it, for the line end).
        if (p != begin && p[-1] == '\r' && (p == end || *p == '\n')) --p;
        const char* last = p;
        while (last != begin && IsBlank(last[-1])) --last;
        if (last == begin) return nullptr;
        for (const char* c = begin; c != last; ++c) {
          if (static_cast<unsigned char>(*c) < 0x20 || static_cast<unsigned char>(*c) >= 0x7F) {
            return nullptr;  // (valid UTF-8 or not: the general path decides)
          }
        }
        id_ = std::string_view(begin, static_cast<size_t>(last - begin));
      }
      if (i + 1 == fields) break;
      if (p == end || *p != ',') return nullptr;
      ++p;
    }
    // The line end: the end of the text, '\n', or a '\r' before either.
    const char* const line_end = p;
    if (p != end && *p == '\r') ++p;
    if (p != end) {
      if (*p != '\n') return nullptr;
      ++p;
    }
    *line = std::string_view(start, static_cast<size_t>(line_end - start));
    return p;
  }

  // The row split into fields_ and read field by field, with every check and message:
  // into values_ and id_.
  void SplitRow(std::string_view line, std::int64_t line_number) {
    SplitCsvFields(line, &fields_);
    if (fields_.size() != header_.size()) {
      const std::int64_t column = fields_.size() > header_.size()
                                      ? fields_[header_.size()].column
                                      : static_cast<std::int64_t>(line.size()) + 1;
      Fail(line_number, column,
           fmt::format("expected {} fields as in the header, found {}", header_.size(),
                       fields_.size()));
    }
    if (id_field_) {
      const CsvField& f = fields_[*id_field_];
      if (f.text.empty()) Fail(line_number, f.column, "column 'id': empty value");
      size_t bad = 0;
      if (!IsValidUtf8(f.text, &bad)) {
        Fail(line_number, f.column + static_cast<std::int64_t>(bad),
             fmt::format("column 'id': '{}' is not valid UTF-8 (byte 0x{:02X})", Excerpt(f.text),
                         static_cast<unsigned char>(f.text[bad])));
      }
      id_ = f.text;
    }
    for (size_t k = 0; k < values_.size(); ++k) values_[k] = Number(k, line_number);
  }

  Eigen::Vector3d Point(size_t k) const { return {values_[k], values_[k + 1], values_[k + 2]}; }

  Pose Frame(const ReflectorTriangle& triangle, size_t first, const char* which,
             std::string_view line, std::int64_t line_number) {
    std::string why;
    const std::optional<Pose> frame = FrameFromReflectors(triangle, &why);
    if (!frame) {
      Fail(line_number, ColumnOf(line, first),
           fmt::format("degenerate {} reflector triangle: {}", which, why));
    }
    return *frame;
  }

  // The row `m` from values_ and id_ (read from `line` by ScanRow or SplitRow).
  void BuildRow(std::string_view line, std::int64_t line_number, size_t data_row,
                MeasurementForm form, Measurement* m) {
    // A file holds at most kMaxInputBytes < 2^31 bytes, so its line numbers fit an int.
    static_assert(kMaxInputBytes < static_cast<std::uint64_t>(INT32_MAX));
    m->line = static_cast<int>(line_number);
    if (id_field_) {
      m->id.assign(id_);
    } else {
      m->id = std::to_string(data_row);
    }
    const size_t n = static_cast<size_t>(num_actuators_);
    m->inputs = Eigen::Map<const Eigen::VectorXd>(values_.data(), num_actuators_);
    if (form == MeasurementForm::kPose) {
      m->pose.position = Point(n);
      const Eigen::Vector4d q(values_[n + 3], values_[n + 4], values_[n + 5], values_[n + 6]);
      const double norm = q.norm();
      if (!(std::abs(norm - 1.0) <= 1e-3)) {
        Fail(line_number, ColumnOf(line, n + 3),
             fmt::format("bad quaternion: norm {:.6g} is off 1 by more than 1e-3", norm));
      }
      m->pose.rotation = RotationFromQuaternion(q);
    } else {
      ReflectorPoints points;
      points.platform = {Point(n), Point(n + 3), Point(n + 6)};
      points.base = {Point(n + 9), Point(n + 12), Point(n + 15)};
      const Pose tool = Frame(points.platform, n, "platform (M1..M3)", line, line_number);
      const Pose base = Frame(points.base, n + 9, "base (N1..N3)", line, line_number);
      m->pose = RelativePose(base, tool);
      // Finite coordinates near the largest double can still overflow in Eqs. (22)-(23).
      if (!m->pose.position.allFinite() || !m->pose.rotation.allFinite()) {
        Fail(line_number, ColumnOf(line, n),
             "reflector coordinates too large: the pose they give is not finite");
      }
      m->points = points;
    }
  }

  std::string source_;
  int num_actuators_;
  MeasurementSet set_;
  bool have_header_ = false, fed_ = false;
  std::int64_t lines_before_ = 0;  // lines of the pieces fed so far
  std::vector<CsvField> header_;
  std::optional<size_t> id_field_;  // the id's field, if the header has one
  std::vector<std::string> names_;  // each value's column: q1..qN, then the pose's or points'
  std::vector<size_t> field_of_;    // each value's field
  std::vector<CsvField> fields_;    // the row being read, split
  std::vector<double> values_;      // its values, in the order of names_
  std::string_view id_;             // its id (into the text)
  static constexpr int kIdSlot = -1, kNoSlot = -2;
  std::vector<int> slot_of_;  // each field's value index, or kIdSlot
  bool scan_ = false;         // whether ScanRow may read the rows (every field has a role)
};

}  // namespace

MeasurementSet ParseMeasurementCsv(const std::string& text, const std::string& source,
                                   int num_actuators) {
  Parser parser(source, num_actuators);
  parser.Feed(text, text.size());
  return parser.Finish();
}

MeasurementSet ReadMeasurementCsv(const std::string& path, int num_actuators) {
  return ReadMeasurementCsv(path, num_actuators, ReadProgress{});
}

MeasurementSet ReadMeasurementCsv(const std::string& path, int num_actuators,
                                  const ReadProgress& progress) {
  // In pieces of 1 MiB: the reader holds one piece and the rows, not the whole text.
  Parser parser(path, num_actuators);
  TextFilePieces file(path);
  std::string_view piece;
  std::uint64_t parsed = 0;
  while (file.Next(&piece)) {
    parser.Feed(piece, file.size());
    parsed += piece.size();
    if (progress) progress(parsed, file.size());
  }
  return parser.Finish();
}

std::string FormatMeasurementCsv(const MeasurementSet& set,
                                 const std::vector<std::string>& comments) {
  std::string out;
  for (const std::string& c : comments) out += "# " + c + "\n";
  const int n = set.rows.empty() ? 0 : static_cast<int>(set.rows.front().inputs.size());
  // An id is any text without commas, so it may start with '#'; a line that does is a
  // comment, so then the id column goes second. Not last: an id may also end in '\r', which
  // in the last column would read back as a CRLF line end and be lost.
  const bool id_second = std::any_of(set.rows.begin(), set.rows.end(), [](const Measurement& m) {
    return !TrimBlanks(m.id).empty() && TrimBlanks(m.id).front() == '#';
  });
  std::string line;
  auto end_line = [&](const std::string& id) {
    if (id_second) {
      // line is ",first,rest...": the first value column, then the id, then the rest.
      const size_t second = line.find(',', 1);
      out += line.substr(1, second - 1) + "," + id;
      if (second != std::string::npos) out += line.substr(second);
    } else {
      out += id + line;
    }
    out += "\n";
    line.clear();
  };
  for (int i = 1; i <= n; ++i) line += fmt::format(",q{}", i);
  if (set.form == MeasurementForm::kPose) {
    for (const char* c : kPoseColumns) line += fmt::format(",{}", c);
  } else {
    for (const char* c : kPointColumns) line += fmt::format(",{}", c);
  }
  end_line("id");
  auto put = [&line](const Eigen::Vector3d& v) {
    line += fmt::format(",{},{},{}", v.x(), v.y(), v.z());
  };
  for (const Measurement& m : set.rows) {
    for (int i = 0; i < m.inputs.size(); ++i) line += fmt::format(",{}", m.inputs[i]);
    if (set.form == MeasurementForm::kPose) {
      put(m.pose.position);
      const Eigen::Vector4d q = QuaternionFromRotation(m.pose.rotation);
      line += fmt::format(",{},{},{},{}", q[0], q[1], q[2], q[3]);
    } else {
      if (!m.points) throw Error("points form requested for a row without reflector points");
      put(m.points->platform.first);
      put(m.points->platform.second);
      put(m.points->platform.third);
      put(m.points->base.first);
      put(m.points->base.second);
      put(m.points->base.third);
    }
    end_line(m.id);
  }
  return out;
}

}  // namespace pkmcal
