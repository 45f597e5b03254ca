#pragma once
// Outputs are written whole or not at all, and never over an input.

#include <string>
#include <vector>

namespace pkmcal {

/// Reads a whole file; throws InputError "FILE: cannot read: REASON".
std::string ReadTextFile(const std::string& path);

/// Writes `content` to a temporary file beside `path`, then renames it over `path`.
/// Throws Error if `path` names one of `inputs` (the same file by identity) or cannot be
/// written; on failure nothing is left behind.
void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::vector<std::string>& inputs = {});

}  // namespace pkmcal
