#pragma once
// The contract's inputs file (interface.md section 1): a CSV with only `id` (optional) and
// q1..qN, the configurations to visit. A measurement file is an inputs file too: its pose
// columns (x..qz, m1x..n3z), if present, are ignored.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace pkmcal {

struct InputRow {
  std::string id;          ///< the row's id column, or its 1-based data-row number
  Eigen::VectorXd inputs;  ///< q1..qN (metres or radians)
  int line = 0;            ///< the row's line in its file (1-based)
};

/// Reads an inputs file for a mechanism with `num_actuators` inputs. Throws InputError whose
/// message starts "FILE:LINE:COL: " and names the column for: an unknown, empty or duplicated
/// column name, a missing q column, a wrong number of fields, an empty, non-numeric or
/// non-finite input, an empty id or one that is not valid UTF-8; "FILE: " for no header or no
/// data rows. The same lexical rules as measurement files: '#' comments, blank lines, CRLF
/// line ends, a UTF-8 byte-order mark.
std::vector<InputRow> ReadInputsCsv(const std::string& path, int num_actuators);

/// The same, from text in memory; `source` names it in messages.
std::vector<InputRow> ParseInputsCsv(const std::string& text, const std::string& source,
                                     int num_actuators);

}  // namespace pkmcal
