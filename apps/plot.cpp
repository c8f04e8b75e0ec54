#include "plot.hpp"

#include <fmt/format.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <vector>

#ifndef CELLFIELD_SCRIPTS_DIR
#define CELLFIELD_SCRIPTS_DIR ""
#endif

namespace cellfield::apps {

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                        "._-+=/:,") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void run_plot_script(const std::string& subcommand, const std::string& dir, const std::string& complete, bool quiet) {
  const char* env = std::getenv("CELLFIELD_PLOT_SCRIPT");
  const std::string script = env && *env ? env : std::string(CELLFIELD_SCRIPTS_DIR) + "/cellfield_plot.py";
  if (!std::filesystem::exists(script)) {
    std::cerr << fmt::format("cellfield: warning: plotting script '{}' not found; no figures, {}\n", script, complete);
    return;
  }
  // The first python3 on PATH may lack matplotlib (virtualenvs, pyenv); the
  // Debian interpreter is the fallback. Probe quietly, then run loudly.
  std::vector<std::string> pythons;
  if (const char* py = std::getenv("CELLFIELD_PYTHON"); py && *py) pythons.emplace_back(py);
  pythons.emplace_back("python3");
  pythons.emplace_back("/usr/bin/python3");
  for (const std::string& py : pythons) {
    const std::string probe = fmt::format("{} -c 'import matplotlib, numpy' >/dev/null 2>&1", shell_quote(py));
    const int ps = std::system(probe.c_str());
    if (ps == -1 || !WIFEXITED(ps) || WEXITSTATUS(ps) != 0) continue;
    const std::string cmd = fmt::format("{} {} {} {}{}", shell_quote(py), shell_quote(script), subcommand,
                                        shell_quote(dir), quiet ? " >/dev/null" : "");
    const int status = std::system(cmd.c_str());
    if (status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    std::cerr << fmt::format("cellfield: warning: `{}` failed; {}\n", cmd, complete);
    return;
  }
  std::cerr << fmt::format(
      "cellfield: warning: no python3 with matplotlib and numpy found (set CELLFIELD_PYTHON); figures not made, {}\n",
      complete);
}

}  // namespace cellfield::apps
