#pragma once
// Progress of a long run on stderr (plan-poses, bench): one line redrawn in place while the
// run goes on, erased at the end, and only when the stream is a terminal, so that logs, pipes
// and test output stay quiet.

#include <chrono>
#include <cstdio>
#include <string>

namespace pkmcal::app {

class Progress {
 public:
  /// Shows progress on `stream` (stderr by default) if it is a terminal (isatty), or always
  /// with `force` (for tests). `label` starts every line ("plan-poses").
  explicit Progress(std::string label, std::FILE* stream = stderr, bool force = false);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  bool enabled() const { return enabled_; }
  /// "label: what done/total", at most ten redraws a second (the first always drawn).
  void Update(const std::string& what, long done, long total);
  /// Erases the line (if anything was drawn); later updates draw again.
  void Clear();

 private:
  std::string label_;
  std::FILE* stream_;
  bool enabled_ = false, drawn_ = false;
  std::size_t width_ = 0;
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace pkmcal::app
