#include "pkmcal/framework/inputs_csv.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string_view>

#include "pkmcal/framework/atomic_file.h"
#include "pkmcal/framework/error.h"
#include "pkmcal/framework/line_scanner.h"

namespace pkmcal {
namespace {

// Columns of a measurement file that an inputs file may carry and that are ignored.
constexpr const char* kIgnoredColumns[] = {
    "x",   "y",   "z",   "qw",  "qx",  "qy",  "qz",  "m1x", "m1y", "m1z", "m2x", "m2y", "m2z",
    "m3x", "m3y", "m3z", "n1x", "n1y", "n1z", "n2x", "n2y", "n2z", "n3x", "n3y", "n3z"};

class InputsParser {
 public:
  InputsParser(const std::string& source, int num_actuators)
      : source_(source), num_actuators_(num_actuators) {}

  std::vector<InputRow> Parse(const std::string& text) {
    std::vector<InputRow> rows;
    bool have_header = false;
    LineScanner lines(text);
    for (TextLine line; lines.Next(&line);) {
      const std::string_view trimmed = TrimBlanks(line.text);
      if (trimmed.empty() || trimmed.front() == '#') continue;
      if (!have_header) {
        ReadHeader(line.text, line.number);
        have_header = true;
      } else {
        rows.push_back(ReadRow(line.text, line.number, static_cast<int>(rows.size()) + 1));
      }
    }
    if (!have_header) Fail(0, 0, "no header line (the file is empty or only comments)");
    if (rows.empty()) Fail(0, 0, "no data rows after the header");
    return rows;
  }

 private:
  [[noreturn]] void Fail(std::int64_t line, std::int64_t column, const std::string& what) const {
    throw InputError(FormatLocation(source_, line, column) + what);
  }

  void ReadHeader(std::string_view line, std::int64_t line_number) {
    SplitCsvFields(line, &header_);
    std::set<std::string> known = {"id"};
    for (int i = 1; i <= num_actuators_; ++i) known.insert(fmt::format("q{}", i));
    for (const char* name : kIgnoredColumns) known.insert(name);
    std::map<std::string, size_t> seen;
    for (size_t i = 0; i < header_.size(); ++i) {
      const std::string name(header_[i].text);
      if (name.empty()) Fail(line_number, header_[i].column, "empty column name in the header");
      if (!known.count(name)) {
        Fail(line_number, header_[i].column,
             fmt::format("unknown column '{}' (an inputs file has id and q1..q{})", Excerpt(name),
                         num_actuators_));
      }
      if (seen.count(name)) {
        Fail(line_number, header_[i].column,
             fmt::format("duplicated column '{}' (first at field {})", Excerpt(name),
                         seen[name] + 1));
      }
      seen[name] = i;
    }
    for (int i = 1; i <= num_actuators_; ++i) {
      const std::string q = fmt::format("q{}", i);
      if (!seen.count(q)) Fail(line_number, 1, fmt::format("missing column '{}'", q));
      input_fields_.push_back(seen[q]);
    }
    if (seen.count("id")) id_field_ = static_cast<std::int64_t>(seen["id"]);
  }

  double Number(const CsvField& f, int input, std::int64_t line_number) const {
    const std::string name = fmt::format("q{}", input);
    if (f.text.empty()) Fail(line_number, f.column, fmt::format("column '{}': empty value", name));
    std::string_view digits = f.text;
    // One sign at most: from_chars takes a '-' but no '+'.
    if (digits.front() == '+') digits.remove_prefix(1);
    const bool second_sign = f.text.front() == '+' && !digits.empty() &&
                             (digits.front() == '+' || digits.front() == '-');
    double value = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc::result_out_of_range) {
      Fail(line_number, f.column,
           fmt::format("column '{}': value '{}' is out of range", name, Excerpt(f.text)));
    }
    if (second_sign || digits.empty() || ec != std::errc() ||
        end != digits.data() + digits.size()) {
      Fail(line_number, f.column,
           fmt::format("column '{}': '{}' is not a number", name, Excerpt(f.text)));
    }
    if (!std::isfinite(value)) {
      Fail(line_number, f.column,
           fmt::format("column '{}': non-finite value '{}'", name, Excerpt(f.text)));
    }
    return value;
  }

  InputRow ReadRow(std::string_view line, std::int64_t line_number, int data_row) {
    SplitCsvFields(line, &fields_);
    const std::vector<CsvField>& fields = fields_;
    if (fields.size() != header_.size()) {
      const std::int64_t column = fields.size() > header_.size()
                                      ? fields[header_.size()].column
                                      : static_cast<std::int64_t>(line.size()) + 1;
      Fail(line_number, column,
           fmt::format("expected {} fields as in the header, found {}", header_.size(),
                       fields.size()));
    }
    InputRow row;
    static_assert(kMaxInputBytes < static_cast<std::uint64_t>(INT32_MAX));
    row.line = static_cast<int>(line_number);
    if (id_field_ >= 0) {
      const CsvField& f = fields[static_cast<size_t>(id_field_)];
      if (f.text.empty()) Fail(line_number, f.column, "column 'id': empty value");
      size_t bad = 0;
      if (!IsValidUtf8(f.text, &bad)) {
        Fail(line_number, f.column + static_cast<std::int64_t>(bad),
             fmt::format("column 'id': '{}' is not valid UTF-8 (byte 0x{:02X})", Excerpt(f.text),
                         static_cast<unsigned char>(f.text[bad])));
      }
      row.id = std::string(f.text);
    } else {
      row.id = std::to_string(data_row);
    }
    row.inputs.resize(num_actuators_);
    for (int i = 0; i < num_actuators_; ++i) {
      row.inputs[i] = Number(fields[input_fields_[static_cast<size_t>(i)]], i + 1, line_number);
    }
    return row;
  }

  std::string source_;
  int num_actuators_;
  std::vector<CsvField> header_;
  std::vector<CsvField> fields_;      // the row being read, split (its capacity reused)
  std::vector<size_t> input_fields_;  // field index of q1..qN
  std::int64_t id_field_ = -1;
};

}  // namespace

std::vector<InputRow> ParseInputsCsv(const std::string& text, const std::string& source,
                                     int num_actuators) {
  return InputsParser(source, num_actuators).Parse(text);
}

std::vector<InputRow> ReadInputsCsv(const std::string& path, int num_actuators) {
  return ParseInputsCsv(ReadTextFile(path), path, num_actuators);
}

}  // namespace pkmcal
