#pragma once
// The lines of a text in memory, for the readers of line-based files (the measurement CSV,
// the foreign files of `pkmcal import`): one scan, no copies.

#include <cstdint>
#include <string_view>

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
  explicit LineScanner(std::string_view text) : rest_(text) {
    if (rest_.substr(0, 3) == "\xEF\xBB\xBF") rest_.remove_prefix(3);
  }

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

}  // namespace pkmcal
