#include "progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <utility>

namespace pkmcal::app {

Progress::Progress(std::string label, std::FILE* stream, bool force)
    : label_(std::move(label)), stream_(stream) {
  enabled_ = stream_ != nullptr && (force || isatty(fileno(stream_)) == 1);
}

Progress::~Progress() { Clear(); }

void Progress::Update(const std::string& what, long done, long total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const std::string line = fmt::format("{}: {} {}/{}", label_, what, done, total);
  const std::size_t pad = width_ > line.size() ? width_ - line.size() : 0;
  std::fprintf(stream_, "\r%s%s", line.c_str(), std::string(pad, ' ').c_str());
  std::fflush(stream_);
  width_ = line.size();
  drawn_ = true;
}

void Progress::Clear() {
  if (!enabled_ || !drawn_) return;
  std::fprintf(stream_, "\r%s\r", std::string(width_, ' ').c_str());
  std::fflush(stream_);
  drawn_ = false;
  width_ = 0;
}

}  // namespace pkmcal::app
