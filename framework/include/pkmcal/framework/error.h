#pragma once
// Typed errors of pkmcal. Every message is one line that says what is wrong and where
// (file, line, column, limb, parameter), so the command line can print it as it is.

#include <stdexcept>
#include <string>

namespace pkmcal {

/// Base of every error pkmcal reports to a user: exit status 1 on the command line.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad content in an input file. The message starts with "FILE:LINE:COLUMN: " when the
/// fault has a position, or "FILE: " when it concerns the file as a whole.
class InputError : public Error {
 public:
  using Error::Error;
};

/// A value that is well-formed but impossible for the mechanism (a negative length, an
/// unreachable pose, ...). The message names the parameter or limb.
class InvalidValueError : public Error {
 public:
  using Error::Error;
};

/// Wrong use of the command line or the API (unknown mechanism, unknown option): exit 2.
class UsageError : public Error {
 public:
  using Error::Error;
};

/// "FILE:LINE:COLUMN: " (line and column 1-based); line or column 0 leaves that part out.
std::string FormatLocation(const std::string& file, int line, int column);

}  // namespace pkmcal
