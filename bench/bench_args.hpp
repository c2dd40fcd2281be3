#pragma once
// Command-line numbers for the benchmark programs: a value that is not wholly a number
// in range ("10x", "", "1e999" for an int) is refused with the option's name, not read as
// 0 or as its leading digits (std::atoi) and not left to abort the program (std::stoi's
// exception). Each program's main prints the error with its usage and exits with 2.
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace thermosph::bench {

/// A bad command line: what was wrong, for the program to print before its usage.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// `text` as a finite number, else UsageError naming `option`.
inline double number_argument(const std::string& option, const char* text) {
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno == ERANGE || !std::isfinite(value))
    throw UsageError(option + ": expected a number, got '" + text + "'");
  return value;
}

/// `text` as an integer in [least, most], else UsageError naming `option` and the range.
inline long integer_argument(const std::string& option, const char* text, long least, long most = LONG_MAX) {
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno == ERANGE)
    throw UsageError(option + ": expected an integer, got '" + text + "'");
  if (value < least || value > most)
    throw UsageError(option + ": " + text + " is out of range [" + std::to_string(least) + ", " +
                     (most == LONG_MAX ? std::string("...") : std::to_string(most)) + "]");
  return value;
}

/// The value after option argv[i] (advancing i), else UsageError: "--steps needs a value".
inline const char* option_value(int argc, char** argv, int& i) {
  if (i + 1 >= argc) throw UsageError(std::string(argv[i]) + " needs a value");
  return argv[++i];
}

}  // namespace thermosph::bench
