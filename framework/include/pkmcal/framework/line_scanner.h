#pragma once
// The lines of a text in memory, for the readers of line-based files (the measurement CSV,
// the foreign files of `pkmcal import`): one scan, no copies.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace pkmcal {

/// One line of a text: its bytes without the line end, and its 1-based number.
struct TextLine {
  std::string_view text;
  std::int64_t number = 0;
};

/// Walks the lines of `text`: a UTF-8 byte-order mark at the start is skipped, a line ends at
/// '\n', and a '\r' that ends a line is dropped (so "\r\n" ends one too). The text after the
/// last '\n' is a last line if it is not empty. Line numbers are 64-bit: they count any text.
class LineScanner {
 public:
  explicit LineScanner(std::string_view text) : LineScanner(text, 0, true) {}

  /// A piece of a longer text that ends at a line end (TextFilePieces): its lines are
  /// numbered on from `lines_before`, and the byte-order mark is skipped only if `at_start`.
  LineScanner(std::string_view text, std::int64_t lines_before, bool at_start)
      : rest_(text), number_(lines_before) {
    if (at_start && rest_.substr(0, 3) == "\xEF\xBB\xBF") rest_.remove_prefix(3);
  }

  /// The number of the line Next gave last (`lines_before` before the first).
  std::int64_t number() const { return number_; }

  /// The next line, or false past the last one.
  bool Next(TextLine* line) {
    if (rest_.empty()) return false;
    const size_t newline = rest_.find('\n');
    std::string_view text = rest_.substr(0, newline);
    rest_.remove_prefix(newline == std::string_view::npos ? rest_.size() : newline + 1);
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    line->text = text;
    line->number = ++number_;
    return true;
  }

 private:
  std::string_view rest_;
  std::int64_t number_ = 0;
};

/// A blank inside a line: a space or a tab.
inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

/// `s` without the blanks around it; `leading` (optional) receives how many led.
inline std::string_view TrimBlanks(std::string_view s, std::size_t* leading = nullptr) {
  std::size_t begin = 0, end = s.size();
  while (begin < end && IsBlank(s[begin])) ++begin;
  while (end > begin && IsBlank(s[end - 1])) --end;
  if (leading) *leading = begin;
  return s.substr(begin, end - begin);
}

/// One comma-separated field of a line, without the blanks around it.
struct CsvField {
  std::string_view text;
  std::int64_t column = 0;  ///< 1-based byte column of its first character
};

/// The comma-separated fields of `line` into `fields` (cleared first; its capacity is kept, so
/// a reader that passes the same vector for every row allocates once). No quoting: the
/// contract's CSV has none.
inline void SplitCsvFields(std::string_view line, std::vector<CsvField>* fields) {
  fields->clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::size_t begin = start, end = comma == std::string_view::npos ? line.size() : comma;
    while (begin < end && IsBlank(line[begin])) ++begin;
    while (end > begin && IsBlank(line[end - 1])) --end;
    fields->push_back({line.substr(begin, end - begin), static_cast<std::int64_t>(begin) + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

}  // namespace pkmcal
