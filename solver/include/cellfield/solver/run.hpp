#pragma once
// Running a simulation to its end: trajectory output, checkpoints, resume,
// progress reporting.
#include <array>
#include <string>

#include "cellfield/io/params.hpp"

namespace cellfield::solver {

struct RunOptions {
  std::string out_dir;          // trajectory.h5, checkpoint.h5, config.toml
  bool resume = false;          // continue from out_dir/checkpoint.h5
  bool progress = true;         // progress lines on stderr
  long stop_after_steps = -1;   // stop early (tests): checkpoint then return
  bool force = false;           // replace an existing trajectory (otherwise refused)
  double max_memory_bytes = 0;  // refuse runs estimated above this (0 = the available memory)
  std::array<int, 2> blocks{0, 0};  // split of the box between processes, px x py (0 = chosen)
};

struct RunSummary {
  long steps = 0;
  double time = 0.0;
  int frames = 0;
  double wall_seconds = 0.0;
  std::string trajectory;
  // A SIGINT or SIGTERM stopped the run (its number, 0 otherwise): at the end
  // of the output interval it arrived in, with the checkpoint written and the
  // trajectory closed (docs/errors.md). A second signal ends the process at once.
  int signal = 0;
};

RunSummary run_simulation(const io::Params& params, const RunOptions& opts);

}  // namespace cellfield::solver
