#pragma once
// The project's one configuration-error type. Library code throws it with the
// key, the offending value, the accepted range and the unit; the scene parser adds
// the file and line where the key was written; the program prints it and exits 2.
#include <sstream>
#include <stdexcept>
#include <string>

namespace thermosph {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, std::string value, std::string expected, std::string file = {}, int line = 0)
      : std::runtime_error(compose(file, line, key, value, expected)),
        key_(std::move(key)),
        value_(std::move(value)),
        expected_(std::move(expected)),
        file_(std::move(file)),
        line_(line) {}
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& expected() const { return expected_; }
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  /// Same error, located at file:line.
  ConfigError located(const std::string& file, int line) const {
    return ConfigError(key_, value_, expected_, file, line);
  }

 private:
  static std::string compose(const std::string& file, const int line, const std::string& key, const std::string& value,
                             const std::string& expected) {
    std::ostringstream msg;
    msg << (file.empty() ? std::string("scene") : file);
    if (line > 0) msg << ':' << line;
    msg << ": key '" << key << '\'';
    if (!value.empty()) msg << " = " << value;
    msg << ": " << expected;
    return msg.str();
  }
  std::string key_, value_, expected_, file_;
  int line_ = 0;
};

/// A numerical solver gave up (CVODE: too many steps, repeated error-test or
/// convergence failures): the program exits 4, distinct from an instability (3).
class SolverError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run that went unstable: carries the step, time and particle for the report.
class InstabilityError : public std::runtime_error {
 public:
  InstabilityError(const std::string& what, long step, double time, int particle_id)
      : std::runtime_error(what), step(step), time(time), particle_id(particle_id) {}
  long step;
  double time;
  int particle_id;
};

}  // namespace thermosph
