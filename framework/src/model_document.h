#pragma once
// Private to the framework: the parsed model file behind ModelNode and ModelFile.

#include <nlohmann/json.hpp>
#include <string>

namespace pkmcal::detail {

struct ModelDocument {
  nlohmann::json root;
  std::string source;  // file name, for messages
  std::string text;    // the text it was parsed from, to locate values for messages
};

/// 1-based line and column of the value at `tokens` in `text`; {0, 0} if it cannot be found.
std::pair<int, int> LocateJsonValue(const std::string& text,
                                    const std::vector<std::string>& tokens);
/// 1-based line and column of a byte offset.
std::pair<int, int> LineAndColumn(const std::string& text, size_t offset);

}  // namespace pkmcal::detail
