#pragma once
// Figures through the shipped matplotlib script, shared by every app that draws.
#include <string>

namespace cellfield::apps {

// Quotes `s` for /bin/sh (left bare when it holds only safe characters).
std::string shell_quote(const std::string& s);

// Runs `cellfield_plot.py SUBCOMMAND DIR` with the first of $CELLFIELD_PYTHON,
// python3, /usr/bin/python3 that has matplotlib and numpy. Figures are a
// convenience: a missing script or python is a warning naming `complete` (what
// was written anyway), never an error. $CELLFIELD_PLOT_SCRIPT overrides the script.
// `quiet` drops the script's "wrote FILE" lines (warnings stay).
void run_plot_script(const std::string& subcommand, const std::string& dir, const std::string& complete,
                     bool quiet = false);

}  // namespace cellfield::apps
