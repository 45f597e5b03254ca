#pragma once
// What `pkmcal simulate` writes, made in memory: the command writes it to its files, and
// `monte-carlo` reads each draw's measurements back from it, so that a draw is exactly what
// `simulate` would have written.

#include <string>
#include <vector>

#include "command_support.h"
#include "commands.h"
#include "pkmcal/framework/inputs_csv.h"

namespace pkmcal::app {

struct SimulatedFiles {
  std::string out;        ///< the --out measurement file's text
  std::string split_out;  ///< --split-out's text (empty without it)
  std::string truth;      ///< --truth-out's model file text (empty without it)
  int skipped = 0;        ///< unreachable configurations, not written
  int rows = 0;           ///< rows in `out`; 0: nothing reachable (`out` is empty)
};

/// The files of `simulate` with `options` (checked by the caller) on `model` over `range`, at
/// `input_rows` (their ids kept) or, when empty, on options.grid's grid. Nothing on stderr:
/// the caller reports `skipped`.
SimulatedFiles SimulateFiles(const LoadedModel& model, const SimulateOptions& options, double range,
                             const std::vector<InputRow>& input_rows);

}  // namespace pkmcal::app
