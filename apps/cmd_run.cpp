#include <fmt/format.h>
#include <omp.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/memory_estimate.hpp"
#include "cellfield/solver/comm.hpp"
#include "cellfield/solver/run.hpp"
#include "subcommands.hpp"

namespace cellfield::apps {

namespace {
struct RunArgs {
  std::string config;
  std::string out = "run";
  std::vector<std::string> set;
  bool resume = false;
  bool force = false;
  bool help_params = false;
  bool quiet = false;
  bool strict = false;
  int threads = 0;
  std::string blocks;
  long stop_after = -1;
  std::string max_memory;
};
}  // namespace

void register_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand("run", "run a simulation from a TOML config");
  cmd->add_option("config", args->config, "TOML configuration file (omit for defaults)");
  cmd->add_option("-o,--out", args->out, "output folder (trajectory.h5, checkpoint.h5, config.toml)");
  cmd->add_option("--set", args->set, "override a parameter: key=value (repeatable)");
  cmd->add_flag("--resume", args->resume, "continue from OUT/checkpoint.h5");
  cmd->add_flag("--force", args->force, "replace an existing OUT/trajectory.h5 (a fresh run refuses otherwise)");
  cmd->add_flag("--help-params", args->help_params, "list every parameter with default, range, unit");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress lines");
  cmd->add_flag("--strict", args->strict,
                "a key that is set but not used (it does not apply to the chosen model, scheme, confinement or "
                "initial condition, or it is retired) is an error, not a warning");
  cmd->add_option("-j,--threads", args->threads, "OpenMP threads (default: all cores)");
  cmd->add_option("--blocks", args->blocks,
                  "under mpirun: split the box into PXxPY blocks, one per process (default: the split with the "
                  "smallest halos, docs/parallel.md)");
  cmd->add_option("--stop-after-steps", args->stop_after, "stop after this many steps (checkpoint written)");
  cmd->add_option("--max-memory", args->max_memory,
                  "refuse a run whose estimated memory exceeds this (8G, 512M, bytes; default: the memory "
                  "available on this machine)");
  cmd->callback([args] {
    const auto reg = solver::solver_parameters();
    if (args->help_params) {
      fmt::print("{}", reg.help());
      return;
    }
    if (args->threads > 0) omp_set_num_threads(args->threads);
    const auto params = io::load_params(reg, args->config, args->set);
    // Several processes (mpirun): process 0 alone reports.
    const bool root = solver::world_comm()->rank() == 0;
    if (root || args->strict) io::report_unused(params, args->strict);
    solver::RunOptions opts;
    opts.out_dir = args->out;
    opts.resume = args->resume;
    opts.force = args->force;
    opts.progress = !args->quiet;
    opts.stop_after_steps = args->stop_after;
    if (!args->blocks.empty()) {
      int px = 0, py = 0;
      char x = 0, extra = 0;
      if (std::sscanf(args->blocks.c_str(), "%d%c%d%c", &px, &x, &py, &extra) != 3 || (x != 'x' && x != 'X') ||
          px < 1 || py < 1)
        throw Error(fmt::format("--blocks {}: expected PXxPY with positive integers, e.g. 2x2", args->blocks),
                    ExitCode::usage);
      opts.blocks = {px, py};
    }
    if (!args->max_memory.empty()) opts.max_memory_bytes = solver::parse_memory_size(args->max_memory, "--max-memory");
    const auto s = solver::run_simulation(params, opts);
    if (s.signal) {
      solver::mark_agreed();
      throw Error(fmt::format("stopped by signal {} at t = {:.6g} (step {}): {} frames in {}, all closed; the "
                              "checkpoint holds this state: continue with 'cellfield run --resume'",
                              s.signal, s.time, s.steps, s.frames, s.trajectory),
                  ExitCode(128 + s.signal));
    }
    if (root)
      fmt::print(stderr, "cellfield run: {} steps to t = {:.6g}, {} frames in {} ({:.1f} s)\n", s.steps, s.time,
                 s.frames, s.trajectory, s.wall_seconds);
  });
}

}  // namespace cellfield::apps
