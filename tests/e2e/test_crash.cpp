// Crash safety: `cellfield run` killed with SIGKILL at random moments, several
// times, then resumed, must end in the same state as an uninterrupted run, and
// its trajectory must stay readable after every kill. Stopped by SIGTERM or
// SIGINT it ends at the next frame with the trajectory closed.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "cellfield/io/trajectory.hpp"
#include "run_cli.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;

namespace {
const char* kConfig =
    "[run]\nt_end = 2.5\n[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 96\n"
    "[init]\nn_cells = 9\npacking = 0.6\nrelax_time = 0.05\n[physics]\nv0 = 2.0\n"
    "[output]\ndt = 0.05\ncheckpoint_dt = 0.1\n";

// Four elongation cells (v0 = 6) in a 16 x 16 box on a coarse grid (h = eps =
// 0.3): they stretch to the edge of a 42-point patch within t = 1.4. `numerics`
// adds lines to the [numerics] table.
std::string four_stretching_cells(double t_end, double packing, const std::string& numerics) {
  return fmt::format(
      "[run]\nt_end = {}\n[domain]\nlx = 16.0\nly = 16.0\n[numerics]\nh = 0.3\nstall_exit = false\nfreeze_tol = "
      "0.0\n{}[init]\nn_cells = 4\npacking = {}\nrelax_time = 0.0\n[physics]\neps = 0.3\nv0 = 6.0\n[model]\nname "
      "= \"elongation\"\n[output]\ndt = 0.05\ncheckpoint_dt = 10.0\n",
      t_end, numerics, packing);
}

pid_t start(const std::string& cfg, const fs::path& out, bool resume) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string o = out.string();
    if (resume)
      execl(CELLFIELD_EXE, CELLFIELD_EXE, "run", cfg.c_str(), "--out", o.c_str(), "--quiet", "--threads", "1",
            "--resume", (char*)nullptr);
    else
      execl(CELLFIELD_EXE, CELLFIELD_EXE, "run", cfg.c_str(), "--out", o.c_str(), "--quiet", "--threads", "1",
            (char*)nullptr);
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// Frames in out/trajectory.h5 now (0 while it is missing or being created).
int frames_on_disk(const fs::path& out) {
  try {
    if (fs::exists(out / "trajectory.h5"))
      return cellfield::io::TrajectoryReader((out / "trajectory.h5").string()).n_frames();
  } catch (...) {
  }
  return 0;
}
}  // namespace

TEST(Crash, KilledAndResumedRunMatchesUninterruptedRun) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << kConfig;

  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(wait_exit(start(cfg, base / "ref", false)), 0);
  const double ref_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Kill moments: after a random number (1-4) of new frames have appeared
  // since the start of the attempt, plus a random delay of up to 1/20 of the
  // reference run, so kills land inside steps, frame writes and checkpoints.
  std::mt19937 gen(2024);
  std::uniform_int_distribution<int> new_frames(1, 4);
  std::uniform_real_distribution<double> extra(0.0, 0.05 * ref_seconds);
  const fs::path out = base / "crash";
  int kills = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    const bool resume = fs::exists(out / "checkpoint.h5");
    const int target = (resume ? frames_on_disk(out) : 0) + new_frames(gen);
    const pid_t pid = start(cfg, out, resume);
    int st = 0;
    bool exited = false;
    for (int w = 0; w < 6000 && !exited; ++w) {
      if (waitpid(pid, &st, WNOHANG) == pid)
        exited = true;
      else if (frames_on_disk(out) >= target)
        break;
      else
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!exited) {
      std::this_thread::sleep_for(std::chrono::duration<double>(extra(gen)));
      if (waitpid(pid, &st, WNOHANG) == 0) {  // still running: kill it mid-run
        kill(pid, SIGKILL);
        waitpid(pid, &st, 0);
        ++kills;
      }
    }
    // Whatever moment the kill hit, the trajectory on disk is readable.
    if (fs::exists(out / "trajectory.h5")) {
      cellfield::io::TrajectoryReader r((out / "trajectory.h5").string());
      for (int k = 0; k < r.n_frames(); ++k) {
        const auto f = r.read(k);
        ASSERT_EQ(f.cells.size(), 9u);
        EXPECT_NEAR(f.time, 0.05 * k, 1e-9);
      }
    }
    EXPECT_FALSE(fs::exists(out / "config.toml.tmp") && fs::exists(out / "config.toml") &&
                 fs::file_size(out / "config.toml") == 0);
  }
  EXPECT_GE(kills, 3);
  ASSERT_EQ(wait_exit(start(cfg, out, fs::exists(out / "checkpoint.h5"))), 0);

  const auto a = cellfield::io::read_checkpoint((base / "ref" / "checkpoint.h5").string());
  const auto b = cellfield::io::read_checkpoint((out / "checkpoint.h5").string());
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "final state differs from the uninterrupted run";
  EXPECT_TRUE(a.ints == b.ints);
  cellfield::io::TrajectoryReader ra((base / "ref" / "trajectory.h5").string());
  cellfield::io::TrajectoryReader rb((out / "trajectory.h5").string());
  ASSERT_EQ(ra.n_frames(), rb.n_frames());
  for (int k = 0; k < ra.n_frames(); ++k) {
    const auto fa = ra.read(k), fb = rb.read(k);
    ASSERT_EQ(fa.step, fb.step);
    for (std::size_t i = 0; i < fa.cells.size(); ++i) ASSERT_TRUE(fa.cells[i].phi == fb.cells[i].phi) << "frame " << k;
  }
}

// SIGTERM stops the run at the end of its output interval: exit code 128 + 15,
// the trajectory closed (libhdf5 opens it with its default file access, which
// refuses a file still flagged as open for writing, as after SIGKILL), every
// frame at its time, and --resume ends in the uninterrupted run's state.
TEST(Crash, SignalStopsAtAFrameWithTheTrajectoryClosedAndResumesExactly) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << kConfig;
  ASSERT_EQ(wait_exit(start(cfg, base / "ref", false)), 0);

  const fs::path out = base / "stopped";
  const pid_t pid = start(cfg, out, false);
  for (int w = 0; w < 6000 && frames_on_disk(out) < 5; ++w) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(frames_on_disk(out), 5) << "the run did not write 5 frames";
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  const std::string traj = (out / "trajectory.h5").string();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << "libhdf5 refuses the stopped run's trajectory";
  if (f >= 0) H5Fclose(f);
  int n_stopped = 0;
  {
    cellfield::io::TrajectoryReader r(traj);
    n_stopped = r.n_frames();
    ASSERT_LT(n_stopped, cellfield::io::TrajectoryReader((base / "ref" / "trajectory.h5").string()).n_frames());
    for (int k = 0; k < n_stopped; ++k) EXPECT_NEAR(r.read(k).time, 0.05 * k, 1e-9);
    // The checkpoint holds the state of the last frame.
    EXPECT_NEAR(cellfield::io::read_checkpoint((out / "checkpoint.h5").string()).time, 0.05 * (n_stopped - 1), 1e-9);
  }
  ASSERT_EQ(wait_exit(start(cfg, out, true)), 0);
  const auto a = cellfield::io::read_checkpoint((base / "ref" / "checkpoint.h5").string());
  const auto b = cellfield::io::read_checkpoint((out / "checkpoint.h5").string());
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "final state differs from the uninterrupted run";
}

// A cell that outgrows its patch stops the run (numerics.grow_patch = false:
// exit code 4) with the last
// accepted state written as the checkpoint: resumed with the same patch the run
// fails again at the same step (the checkpoint is exactly the state before the
// failed try), resumed with a larger patch it goes on, and the frames written
// before the failure are kept. Four elongation cells at v0 = 6 on a coarse grid
// stretch past a 42-point patch near t = 1.2 (about 4 s); the grid has 54 points.
// (The step control is pinned with numerics.stall_exit = false and
// numerics.freeze_tol = 0, the settings
// under which that moment was measured: the path of these cells depends on
// the sequence of steps.)
TEST(Crash, CellOutgrowingItsPatchLeavesAResumableCheckpoint) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << four_stretching_cells(2.0, 1.0, "");
  const std::string out = (base / "run").string();
  const std::string common = "run " + cfg + " --out " + out + " --quiet --threads 1";
  const auto first = cellfield::test::run_cli(common + " --set numerics.patch_size=42 --set numerics.grow_patch=false");
  ASSERT_EQ(first.code, 4) << first.output;
  EXPECT_NE(first.output.find("reached the edge of its 42x42 patch"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("cellfield run --resume"), std::string::npos) << first.output;
  ASSERT_TRUE(fs::exists(base / "run" / "checkpoint.h5")) << first.output;
  const auto cp = cellfield::io::read_checkpoint((base / "run" / "checkpoint.h5").string());
  // No checkpoint was due before t = 10: this one is the failure's.
  EXPECT_GT(cp.time, 0.5);
  EXPECT_LT(cp.time, 2.0);
  EXPECT_NE(first.output.find(fmt::format("at step {} ", cp.step)), std::string::npos) << first.output;
  {
    cellfield::io::TrajectoryReader r((base / "run" / "trajectory.h5").string());
    EXPECT_EQ(r.n_frames(), int(std::floor(cp.time / 0.05 + 1e-9)) + 1);
  }

  const auto again =
      cellfield::test::run_cli(common + " --resume --set numerics.patch_size=42 --set numerics.grow_patch=false");
  ASSERT_EQ(again.code, 4) << again.output;
  EXPECT_NE(again.output.find(fmt::format("at step {} (t = {:.6g})", cp.step, cp.time)), std::string::npos)
      << "the resumed run should fail at the same step:\n" << again.output;

  const auto larger = cellfield::test::run_cli(common + " --resume --set numerics.patch_size=52 --set run.t_end=" +
                                               fmt::format("{}", 0.05 * (std::floor(cp.time / 0.05) + 2)));
  ASSERT_EQ(larger.code, 0) << larger.output;
  cellfield::io::TrajectoryReader r((base / "run" / "trajectory.h5").string());
  const int frames = int(std::floor(cp.time / 0.05 + 1e-9)) + 3;
  ASSERT_EQ(r.n_frames(), frames);
  for (int k = 0; k < frames; ++k) EXPECT_NEAR(r.read(k).time, 0.05 * k, 1e-9);
}

// With numerics.grow_patch the run grows the patches instead and goes on; with
// numerics.patch_growth = "all" every patch at once: the same as stopping there
// and resuming with the grown size, bit for bit (final checkpoint and every
// frame), and a later --resume with the original numerics.patch_size keeps the
// grown patches.
TEST(Crash, CellOutgrowingItsPatchGrowsEveryPatchAndTheRunGoesOn) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << four_stretching_cells(1.4, 1.0, "patch_size = 42\n");
  auto run = [&](const std::string& out, const std::string& extra) {
    return cellfield::test::run_cli("run " + cfg + " --out " + (base / out).string() + " --quiet --threads 1 " + extra);
  };
  const auto grown = run("grown", "--set numerics.patch_growth='\"all\"'");
  ASSERT_EQ(grown.code, 0) << grown.output;
  // 42 points (FFT map: 42 = 21 x 2 does not coarsen) grow by a fifth to the
  // next size FFTW is fast at, 54 = 2 x 27 (the grid's side here).
  EXPECT_NE(grown.output.find("every patch grows from 42 to 54 points"), std::string::npos) << grown.output;

  ASSERT_EQ(run("stopped", "--set numerics.grow_patch=false").code, 4);
  const auto resumed = run("stopped", "--resume --set numerics.patch_size=54");
  ASSERT_EQ(resumed.code, 0) << resumed.output;

  const auto a = cellfield::io::read_checkpoint((base / "grown" / "checkpoint.h5").string());
  const auto b = cellfield::io::read_checkpoint((base / "stopped" / "checkpoint.h5").string());
  EXPECT_NEAR(a.time, 1.4, 1e-12);
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "growing in the run differs from stopping and resuming";
  cellfield::io::TrajectoryReader ra((base / "grown" / "trajectory.h5").string());
  cellfield::io::TrajectoryReader rb((base / "stopped" / "trajectory.h5").string());
  EXPECT_EQ(ra.layout().patch_size, 54);
  ASSERT_EQ(ra.n_frames(), 29);
  ASSERT_EQ(rb.n_frames(), 29);
  for (int k = 0; k < ra.n_frames(); ++k) {
    const auto fa = ra.read(k), fb = rb.read(k);
    EXPECT_NEAR(fa.time, 0.05 * k, 1e-9);
    for (std::size_t i = 0; i < fa.cells.size(); ++i) ASSERT_TRUE(fa.cells[i].phi == fb.cells[i].phi) << "frame " << k;
  }

  const auto longer = run("grown", "--resume --set run.t_end=1.5");
  ASSERT_EQ(longer.code, 0) << longer.output;
  EXPECT_NE(longer.output.find("patches have 54 points, more than numerics.patch_size = 42: kept"), std::string::npos)
      << longer.output;
  EXPECT_EQ(cellfield::io::TrajectoryReader((base / "grown" / "trajectory.h5").string()).n_frames(), 31);
}

// numerics.patch_growth = "cell" (the default): the run's largest patch grows
// once a cell at it reaches its edge, and then only the cells at their edge
// take larger patches, in place; the others keep theirs. The checkpoint holds
// every cell at the run's size with its own size beside it, so a run stopped
// and resumed is bit for bit the uninterrupted one, and 1 and 2 threads give
// the same. (The same four elongation cells as above.)
TEST(Crash, OnlyTheCellsAtTheirEdgeGetLargerPatches) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << four_stretching_cells(1.4, 1.0, "patch_size = 42\n");
  auto run = [&](const std::string& out, const std::string& extra) {
    return cellfield::test::run_cli("run " + cfg + " --out " + (base / out).string() + " " + extra);
  };
  const auto whole = run("whole", "--threads 1");
  ASSERT_EQ(whole.code, 0) << whole.output;
  EXPECT_NE(whole.output.find("the largest patch of the run grows from 42 to 54 points"), std::string::npos)
      << whole.output;
  EXPECT_NE(whole.output.find("times one cell at a time"), std::string::npos) << whole.output;
  const auto a = cellfield::io::read_checkpoint((base / "whole" / "checkpoint.h5").string());
  EXPECT_NEAR(a.time, 1.4, 1e-12);
  // Every cell's arrays at the run's 54 points, its own size beside them: the
  // sizes differ (only the stretched cells grew).
  ASSERT_EQ(a.reals.at("phi").size(), std::size_t(4) * 54 * 54);
  const auto& side = a.ints.at("patch_side");
  ASSERT_EQ(side.size(), 4u);
  int grown = 0;
  for (long long L : side) {
    EXPECT_TRUE(L == 42 || L == 54) << L;
    grown += L == 54;
  }
  EXPECT_GE(grown, 1);
  EXPECT_LT(grown, 4) << "every cell has the larger patch: nothing tells per-cell growth from growing all";

  // Stopped at t = 1.3 (after the growth) and resumed: the same, bit for bit.
  ASSERT_EQ(run("split", "--threads 1 --quiet --set run.t_end=1.3").code, 0);
  const auto mid = cellfield::io::read_checkpoint((base / "split" / "checkpoint.h5").string());
  EXPECT_GT(mid.reals.at("phi").size(), std::size_t(4) * 42 * 42) << "no growth before t = 1.3";
  ASSERT_EQ(run("split", "--threads 1 --quiet --resume").code, 0);
  const auto b = cellfield::io::read_checkpoint((base / "split" / "checkpoint.h5").string());
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "the resumed run differs from the uninterrupted one";
  EXPECT_TRUE(a.ints == b.ints);
  ASSERT_EQ(run("two", "--threads 2 --quiet").code, 0);
  const auto c = cellfield::io::read_checkpoint((base / "two" / "checkpoint.h5").string());
  EXPECT_TRUE(a.reals == c.reals) << "2 threads differ from 1";
  EXPECT_TRUE(a.ints == c.ints);

  // The trajectory holds every frame on 54-point patches; a cell on a smaller
  // patch is padded with its far field.
  cellfield::io::TrajectoryReader ra((base / "whole" / "trajectory.h5").string());
  cellfield::io::TrajectoryReader rb((base / "split" / "trajectory.h5").string());
  EXPECT_EQ(ra.layout().patch_size, 54);
  ASSERT_EQ(ra.n_frames(), 29);
  ASSERT_EQ(rb.n_frames(), 29);
  for (int k = 0; k < ra.n_frames(); ++k) {
    const auto fa = ra.read(k), fb = rb.read(k);
    for (std::size_t i = 0; i < fa.cells.size(); ++i) ASSERT_TRUE(fa.cells[i].phi == fb.cells[i].phi) << "frame " << k;
  }
}

// numerics.patch_min: after every accepted step (and at output times) a cell's
// own patch shrinks below numerics.patch_size, to the smallest size from
// patch_min up that holds it with a sixteenth to spare, and grows again once
// the cell comes within a thirty-second of its side of the edge, before phi > 0
// reaches it (so without a rejected try). Here four elongation cells (packing
// 0.6) start on 54-point patches (the whole grid), shrink to 42 at t = 0, and
// those that stretch grow back to 54 between steps; the run is bit for bit the
// same on 1 and 2 threads and stopped and resumed.
TEST(Crash, CellsShrinkToPatchMinAndGrowBackBeforeTheirEdge) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << four_stretching_cells(1.0, 0.6, "patch_size = 54\npatch_min = 42\n");
  auto run = [&](const std::string& out, const std::string& extra) {
    return cellfield::test::run_cli("run " + cfg + " --out " + (base / out).string() + " " + extra);
  };
  const auto whole = run("whole", "--threads 1");
  ASSERT_EQ(whole.code, 0) << whole.output;
  // The summary: "... grew G and shrank S times ...; E of the growths came
  // between steps, before the cell reached its edge (numerics.patch_min = 42)".
  long grew = -1, shrank = -1, early = -1;
  {
    const auto& o = whole.output;
    const auto g = o.find("patches grew ");
    ASSERT_NE(g, std::string::npos) << o;
    ASSERT_EQ(std::sscanf(o.c_str() + g, "patches grew %ld and shrank %ld", &grew, &shrank), 2) << o;
    const auto q =
        o.find(" of the growths came between steps, before the cell reached its edge (numerics.patch_min = 42)");
    ASSERT_NE(q, std::string::npos) << o;
    const auto p = o.rfind("; ", q);
    ASSERT_EQ(std::sscanf(o.c_str() + p + 2, "%ld", &early), 1) << o;
  }
  EXPECT_GE(shrank, 4) << "every cell shrinks to 42 points at t = 0";
  // Each growth came between steps, none at a try that put phi > 0 on a
  // patch's edge (measured: 2 of 2, both cells shrinking again later).
  EXPECT_GE(early, 1) << "no cell stretched near its edge: the test does not test the growth";
  EXPECT_EQ(early, grew);
  const auto a = cellfield::io::read_checkpoint((base / "whole" / "checkpoint.h5").string());
  EXPECT_NEAR(a.time, 1.0, 1e-12);
  ASSERT_EQ(a.reals.at("phi").size(), std::size_t(4) * 54 * 54);
  for (long long L : a.ints.at("patch_side")) EXPECT_TRUE(L == 42 || L == 54) << L;

  // Stopped at t = 0.6, which the frames' 12 x 0.05 = 0.6000000000000001 is
  // not: the run lands on the frame time, so the resumed run takes the same steps.
  ASSERT_EQ(run("split", "--threads 1 --quiet --set run.t_end=0.6").code, 0);
  ASSERT_EQ(run("split", "--threads 1 --quiet --resume").code, 0);
  const auto b = cellfield::io::read_checkpoint((base / "split" / "checkpoint.h5").string());
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "the resumed run differs from the uninterrupted one";
  EXPECT_TRUE(a.ints == b.ints);
  ASSERT_EQ(run("two", "--threads 2 --quiet").code, 0);
  const auto c = cellfield::io::read_checkpoint((base / "two" / "checkpoint.h5").string());
  EXPECT_TRUE(a.reals == c.reals) << "2 threads differ from 1";
  EXPECT_TRUE(a.ints == c.ints);
}

// Grown patches shrink back (numerics.shrink_patch, the default) once every
// cell fits the size asked for with a tenth of it to spare: here a run on
// 96-point patches resumed with numerics.patch_size = 80 keeps them at first
// (as after a growth) and shrinks them at its first output time. The result
// is bit for bit that of resuming with 80 points at once (numerics.grow_patch
// = false, which crops on resume); the trajectory keeps 96-point frames, the
// earlier ones unchanged, the later ones padded with the far field. With
// numerics.shrink_patch = false the patches stay grown.
TEST(Crash, GrownPatchesShrinkBackOnceEveryCellFits) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string();
  std::ofstream(cfg) << "[run]\nt_end = 0.1\n[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 96\n"
                        "[init]\nn_cells = 9\npacking = 0.6\nrelax_time = 0.0\n[physics]\nv0 = 1.0\n"
                        "[output]\ndt = 0.05\ncheckpoint_dt = 10.0\n";
  auto run = [&](const std::string& out, const std::string& extra) {
    return cellfield::test::run_cli("run " + cfg + " --out " + (base / out).string() + " --quiet --threads 1 " + extra);
  };
  ASSERT_EQ(run("shrunk", "").code, 0);
  for (const char* copy : {"cropped", "kept"}) fs::copy(base / "shrunk", base / copy, fs::copy_options::recursive);
  std::vector<std::vector<float>> before;
  {
    cellfield::io::TrajectoryReader r((base / "shrunk" / "trajectory.h5").string());
    ASSERT_EQ(r.n_frames(), 3);
    for (int k = 0; k < 3; ++k) before.push_back(r.read(k).cells[4].phi);
  }
  const std::string more = "--resume --set run.t_end=0.2 --set numerics.patch_size=80 ";
  const auto shrunk = run("shrunk", more);
  ASSERT_EQ(shrunk.code, 0) << shrunk.output;
  EXPECT_NE(shrunk.output.find("patches have 96 points, more than numerics.patch_size = 80: kept"), std::string::npos)
      << shrunk.output;
  EXPECT_NE(shrunk.output.find("every patch shrinks from 96 to 80 points (numerics.shrink_patch) and the run goes on "
                               "at t = 0.1"),
            std::string::npos)
      << shrunk.output;
  // The restart appends to the open trajectory (its frames are not copied into a new file).
  EXPECT_NE(shrunk.output.find("the trajectory stays open (3 frames kept in 96-point patches)"), std::string::npos)
      << shrunk.output;
  ASSERT_EQ(run("cropped", more + "--set numerics.grow_patch=false").code, 0);
  const auto kept = run("kept", more + "--set numerics.shrink_patch=false");
  ASSERT_EQ(kept.code, 0) << kept.output;
  EXPECT_EQ(kept.output.find("shrinks"), std::string::npos) << kept.output;

  const auto a = cellfield::io::read_checkpoint((base / "shrunk" / "checkpoint.h5").string());
  const auto b = cellfield::io::read_checkpoint((base / "cropped" / "checkpoint.h5").string());
  const auto c = cellfield::io::read_checkpoint((base / "kept" / "checkpoint.h5").string());
  EXPECT_NEAR(a.time, 0.2, 1e-12);
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(a.reals == b.reals) << "shrinking in the run differs from resuming with the smaller patches";
  EXPECT_EQ(a.reals.at("phi").size(), std::size_t(9) * 80 * 80);
  EXPECT_EQ(c.reals.at("phi").size(), std::size_t(9) * 96 * 96);

  cellfield::io::TrajectoryReader ra((base / "shrunk" / "trajectory.h5").string());
  cellfield::io::TrajectoryReader rb((base / "cropped" / "trajectory.h5").string());
  EXPECT_EQ(ra.layout().patch_size, 96);
  ASSERT_EQ(ra.n_frames(), 5);
  ASSERT_EQ(rb.n_frames(), 5);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(ra.read(k).cells[4].phi == before[std::size_t(k)]) << "frame " << k;
  for (int k = 0; k < 5; ++k) {
    const auto fa = ra.read(k), fb = rb.read(k);
    for (std::size_t i = 0; i < fa.cells.size(); ++i) {
      ASSERT_EQ(fa.cells[i].patch.w, 96);
      ASSERT_TRUE(fa.cells[i].phi == fb.cells[i].phi) << "frame " << k << " cell " << i;
    }
  }
  // The padding of a frame written on 80-point patches is the far field: the
  // outer 8-point ring holds one value per cell, the cell's far field (-1 to
  // within the fraction of phi the conserved dynamics pushes out).
  const auto last = ra.read(4).cells[4];
  const float far = last.phi[0];
  EXPECT_LT(std::abs(far + 1.0f), 0.01f);
  for (int q = 0; q < 96; ++q) {
    EXPECT_EQ(last.phi[std::size_t(q)], far);
    EXPECT_EQ(last.phi[std::size_t(95) * 96 + std::size_t(q)], far);
  }
}

// A cell whose region phi > 0 comes apart is noted and counted
// (docs/numerics.md, "A cell in pieces"). The dynamics do not pinch a cell
// through in a test's time, so the run's checkpoint gets cell 0 a second,
// small disc on its patch (phi and its history alike; without the area
// constraint, which would squeeze the added area out at once), and the
// resumed run must find it at its frames until the small piece has drained
// into the cell, and then note the cell whole again; cell 1 stays whole.
TEST(Crash, ACellInTwoPiecesIsNotedAndCountedAtEveryFrame) {
  const cellfield::synth::TempDir dir;
  const fs::path& base = dir.path();
  const std::string cfg = (base / "cfg.toml").string(), cells = (base / "cells.csv").string();
  std::ofstream(cells) << "x,y,r\n4,8,2.5\n12,8,2.5\n";
  std::ofstream(cfg) << "[run]\nt_end = 0.1\n[domain]\nlx = 16.0\nly = 16.0\n[numerics]\npatch_size = 96\n"
                        "[init]\nn_cells = 2\nmethod = \"file\"\nfile = \""
                     << cells << "\"\nrelax_time = 0.0\n[physics]\nv0 = 0.5\nAr = 0.0\n[output]\ndt = 0.05\n";
  const std::string out = (base / "o").string();
  const auto first = cellfield::test::run_cli("run " + cfg + " --out " + out + " --threads 1");
  ASSERT_EQ(first.code, 0) << first.output;
  EXPECT_EQ(first.output.find("pieces"), std::string::npos) << first.output;

  const std::string ckpt = out + "/checkpoint.h5";
  auto cp = cellfield::io::read_checkpoint(ckpt);
  const int L = 96;
  const double h = 16.0 / std::ceil(16.0 / 0.15), eps = 0.15;
  // The patch is centred on the cell (radius 2.5): a disc of radius 1.5, 5
  // above its centre, a gap of 1 from it, on its side away from cell 1.
  for (const char* name : {"phi", "phi_prev", "phi_prev2"}) {
    auto& v = cp.reals.at(name);
    ASSERT_EQ(v.size(), std::size_t(2) * L * L);
    for (int b = 0; b < L; ++b)
      for (int a = 0; a < L; ++a) {
        const double r = std::hypot((a - L / 2) * h, (b - L / 2) * h - 5.0);
        double& x = v[std::size_t(b) * L + a];
        x = std::max(x, std::tanh((1.5 - r) / (std::sqrt(2.0) * eps)));
      }
  }
  cellfield::io::write_checkpoint(ckpt, cp);
  const auto resumed =
      cellfield::test::run_cli("run " + cfg + " --out " + out + " --threads 1 --resume --set run.t_end=0.6");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  // Noted from the state the resumed run starts from, not as newly come apart
  // at its first frame.
  EXPECT_NE(resumed.output.find("t = 0.1: cell 0 is in 2 pieces at the start of this run"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(resumed.output.find("t = 0.15: cell 0 is in 2 pieces"), std::string::npos) << resumed.output;
  EXPECT_EQ(resumed.output.find("cell 1 is in"), std::string::npos) << resumed.output;
  EXPECT_NE(resumed.output.find("no cell came apart (1 in pieces at the start); 0 in pieces at the last frame"),
            std::string::npos)
      << resumed.output;
  // The frames' solver statistic: 0 before the change, 1 from the first frame
  // after it until the cell is whole, then 0, and the note names that frame.
  cellfield::io::TrajectoryReader r(out + "/trajectory.h5");
  ASSERT_EQ(r.n_frames(), 13);
  int whole_again = -1;
  for (int k = 0; k < r.n_frames(); ++k) {
    const double n = r.read(k).solver.at("cells_in_pieces");
    if (k < 3 || whole_again >= 0) {
      EXPECT_EQ(n, 0.0) << "frame " << k;
    } else if (k == 3) {
      EXPECT_EQ(n, 1.0) << "frame " << k;
    } else if (n == 0.0) {
      whole_again = k;
    } else {
      EXPECT_EQ(n, 1.0) << "frame " << k;
    }
  }
  ASSERT_GT(whole_again, 3) << "the small piece did not drain within t = 0.6";
  EXPECT_NE(resumed.output.find(fmt::format("t = {:.6g}: cell 0 is in one piece again", 0.05 * whole_again)),
            std::string::npos)
      << resumed.output;
}
