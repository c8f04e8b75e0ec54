// The command line end to end: bad configurations give one clear message and
// exit code 2; a killed run leaves a readable trajectory.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cellfield/io/trajectory.hpp"
#include "e2e/run_cli.hpp"

namespace fs = std::filesystem;

namespace {
using Result = cellfield::test::CliResult;
Result run(const std::string& args) { return cellfield::test::run_cli(args); }
std::string write_config(const std::string& name, const std::string& text) {
  const auto path = (fs::temp_directory_path() / (std::to_string(getpid()) + "_" + name)).string();
  std::ofstream(path) << text;
  return path;
}
const char* kSmall =
    "[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\nn_cells = 9\npacking = 0.6\n"
    "relax_time = 0.0\n[physics]\nv0 = 1.0\n";
}  // namespace

TEST(Cli, UnknownKey) {
  const auto cfg = write_config("cf_unknown.toml", "[physics]\nCaa = 0.1\n");
  const auto r = run("run " + cfg + " --out /tmp/cf_cli_x");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown key 'physics.Caa'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(cfg), std::string::npos) << r.output;
}

TEST(Cli, WrongType) {
  const auto cfg = write_config("cf_type.toml", "[init]\nn_cells = 2.5\n");
  const auto r = run("run " + cfg + " --out /tmp/cf_cli_x");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("'init.n_cells' must be a integer"), std::string::npos) << r.output;
}

TEST(Cli, OutOfRange) {
  const auto r = run("run --set physics.eps=-0.1 --out /tmp/cf_cli_x");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("'physics.eps'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
}

TEST(Cli, MissingFile) {
  const auto r = run("run /nonexistent/config.toml --out /tmp/cf_cli_x");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/config.toml: cannot open"), std::string::npos) << r.output;
}

TEST(Cli, ImpossibleCombination) {
  const auto r = run("run --set numerics.patch_size=16 --out /tmp/cf_cli_x");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("numerics.patch_size"), std::string::npos) << r.output;
}

TEST(Cli, HelpParamsListsEveryKeyWithUnits) {
  const auto r = run("run --help-params");
  EXPECT_EQ(r.code, 0);
  for (const char* k : {"physics.Ca", "physics.In", "numerics.h", "numerics.tau", "random.D_r", "init.packing"})
    EXPECT_NE(r.output.find(k), std::string::npos) << k;
  EXPECT_NE(r.output.find("[length]"), std::string::npos);
}

TEST(Cli, KilledRunLeavesReadableTrajectory) {
  const auto cfg = write_config("cf_kill.toml", kSmall);
  const fs::path out = fs::temp_directory_path() / ("cf_cli_kill_" + std::to_string(getpid()));
  fs::remove_all(out);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string();
    execl(CELLFIELD_EXE, CELLFIELD_EXE, "run", cfg.c_str(), "--out", o.c_str(), "--quiet", "--set", "run.t_end=1000",
          "--set", "output.dt=0.2", (char*)nullptr);
    _exit(127);
  }
  // Wait until a few frames exist, then kill without warning.
  const auto traj = (out / "trajectory.h5").string();
  int frames_seen = 0;
  for (int i = 0; i < 600 && frames_seen < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    try {
      if (fs::exists(traj)) frames_seen = cellfield::io::TrajectoryReader(traj).n_frames();
    } catch (...) {
    }
  }
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_GE(frames_seen, 3) << "the run never wrote 3 frames";
  cellfield::io::TrajectoryReader r(traj);
  EXPECT_GE(r.n_frames(), frames_seen);
  for (int k = 0; k < r.n_frames(); ++k) {
    const auto f = r.read(k);
    EXPECT_EQ(f.cells.size(), 9u);
    EXPECT_NEAR(f.time, 0.2 * k, 1e-9);
    for (float v : f.cells[0].phi) ASSERT_TRUE(std::isfinite(v));
  }
  fs::remove_all(out);
}

TEST(Cli, BlowUpStopsWithStepAndCellAndKeepsFrames) {
  // The stabilized scheme at v0 tau / h = 6.7 grid spacings per step: its
  // explicit advection explodes.
  const fs::path out = fs::temp_directory_path() / ("cf_cli_blowup_" + std::to_string(getpid()));
  fs::remove_all(out);
  const auto r = run("run --quiet --out " + out.string() +
                     " --set domain.lx=24 --set domain.ly=24 --set numerics.patch_size=96 --set init.n_cells=9"
                     " --set init.packing=0.8 --set init.relax_time=0 --set numerics.tau=0.01 --set run.t_end=2"
                     " --set output.dt=0.01 --set physics.v0=100 --set numerics.scheme='\"stabilized\"'");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("blow-up at step 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("in cell"), std::string::npos) << r.output;
  // The frame written before the failing step is still there.
  cellfield::io::TrajectoryReader traj((out / "trajectory.h5").string());
  EXPECT_EQ(traj.n_frames(), 1);
  fs::remove_all(out);
}

TEST(Cli, FreshRunRefusesToOverwriteATrajectory) {
  const fs::path out = fs::temp_directory_path() / ("cf_cli_overwrite_" + std::to_string(getpid()));
  fs::remove_all(out);
  const std::string args = "run --quiet --out " + out.string() +
                           " --set domain.lx=24 --set domain.ly=24 --set numerics.patch_size=64 --set init.n_cells=9"
                           " --set init.packing=0.4 --set init.relax_time=0 --set run.t_end=0.01 --set output.dt=0.01";
  ASSERT_EQ(run(args).code, 0);
  const auto size = fs::file_size(out / "trajectory.h5");
  const auto again = run(args);
  EXPECT_EQ(again.code, 2) << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  EXPECT_EQ(fs::file_size(out / "trajectory.h5"), size);  // untouched
  EXPECT_EQ(run(args + " --force").code, 0);
  fs::remove_all(out);
}
