#pragma once
// Sweep files (docs/sweeps.md): a base config, overrides common to every run
// and [[axis]] tables of values; expanded into one run per combination, each
// resolved and validated before anything runs. `cellfield sweep` runs them.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "cellfield/io/params.hpp"

namespace cellfield::io {

struct SweepAxis {
  std::string key;
  std::vector<ParamValue> values;
};

// The sweep file, parsed and checked.
struct SweepSpec {
  std::filesystem::path file;
  std::filesystem::path base;    // absolute; empty = defaults only
  std::vector<std::string> set;  // overrides common to every run
  std::vector<SweepAxis> axes;
  std::vector<std::string> analysis_args;
  int threads = 1;
  int jobs = 0;  // 0 = not given
  // Command put before each `cellfield run` (e.g. {"mpirun", "-np", "4"}: each
  // run on 4 MPI processes); empty = the run is started directly.
  std::vector<std::string> launcher;
};

// One combination of axis values.
struct SweepRun {
  std::string name;                    // folder name: label=value_label=value
  std::vector<ParamValue> values;      // one per axis
  std::vector<std::string> overrides;  // spec.set, then key=value per axis
  Params params;                       // resolved from the base config and the overrides
};

// Throws cellfield::Error (exit 2) naming the file and what is wrong.
SweepSpec parse_sweep(const std::string& path);

// Every combination, the last axis fastest. `validate` (e.g. the solver's
// cross-key checks) is called on each resolved set; an Error from it or from
// resolving names the run.
std::vector<SweepRun> expand_sweep(const SweepSpec& spec, const ParamRegistry& reg,
                                   const std::function<void(const Params&)>& validate = {});

// The keys set in the sweep (base config, `set`, axes) that are unused in
// every run (a key unused in some runs only, e.g. polar.Pa on an axis over
// model.name, is expected). Each once, as reported for the first run.
std::vector<UnusedKey> unused_in_every_run(const std::vector<SweepRun>& runs);

}  // namespace cellfield::io
