#include "pkmcal/framework/atomic_file.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pkmcal/framework/error.h"

namespace pkmcal {

std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(FormatLocation(path, 0, 0) + "cannot read: is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(FormatLocation(path, 0, 0) + "cannot read: " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(FormatLocation(path, 0, 0) + "read error");
  return text.str();
}

void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const std::string& input : inputs) {
    if (fs::exists(path, ec) && fs::equivalent(path, input, ec)) {
      throw Error(fmt::format("{}: refusing to write the output over an input file", path));
    }
  }
  const fs::path target(path);
  const fs::path temporary =
      target.parent_path() / fmt::format(".{}.tmp.{}", target.filename().string(), getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw Error(fmt::format("{}: cannot write: {}", path, std::strerror(errno)));
    }
    out << content;
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, ec);
      throw Error(fmt::format("{}: write failed", path));
    }
  }
  fs::rename(temporary, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw Error(fmt::format("{}: cannot write: {}", path, ec.message()));
  }
}

}  // namespace pkmcal
