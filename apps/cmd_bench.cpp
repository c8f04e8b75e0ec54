// `cellfield bench`: throughput of the solver (cell-site updates per second),
// milliseconds per step and the FFT share, over cell counts, patch sizes and
// thread counts. Figures only; nothing here is a pass/fail test.
#include <fmt/format.h>
#include <omp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <memory>

#include "cellfield/solver/config.hpp"
#include "cellfield/solver/simulation.hpp"
#include "subcommands.hpp"

namespace cellfield::apps {

namespace {

struct BenchArgs {
  std::vector<int> cells{25, 100, 400};
  std::vector<int> patches{64, 128};
  std::vector<int> threads{1, 2};
  std::string model = "random";
  double v0 = 2.4;
  double seconds = 1.5;
  std::vector<std::string> set;  // further parameter overrides
  bool phases = false;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void bench_one(const BenchArgs& a, int n, int L, int threads) {
  omp_set_num_threads(threads);
  // Cells on a square lattice, one cell per (0.52 L)^2 points: the patch is
  // about twice the cell diameter, as in the default setup (L = 128, h = eps).
  const int side = int(std::lround(std::sqrt(double(n))));
  const int pts = int(std::lround(0.52 * L));
  const double h = 0.15;
  const auto reg = solver::solver_parameters();
  std::vector<std::string> set = {
      fmt::format("domain.lx={}", side * pts * h),
      fmt::format("domain.ly={}", side * pts * h),
      fmt::format("numerics.patch_size={}", L),
      fmt::format("init.n_cells={}", side * side),
      fmt::format("physics.v0={}", a.v0),
      fmt::format("model.name=\"{}\"", a.model),
      "init.relax_time=0",
      "numerics.tau=0.001",
      "run.t_end=1",
  };
  set.insert(set.end(), a.set.begin(), a.set.end());
  const auto params = io::load_params(reg, "", set);
  solver::Simulation sim(params);
  const int N = sim.n_cells();
  sim.step();  // warm-up
  sim.reset_phase_seconds();
  sim.reset_step_stats();
  long steps = 0;
  auto t0 = std::chrono::steady_clock::now();
  while (seconds_since(t0) < a.seconds || steps < 3) {
    sim.step();
    ++steps;
  }
  const double t_step = seconds_since(t0) / steps;
  const auto phases = sim.phase_seconds();
  long passes = 0;
  t0 = std::chrono::steady_clock::now();
  while (seconds_since(t0) < a.seconds / 2 || passes < 3) {
    sim.fft_only_pass();
    ++passes;
  }
  const double t_fft = seconds_since(t0) / passes;
  const double sites = double(N) * L * L;
  fmt::print("{:<10} {:>5} {:>5} {:>7} {:>12.3e} {:>10.3f} {:>10.3f} {:>8.2f} {:>7.2f}\n", a.model, N, L, threads,
             sites / t_step, t_step * 1e3, t_fft * 1e3, t_step / t_fft, sim.mean_krylov_iterations());
  if (a.phases) {
    for (const auto& [name, sec] : phases) fmt::print("#   {:<20} {:8.3f} ms/step\n", name, sec / steps * 1e3);
    const auto& st = sim.step_stats();
    if (st.steps > 0) {
      // The implicit scheme: per fixed-point iteration (tries and rejected tries included).
      const double its = double(st.iterations);
      fmt::print("#   {:.2f} fixed-point iterations per step; per iteration: {:.3f} ms in all, {:.3f} ms in the map\n",
                 its / steps, t_step * steps / its * 1e3,
                 phases.count("implicit map (incl. FFT)") ? phases.at("implicit map (incl. FFT)") / its * 1e3 : 0.0);
    }
  }
  std::fflush(stdout);
}

}  // namespace

void register_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "solver throughput benchmark (prints figures)");
  cmd->add_option("--cells", args->cells, "cell counts (rounded to squares)");
  cmd->add_option("--patch", args->patches, "patch sizes L");
  cmd->add_option("--threads", args->threads, "thread counts");
  cmd->add_option("--model", args->model, "activity model");
  cmd->add_option("--v0", args->v0, "activity v0");
  cmd->add_option("--seconds", args->seconds, "timing budget per configuration");
  cmd->add_flag("--phases", args->phases, "print the time of each phase of a step");
  cmd->add_option("--set", args->set, "parameter override key=value (repeatable), e.g. numerics.scheme=linearized");
  cmd->callback([args] {
    fmt::print("# cellfield solver benchmark: cell-site updates/s = cells * L^2 * steps / wall s\n");
    fmt::print("# fft_ms = forward + backward FFT of every patch (the FFT work of one step)\n");
    fmt::print("{:<10} {:>5} {:>5} {:>7} {:>12} {:>10} {:>10} {:>8} {:>7}\n", "model", "cells", "L", "threads",
               "sites/s", "ms/step", "fft_ms", "step/fft", "krylov");
    for (int L : args->patches)
      for (int n : args->cells)
        for (int t : args->threads) bench_one(*args, n, L, t);
  });
}

}  // namespace cellfield::apps
