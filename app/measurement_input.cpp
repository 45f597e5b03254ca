#include "measurement_input.h"

#include <memory>

#include "pkmcal/framework/measurement_csv.h"
#include "progress.h"

namespace pkmcal::app {

MeasurementSet ReadMeasurementsShowingProgress(const std::string& path, int num_actuators,
                                               std::FILE* stream, bool force,
                                               std::uint64_t min_bytes) {
  // The display is made at the first piece, once the file's size is known; a pipe (size 0)
  // or a small file never gets one.
  std::unique_ptr<Progress> progress;
  const auto show = [&](std::uint64_t parsed, std::uint64_t file_bytes) {
    if (file_bytes == 0 || file_bytes < min_bytes) return;
    if (!progress) {
      std::string label = "reading ";
      label.append(path);
      progress = std::make_unique<Progress>(std::move(label), stream, force);
    }
    constexpr std::uint64_t kMiB = std::uint64_t{1} << 20;
    progress->Update("MiB", static_cast<long>(parsed / kMiB),
                     static_cast<long>((file_bytes + kMiB - 1) / kMiB));
  };
  MeasurementSet set = ReadMeasurementCsv(path, num_actuators, show);
  progress.reset();  // erases the line before anything else is printed
  return set;
}

}  // namespace pkmcal::app
