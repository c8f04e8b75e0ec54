#pragma once
// The one exception type for user-facing errors. `main` catches it, prints the
// message on one line and exits with the carried code (see docs/errors.md).
#include <stdexcept>
#include <string>

namespace cellfield {

enum class ExitCode : int {
  ok = 0,
  internal = 1,  // a bug: an invariant that should never fail
  usage = 2,     // bad command line or configuration
  input = 3,     // unreadable, malformed or unsuitable input data
  runtime = 4,   // the computation failed (blow-up, cell outgrew its patch)
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& msg, ExitCode code = ExitCode::usage) : std::runtime_error(msg), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

class InputError : public Error {
 public:
  explicit InputError(const std::string& msg) : Error(msg, ExitCode::input) {}
};

class RuntimeFailure : public Error {
 public:
  explicit RuntimeFailure(const std::string& msg) : Error(msg, ExitCode::runtime) {}
};

}  // namespace cellfield
