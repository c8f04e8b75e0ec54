#pragma once
// Runs the cellfield executable with arguments and collects its exit code and
// combined stdout/stderr (end-to-end tests).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace cellfield::test {

struct CliResult {
  int code;
  std::string output;
};

// A shell command line, stdout and stderr together.
inline CliResult run_command(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (p && std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = p ? pclose(p) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

inline CliResult run_cli(const std::string& args) { return run_command(std::string(CELLFIELD_EXE) + " " + args); }

}  // namespace cellfield::test
