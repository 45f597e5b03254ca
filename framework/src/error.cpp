#include "pkmcal/framework/error.h"

#include <fmt/format.h>

namespace pkmcal {

std::string FormatLocation(const std::string& file, int line, int column) {
  if (line <= 0) return fmt::format("{}: ", file);
  if (column <= 0) return fmt::format("{}:{}: ", file, line);
  return fmt::format("{}:{}:{}: ", file, line, column);
}

}  // namespace pkmcal
