#include "cellfield/solver/run.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/folder_lock.hpp"
#include "cellfield/io/table.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/memory_estimate.hpp"
#include "cellfield/solver/simulation.hpp"
#include "multigrid.hpp"
#include "patch_sizes.hpp"
#include "parallel/output.hpp"

namespace cellfield::solver {

namespace {

// SIGINT / SIGTERM: the run ends at the end of the current output interval
// (checkpoint written, trajectory closed); the handler gives the signal back
// its default action, so a second one ends the process at once.
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) {
  g_stop_signal = sig;
  std::signal(sig, SIG_DFL);
}

// Installs the handlers for the lifetime of a run and restores the previous ones.
struct StopSignals {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  StopSignals() {
    g_stop_signal = 0;
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

}  // namespace

namespace fs = std::filesystem;

namespace {

// Parameters of a resumed run must be those of the checkpoint, except the run
// length, which may be extended, the patch size (the patches are re-embedded,
// Simulation::restore) and the storage of the level sets (the trajectory is
// rewritten on resume).
void check_resumable(const io::Params& now, const std::string& saved_toml, const std::string& cp_path) {
  const ParamDifference d = resume_difference(now, saved_toml, cp_path);
  if (!d.key.empty())
    throw Error(fmt::format("--resume: parameter '{}' = {} differs from the checkpoint's {} ({})", d.key, d.now,
                            d.saved, cp_path));
}

// The passive relaxation one step at a time, with a progress line every 2 s:
// relax(n tau) is n relax(tau) bit for bit (Run.RelaxationInStepsIsBitwiseTheSame).
void relax_with_progress(Simulation& sim, double duration, bool progress) {
  if (sim.config().scheme == Scheme::Implicit) {
    // One passive run with its own adaptive steps; progress from its callback.
    const auto t0 = std::chrono::steady_clock::now();
    auto t_last = t0;
    sim.relax(duration, [&](double done) {
      const auto now = std::chrono::steady_clock::now();
      if (progress && (std::chrono::duration<double>(now - t_last).count() > 2.0 || done >= duration * (1 - 1e-12))) {
        const double rate = done / std::max(std::chrono::duration<double>(now - t0).count(), 1e-9);
        fmt::print(stderr, "relax t = {:<8.4g}/{:<6g} (init.relax_time, passive, before t = 0)  ETA {:.0f} s\n", done,
                   duration, (duration - done) / std::max(rate, 1e-12));
        t_last = now;
      }
    });
    return;
  }
  const double tau = sim.config().tau;
  const long steps = std::lround(duration / tau);
  const auto t0 = std::chrono::steady_clock::now();
  auto t_last = t0;
  for (long k = 1; k <= steps; ++k) {
    sim.relax(tau);
    const auto now = std::chrono::steady_clock::now();
    if (progress && (std::chrono::duration<double>(now - t_last).count() > 2.0 || k == steps)) {
      const double rate = k / std::max(std::chrono::duration<double>(now - t0).count(), 1e-9);
      fmt::print(stderr, "relax {:>8}/{}  (init.relax_time, passive, before t = 0) {:8.1f} steps/s  ETA {:.0f} s\n", k,
                 steps, rate, (steps - k) / std::max(rate, 1e-9));
      t_last = now;
    }
  }
}

}  // namespace

namespace {

// Thrown by run_once when a cell reached its patch edge and the patches may
// grow: the last accepted state is in the checkpoint, the run goes on from it
// with `size`-point patches.
struct GrowPatch {
  int size;
  std::string why;
};
// Thrown by run_once when the patches have grown and every cell fits again in
// smaller `size`-point patches (numerics.shrink_patch): the state is in the
// checkpoint, the run goes on from it with the smaller patches.
struct ShrinkPatch {
  int size, need;
  double time;
};

// Sizes the patches may grow to: at least a fifth more than `L` (even, at
// most the grid's side), the smallest the preconditioner takes: multigrid
// sizes m x 2^k (PatchMultigrid::supports) while the map is multigrid
// (numerics.preconditioner = auto falls back to the FFT map where none fits),
// else the smallest with no prime factor above 7 (FFTW's fast sizes); under
// mpirun only sizes the processes' blocks still hold (Decomposition). 0: none.
int grown_patch_size(const SimConfig& cfg, const io::Params& params, int n_ranks, std::array<int, 2> blocks) {
  const int top = std::min(cfg.grid.nx, cfg.grid.ny);
  const int from = growth_floor(cfg.patch);
  auto smooth = [](int n) { return patch_size_supported(n, false); };
  auto splits = [&](int m) {
    if (n_ranks <= 1 && blocks[0] <= 0) return true;
    try {
      Decomposition(cfg.grid, m, n_ranks, blocks);
      return true;
    } catch (const Error&) {
      return false;
    }
  };
  const bool mg = cfg.implicit.multigrid;
  for (int m = from; m <= top; m += 2)
    if (patch_size_supported(m, mg) && splits(m)) return m;
  if (mg && params.text("numerics.preconditioner") == "auto")
    for (int m = from; m <= top; m += 2)
      if (smooth(m) && splits(m)) return m;
  if (params.text("numerics.preconditioner") == "multigrid") return 0;
  for (int m = from; m <= top; m += 2)
    if (splits(m)) return m;
  return 0;
}

io::Params with_patch_size(const io::Params& p, int size) {
  auto values = p.values();
  values["numerics.patch_size"] = long(size);
  return io::Params(solver_parameters(), values, p.source(), p.unused());
}

// shrink_to: the smallest size grown patches shrink back to, the first of the
// sizes they grow through (numerics.shrink_patch; 0: never); cell_floor: the
// numerics.patch_size asked for (below the run's after a growth), or
// numerics.patch_min below it, the smallest patch a cell's own shrinks to and a
// restored cell gets (numerics.patch_growth = "cell").
// Cells found in pieces (docs/numerics.md, "A cell in pieces") over one
// `cellfield run`, kept across the restarts of a patch growth or shrinking so
// that a cell is noted when it comes apart, not again at each restart.
struct PiecesLog {
  std::vector<char> in_pieces;  // per cell, at the last frame
  long came_apart = 0;
  long at_start = 0;  // cells in pieces in the state the run started from (a checkpoint's)
  double since = std::numeric_limits<double>::quiet_NaN();
};

// A trajectory writer that outlives one run_once: a restart of the same run
// (a patch growth or shrinking) goes on appending to the open file instead of
// copying every frame into a new one, where the file's patch size holds the
// restarted run's patches (process 0's; empty on the others).
struct OpenTrajectory {
  std::unique_ptr<io::TrajectoryWriter> writer;
  int patch = 0;  // the file's patch size
};

RunSummary run_once(const io::Params& params, const RunOptions& opts, int shrink_to, int cell_floor,
                    PiecesLog& pieces_log, OpenTrajectory& open) {
  const auto t0 = std::chrono::steady_clock::now();
  // Several processes (mpirun): each holds the cells of its block; process 0
  // writes the files and reports (docs/parallel.md).
  const auto comm = world_comm();
  const bool root = comm->rank() == 0;
  const bool progress = opts.progress && root;
  std::unique_ptr<io::FolderLock> lock;
  const fs::path dir(opts.out_dir);
  const fs::path traj = dir / "trajectory.h5", ckpt = dir / "checkpoint.h5";
  std::error_code ec;
  MemoryEstimate mem;
  try {
    if (opts.out_dir.empty()) throw Error("run: an output folder is required (--out DIR)");
    // Parameters checked and memory estimated before anything is allocated
    // (alike on every process).
    const SimConfig checked = SimConfig::from(params);
    check_cells_fit(params, checked);
    mem = check_memory(params, checked, std::max(1, omp_get_max_threads()), opts.max_memory_bytes, comm->size());
    if (comm->size() > 1 || opts.blocks[0] > 0) Decomposition(checked.grid, checked.patch, comm->size(), opts.blocks);
  } catch (const Error&) {
    mark_agreed();
    throw;
  }
  // One writer per folder, held to the end of the run (creates the folder).
  on_root(*comm, [&] { lock = std::make_unique<io::FolderLock>(opts.out_dir, opts.resume ? "run --resume" : "run"); });

  Simulation sim(params, comm, opts.blocks);
  const auto& cfg = sim.config();
  if (progress)  // after the initial condition, whose own checks come first
    fmt::print(stderr, "cellfield run: memory {}{}{}\n", mem.describe(cfg.n_cells, cfg.patch),
               comm->size() > 1 ? fmt::format(" (per process; {} processes, {} x {} blocks)", comm->size(),
                                              sim.decomposition().px(), sim.decomposition().py())
                                : "",
               cfg.grow_cells && cfg.patch > cell_floor
                   ? fmt::format("; at most: numerics.patch_growth = \"cell\" keeps cells on patches of {} up to {} "
                                 "points",
                                 cell_floor, cfg.patch)
                   : "");
  if (cfg.output_dt <= 0 && root)
    fmt::print(stderr, "cellfield run: warning: output.dt = 0: no frames will be written, only checkpoints\n");
  std::unique_ptr<io::TrajectoryWriter>& writer = open.writer;
  int file_patch = cfg.patch;  // the trajectory's patch size (process 0)
  if (opts.resume) {
    // Each process reads the header and its own cells (docs/parallel.md).
    std::unique_ptr<io::CheckpointReader> reader;
    try {
      reader = std::make_unique<io::CheckpointReader>(ckpt.string());
      check_resumable(params, reader->header().params_toml, ckpt.string());
    } catch (const Error&) {
      mark_agreed();
      throw;
    }
    const io::Checkpoint& cp = reader->header();
    on_all(*comm, [&] {
      sim.set_patch_floor(cell_floor);
      sim.restore(*reader);
    });
    on_root(*comm, [&] {
      if (writer && writer->n_frames() == cp.n_frames && open.patch >= cfg.patch) {
        // A restart within this process: the open trajectory holds exactly the
        // checkpoint's frames, in patches as large as the run's; keep it.
        file_patch = open.patch;
        fmt::print(stderr, "cellfield run: the trajectory stays open ({} frames kept in {}-point patches)\n",
                   cp.n_frames, file_patch);
        return;
      }
      writer.reset();  // (closes a file kept open over a restart before it is read again)
      // Rebuild the trajectory from the frames the checkpoint vouches for, so
      // frames written after it (by the interrupted run) are dropped.
      const fs::path tmp = dir / "trajectory.h5.resume";
      try {
        io::TrajectoryReader old(traj.string());
        if (old.n_frames() < cp.n_frames)
          throw InputError(
              fmt::format("{}: holds {} frames, the checkpoint needs {}", traj.string(), old.n_frames(), cp.n_frames));
        // The trajectory keeps the larger of its patch size and the run's: the
        // frames written before a resume with larger patches are re-embedded in
        // them as the state is; with smaller ones (shrunk patches, or a resume
        // with a smaller numerics.patch_size) the earlier frames stay whole and
        // the later ones are padded (write_frame).
        file_patch = std::max(old.layout().patch_size, cfg.patch);
        auto layout = sim.layout();
        layout.patch_size = file_patch;
        writer = std::make_unique<io::TrajectoryWriter>(tmp.string(), layout, params);
        for (int k = 0; k < cp.n_frames; ++k) {
          io::Frame f = old.read(k);
          if (old.layout().patch_size != file_patch)
            for (auto& c : f.cells) c = io::reembed_cell(c, file_patch);
          writer->append(f);
        }
      } catch (const Error& e) {
        // A full disk while copying: the old trajectory stays as it was, the copy goes.
        writer.reset();
        fs::remove(tmp, ec);
        if (e.code() != ExitCode::runtime) throw;
        throw RuntimeFailure(
            fmt::format("--resume: copying the first {} frames of {} failed, {} and {} are unchanged: {}", cp.n_frames,
                        traj.string(), traj.filename().string(), ckpt.filename().string(), e.what()));
      }
      fs::rename(tmp, traj, ec);
      if (ec)
        throw Error(fmt::format("{}: cannot rename the rebuilt trajectory into place: {}", traj.string(), ec.message()),
                    ExitCode::runtime);
    });
  } else {
    on_root(*comm, [&] {
      // A fresh run never silently destroys a trajectory already written.
      if (fs::exists(traj) && !opts.force)
        throw Error(fmt::format(
            "{} exists: continue it with --resume, choose another --out, or replace it with --force", traj.string()));
      const io::ParamRegistry reg = solver_parameters();
      io::write_file_atomic((dir / "config.toml").string(), params.to_toml(&reg));
    });
    relax_with_progress(sim, cfg.relax_time, progress);
    on_root(*comm, [&] { writer = std::make_unique<io::TrajectoryWriter>(traj.string(), sim.layout(), params); });
  }
  open.patch = file_patch;

  // Frames at t = k output.dt, checkpoints at t = k output.checkpoint_dt; the
  // implicit scheme lands its steps on these times exactly.
  const double dt_out = cfg.output_dt, dt_cp = cfg.checkpoint_dt;
  // A run.t_end on the frame (or checkpoint) times is landed on as that frame
  // time, k dt as the loop below computes it (12 x 0.05 is 0.6000000000000001,
  // not 0.6), so that a run stopped there and resumed takes the uninterrupted
  // run's steps bit for bit.
  const double t_end = [&] {
    for (double dt : {dt_out, dt_cp})
      if (dt > 0) {
        const double k = std::round(cfg.t_end / dt);
        if (k >= 1 && std::abs(k * dt - cfg.t_end) <= 1e-9 * dt) return k * dt;
      }
    return cfg.t_end;
  }();
  const double slack = 1e-9 * std::max(1.0, t_end);
  // Frames in the trajectory (process 0's writer; the same count everywhere).
  long frames_written = 0;
  on_root(*comm, [&] { frames_written = writer->n_frames(); });
  {
    std::string s = std::to_string(frames_written);
    comm->broadcast(s, 0);
    frames_written = std::stol(s);
  }
  // Cells whose region phi > 0 is in more than one piece (docs/numerics.md, "A
  // cell in pieces"), checked at every frame: a note when a cell comes apart
  // and when it is whole again, a count in the frame's solver statistics.
  pieces_log.in_pieces.resize(std::size_t(cfg.n_cells), 0);
  std::vector<char>& in_pieces = pieces_log.in_pieces;
  long& cells_came_apart = pieces_log.came_apart;
  // at_start: the state the run starts from, which may already hold a cell in
  // pieces (a checkpoint written while one was): noted as such, not counted
  // as coming apart.
  auto check_pieces = [&](bool at_start) {
    const std::vector<Simulation::Pieces> pieces = sim.cell_pieces();
    long now = 0;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const bool apart = pieces[i].count > 1;
      now += apart;
      if (apart && !in_pieces[i]) {
        ++(at_start ? pieces_log.at_start : cells_came_apart);
        if (root)
          fmt::print(stderr,
                     "cellfield run: t = {:.6g}: cell {} is in {} pieces{} ({:.1f} % of its points with phi > 0 "
                     "outside the largest){} (docs/numerics.md, \"A cell in pieces\")\n",
                     sim.time(), i, pieces[i].count, at_start ? " at the start of this run" : "",
                     100.0 * pieces[i].outside_largest, at_start ? "" : ": pinched through between its neighbours");
      } else if (!apart && in_pieces[i] && root) {
        fmt::print(stderr, "cellfield run: t = {:.6g}: cell {} is in one piece again\n", sim.time(), i);
      }
      in_pieces[i] = apart;
    }
    return now;
  };
  auto write_frame_if_due = [&] {
    if (dt_out <= 0) return;
    const long k = frames_written;
    if (std::abs(sim.time() - k * dt_out) <= slack && k * dt_out <= t_end + slack) {
      const auto& st = sim.step_stats();
      std::map<std::string, double> stats;
      stats["cells_in_pieces"] = double(check_pieces(false));
      stats["steps"] = double(st.steps);
      stats["rejected_steps"] = double(st.rejected);
      stats["unconverged_steps"] = double(st.unconverged);
      stats["mean_tau"] = st.steps > 0 ? st.tau_sum / st.steps : io::kNaN;
      stats["min_tau"] = st.steps > 0 ? st.tau_min : io::kNaN;
      stats["max_tau"] = st.steps > 0 ? st.tau_max : io::kNaN;
      stats["mean_iterations"] = st.steps > 0 ? double(st.iterations) / double(st.steps + st.rejected) : io::kNaN;
      stats["max_iterations"] = double(st.max_iterations);
      write_frame(sim, writer.get(), stats, file_patch);
      frames_written = k + 1;
      sim.reset_step_stats();
    }
  };
  auto next_multiple = [&](double dt) {
    return dt > 0 ? (std::floor(sim.time() / dt + 1e-9) + 1) * dt : std::numeric_limits<double>::infinity();
  };
  auto t_last = std::chrono::steady_clock::now();
  const long start_step = sim.step_index();
  const double start_time = sim.time();
  if (std::isnan(pieces_log.since)) {
    pieces_log.since = start_time;
    check_pieces(true);  // so that the first frame does not report such a cell as newly come apart
  }
  long steps_left = opts.stop_after_steps;
  long iterations = 0, steps_seen = 0;
  // The relaxation's steps are not the run's; a resumed run keeps the
  // statistics its checkpoint holds.
  if (!opts.resume) sim.reset_step_stats();
  int stopped_by = 0;
  while (true) {
    write_frame_if_due();
    if (sim.time() >= t_end - slack || steps_left == 0) break;
    // numerics.patch_growth = "cell": a cell's grown patch shrinks back on its
    // own, at the same times as the run's size below.
    if (shrink_to > 0) sim.shrink_cells(cell_floor);
    if (shrink_to > 0 && cfg.patch > shrink_to) {
      // Grown patches shrink back at an output or checkpoint time (and at the
      // start of a resumed run, so that it takes the same decision as the run
      // that wrote its checkpoint) to the smallest size of the growth's ladder
      // from numerics.patch_size up that holds every cell with a tenth of it
      // to spare on each side, if that is below the current one.
      const int need = sim.patch_extent();
      SimConfig step = cfg;
      step.patch = shrink_to;
      while (step.patch > 0 && step.patch < cfg.patch && need > step.patch - 2 * (step.patch / 10))
        step.patch = grown_patch_size(step, params, comm->size(), opts.blocks);
      if (step.patch > 0 && step.patch < cfg.patch) {
        write_checkpoint(sim, ckpt.string(), frames_written);
        throw ShrinkPatch{step.patch, need, sim.time()};
      }
    }
    {
      // Every process stops together when any of them has the signal.
      double sig = double(g_stop_signal);
      comm->max(&sig, 1);
      if (sig > 0) {
        stopped_by = int(sig);
        break;
      }
    }
    const double t_cp = next_multiple(dt_cp);
    const double target = std::min({next_multiple(dt_out), t_cp, t_end});
    const long before_it = sim.step_stats().iterations, before_st = sim.step_stats().steps;
    long taken = 0;
    try {
      taken = sim.advance_to(target, steps_left);
    } catch (const RuntimeFailure& e) {
      // The implicit scheme undoes a failed try: its last accepted state is
      // whole, so it becomes the checkpoint, from which --resume continues
      // (with a larger numerics.patch_size if the patch was too small).
      if (!sim.failure_kept_state()) throw;
      write_checkpoint(sim, ckpt.string(), frames_written);
      std::string no_growth;
      if (sim.failure_patch_edge() && params.flag("numerics.grow_patch")) {
        if (const int size = grown_patch_size(cfg, params, comm->size(), opts.blocks); size > 0) throw GrowPatch{size, e.what()};
        no_growth = comm->size() > 1
                        ? fmt::format(" (numerics.grow_patch: no patch size from {} up that the preconditioner "
                                      "takes fits the blocks of {} processes in this box; resume it with fewer "
                                      "processes, where the patches can grow)",
                                      growth_floor(cfg.patch), comm->size())
                        : fmt::format(" (numerics.grow_patch: no patch size from {} up to the grid's side {} that "
                                      "the preconditioner takes)",
                                      growth_floor(cfg.patch), std::min(cfg.grid.nx, cfg.grid.ny));
      }
      throw RuntimeFailure(fmt::format(
          "{}{}. The last accepted state (t = {:.6g}, step {}) is in {}: continue from it with "
          "'cellfield run --resume' (numerics.patch_size and run.t_end may then differ from the checkpoint's)",
          e.what(), no_growth, sim.time(), sim.step_index(), ckpt.string()));
    }
    iterations += sim.step_stats().iterations - before_it;
    steps_seen += sim.step_stats().steps - before_st;
    if (steps_left > 0) steps_left -= taken;
    if (dt_cp > 0 && std::abs(sim.time() - t_cp) <= slack && sim.time() < t_end - slack)
      write_checkpoint(sim, ckpt.string(), frames_written);
    const auto now = std::chrono::steady_clock::now();
    if (progress && (std::chrono::duration<double>(now - t_last).count() > 2.0 || sim.time() >= t_end - slack)) {
      const double el = std::chrono::duration<double>(now - t0).count();
      const double rate = (sim.time() - start_time) / std::max(el, 1e-9);
      if (cfg.scheme == Scheme::Implicit) {
        fmt::print(
            stderr, "t = {:<10.4g}/{:<8g} step {:>7}  tau {:<9.3g} {:5.1f} it/step  {:8.3g} time/s  ETA {:.0f} s\n",
            sim.time(), t_end, sim.step_index(), sim.next_tau(), steps_seen > 0 ? double(iterations) / steps_seen : 0.0,
            rate, (t_end - sim.time()) / std::max(rate, 1e-12));
      } else {
        fmt::print(stderr, "step {:>8}/{}  t = {:<10.4g} {:8.1f} steps/s  ETA {:.0f} s\n", sim.step_index(),
                   cfg.n_steps, sim.time(), (sim.step_index() - start_step) / std::max(el, 1e-9),
                   (t_end - sim.time()) / std::max(rate, 1e-12));
      }
      t_last = now;
    }
  }
  write_checkpoint(sim, ckpt.string(), frames_written);
  if (progress && (cells_came_apart > 0 || pieces_log.at_start > 0))
    fmt::print(stderr,
               "cellfield run: from t = {:.6g} on, {}{}; {} in pieces at the last frame (the frames' solver statistic "
               "cells_in_pieces; docs/numerics.md, \"A cell in pieces\")\n",
               pieces_log.since,
               cells_came_apart == 0 ? std::string("no cell came apart")
                                     : fmt::format("a cell was found newly in pieces at a frame {}",
                                                   cells_came_apart == 1 ? std::string("once")
                                                                         : fmt::format("{} times", cells_came_apart)),
               pieces_log.at_start > 0 ? fmt::format(" ({} in pieces at the start)", pieces_log.at_start) : "",
               std::count(in_pieces.begin(), in_pieces.end(), 1));
  if (cfg.grow_cells) {
    std::int64_t resized[3] = {sim.cells_grown(), sim.cells_shrunk(), sim.cells_grown_early()};
    comm->sum(resized, 3);
    if (progress && resized[0] + resized[1] > 0)
      fmt::print(stderr,
                 "cellfield run: from t = {:.6g} on, cells' patches grew {} and shrank {} times one cell at a time "
                 "(numerics.patch_growth = \"cell\"; largest patch {} points){}\n",
                 start_time, resized[0], resized[1], cfg.patch,
                 cfg.patch_min > 0 ? fmt::format("; {} of the growths came between steps, before the cell reached its "
                                                 "edge (numerics.patch_min = {})",
                                                 resized[2], cfg.patch_min)
                                   : "");
  }
  // Benchmark aid (docs/performance.md): each process's time per phase of the step.
  if (std::getenv("CELLFIELD_PHASES")) {
    std::string line =
        fmt::format("cellfield run: process {} of {}, {} cells:", comm->rank(), comm->size(), sim.n_local());
    for (const auto& [name, sec] : sim.phase_seconds()) line += fmt::format(" {} {:.2f} s;", name, sec);
    fmt::print(stderr, "{}\n", line);
  }
  RunSummary out;
  out.steps = sim.step_index();
  out.time = sim.time();
  out.frames = int(frames_written);
  out.trajectory = traj.string();
  out.signal = stopped_by;
  on_root(*comm, [&] { writer->close(); });
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// The patch size of the checkpoint in `dir` (0: none readable; run_once
// reports why).
int checkpoint_patch_size(const fs::path& ckpt) {
  try {
    io::CheckpointReader r(ckpt.string());
    return int(io::parse_params(solver_parameters(), r.header().params_toml, ckpt.string())
                   .integer("numerics.patch_size"));
  } catch (const Error&) {
    return 0;
  }
}

}  // namespace

RunSummary run_simulation(const io::Params& params_in, const RunOptions& opts_in) {
  const auto t0 = std::chrono::steady_clock::now();
  io::Params params = params_in;
  RunOptions opts = opts_in;
  const bool grow = params.text("numerics.scheme") == "implicit" && params.flag("numerics.grow_patch");
  // The size grown patches shrink back to: the one asked for.
  const int patch_floor = int(params.integer("numerics.patch_size"));
  const int shrink_to = grow && params.flag("numerics.shrink_patch") ? patch_floor : 0;
  // numerics.patch_min: the smallest patch a cell's own may shrink to (and a
  // restored cell may keep), below numerics.patch_size.
  const int patch_min = int(params.integer("numerics.patch_min"));
  const int cell_floor = grow && patch_min > 0 ? std::min(patch_min, patch_floor) : patch_floor;
  const bool root = world_comm()->rank() == 0;
  if (opts.resume && grow) {
    // Patches an earlier run grew stay grown here (run_once shrinks them when the cells fit).
    const int saved = checkpoint_patch_size(fs::path(opts.out_dir) / "checkpoint.h5");
    if (saved > params.integer("numerics.patch_size")) {
      if (root)
        fmt::print(stderr,
                   "cellfield run: the checkpoint's patches have {} points, more than numerics.patch_size = {}: kept "
                   "(with numerics.grow_patch = true they shrink back only once every cell fits the smaller size "
                   "with room to spare, numerics.shrink_patch; set numerics.grow_patch = false to resume with smaller "
                   "ones at once)\n",
                   saved, params.integer("numerics.patch_size"));
      params = with_patch_size(params, saved);
    }
  }
  // SIGINT / SIGTERM stop the run at its next frame, also when they come while
  // a restart (a patch growth or shrinking) copies the trajectory: the handlers
  // are in place for the whole run, not for each restart.
  const StopSignals stop_signals;
  PiecesLog pieces_log;
  OpenTrajectory open;
  for (;;) {
    try {
      RunSummary out = run_once(params, opts, shrink_to, cell_floor, pieces_log, open);
      out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return out;
    } catch (const GrowPatch& g) {
      if (root && params.text("numerics.patch_growth") == "cell")
        fmt::print(stderr,
                   "cellfield run: {}; the largest patch of the run grows from {} to {} points (numerics.grow_patch; "
                   "numerics.patch_growth = \"cell\": the other cells keep theirs) and the run goes on from the "
                   "last accepted step\n",
                   g.why.substr(0, g.why.find("; increase")), params.integer("numerics.patch_size"), g.size);
      else if (root)
        fmt::print(stderr,
                   "cellfield run: {}; every patch grows from {} to {} points (numerics.grow_patch) and the run goes "
                   "on from the last accepted step\n",
                   g.why.substr(0, g.why.find("; increase")), params.integer("numerics.patch_size"), g.size);
      params = with_patch_size(params, g.size);
      opts.resume = true;
      opts.force = false;
    } catch (const ShrinkPatch& s) {
      if (root)
        fmt::print(stderr,
                   "cellfield run: every cell fits again in {0} points (the largest needs a centred patch of {1}); "
                   "every patch shrinks from {2} to {0} points (numerics.shrink_patch) and the run goes on at "
                   "t = {3:.6g}\n",
                   s.size, s.need, params.integer("numerics.patch_size"), s.time);
      params = with_patch_size(params, s.size);
      opts.resume = true;
      opts.force = false;
    }
  }
}

}  // namespace cellfield::solver
