// `cellfield sweep` end to end on tiny runs: the command list for external
// schedulers, a complete sweep (runs, analysis, sweep.csv), skipping finished
// runs, continuing a killed sweep with --resume, and errors in the sweep file.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cellfield/io/table.hpp"
#include "cellfield/io/trajectory.hpp"
#include "temp_dir.hpp"
#include "e2e/run_cli.hpp"

namespace fs = std::filesystem;
using cellfield::synth::TempDir;

namespace {

using Result = cellfield::test::CliResult;
Result run(const std::string& args) { return cellfield::test::run_cli(args); }

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  for (std::string l; std::getline(is, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

// A tiny base config and a 2 x 2 sweep over it.
std::string write_sweep(const TempDir& tmp, double t_end, const std::string& axes) {
  std::ofstream(tmp.file("base.toml"))
      << "[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\nn_cells = 9\n"
         "packing = 0.6\nrelax_time = 0.0\n[physics]\nv0 = 1.0\n";
  const std::string path = tmp.file("sweep.toml");
  std::ofstream(path) << "base = \"base.toml\"\nset = [\"run.t_end=" << t_end
                      << "\", \"output.dt=0.25\", \"output.checkpoint_dt=0.25\"]\nthreads = 1\n"
                      << axes;
  return path;
}

const char* kAxes2x2 =
    "[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5, 1.0]\n"
    "[[axis]]\nkey = \"random.D_r\"\nvalues = [0.1, 0.2]\n";

}  // namespace

TEST(Sweep, PrintCommandsListsUnfinishedRuns) {
  TempDir tmp;
  const std::string sweep = write_sweep(tmp, 0.25, kAxes2x2);
  const std::string out = tmp.file("out");
  const auto r = run("sweep " + sweep + " --out " + out + " --print-commands");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto cmds = lines(r.output);
  ASSERT_EQ(cmds.size(), 4u) << r.output;
  EXPECT_EQ(cmds[0].rfind(std::string(CELLFIELD_EXE) + " run ", 0), 0u) << cmds[0];
  EXPECT_NE(cmds[0].find("--out " + out + "/runs/v0=0.5_D_r=0.1"), std::string::npos) << cmds[0];
  EXPECT_NE(cmds[0].find("--set physics.v0=0.5 --set random.D_r=0.1"), std::string::npos) << cmds[0];
  EXPECT_NE(cmds[3].find("runs/v0=1_D_r=0.2"), std::string::npos) << cmds[3];
  EXPECT_NE(cmds[3].find("--threads 1"), std::string::npos) << cmds[3];
  EXPECT_EQ(cmds[0].find("--resume"), std::string::npos);
  EXPECT_FALSE(fs::exists(out + "/runs")) << "--print-commands runs nothing";

  // Run one line as a scheduler would; the list then omits it.
  ASSERT_EQ(std::system((cmds[1] + " >/dev/null 2>&1").c_str()), 0) << cmds[1];
  const auto again = lines(run("sweep " + sweep + " --out " + out + " --print-commands").output);
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(again[0], cmds[0]);
  EXPECT_EQ(again[1], cmds[2]);
}

TEST(Sweep, RunsAnalysesAndSkipsFinishedRuns) {
  TempDir tmp;
  const std::string sweep = write_sweep(tmp, 0.5, kAxes2x2);
  const std::string out = tmp.file("out");
  const auto r = run("sweep " + sweep + " --out " + out + " --jobs 2 --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = out + "/sweep.csv";
  ASSERT_TRUE(fs::exists(csv)) << r.output;
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  for (const char* col :
       {"name", "physics.v0", "random.D_r", "status", "mu", "phase", "mean_q", "k_gamma", "rosette_ratio"})
    EXPECT_NE(header.find(col), std::string::npos) << col << " in " << header;
  int rows = 0;
  for (std::string l; std::getline(in, l);) {
    ++rows;
    EXPECT_NE(l.find(",ok,"), std::string::npos) << l;
    EXPECT_TRUE(l.find(",liquid,") != std::string::npos || l.find(",solid,") != std::string::npos) << l;
  }
  EXPECT_EQ(rows, 4);
  const fs::path run0 = fs::path(out) / "runs" / "v0=0.5_D_r=0.1";
  EXPECT_TRUE(fs::exists(run0 / "cells" / "summary.json"));
  EXPECT_EQ(cellfield::io::TrajectoryReader((run0 / "trajectory.h5").string()).n_frames(), 3);

  // Everything finished: the second call runs and analyses nothing.
  const auto t0 = fs::last_write_time(run0 / "trajectory.h5");
  const auto s0 = fs::last_write_time(run0 / "cells" / "summary.json");
  const auto r2 = run("sweep " + sweep + " --out " + out + " --no-figures");
  ASSERT_EQ(r2.code, 0) << r2.output;
  EXPECT_NE(r2.output.find("4 runs, 4 finished, 0 to run"), std::string::npos) << r2.output;
  EXPECT_EQ(fs::last_write_time(run0 / "trajectory.h5"), t0);
  EXPECT_EQ(fs::last_write_time(run0 / "cells" / "summary.json"), s0);
  EXPECT_TRUE(run("sweep " + sweep + " --out " + out + " --print-commands").output.empty());
}

TEST(Sweep, KilledSweepContinuesWithResume) {
  TempDir tmp;
  const std::string sweep = write_sweep(tmp, 3.0, "[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5]\n");
  const std::string out = tmp.file("out");
  const fs::path rdir = fs::path(out) / "runs" / "v0=0.5";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    freopen("/dev/null", "w", stdout);
    freopen("/dev/null", "w", stderr);
    execl(CELLFIELD_EXE, CELLFIELD_EXE, "sweep", sweep.c_str(), "--out", out.c_str(), "--no-figures", (char*)nullptr);
    _exit(127);
  }
  // Kill the sweep (SIGKILL: no clean-up) once the run has a checkpoint.
  const auto start = std::chrono::steady_clock::now();
  int st = 0;
  while (!fs::exists(rdir / "checkpoint.h5") && std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    ASSERT_EQ(waitpid(pid, &st, WNOHANG), 0) << "the sweep ended before its first checkpoint";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(fs::exists(rdir / "checkpoint.h5"));
  kill(pid, SIGKILL);
  waitpid(pid, &st, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the child dies with it
  const auto cp = cellfield::io::read_checkpoint((rdir / "checkpoint.h5").string());
  ASSERT_LT(cp.time, 3.0) << "the run finished before the kill; lengthen it";

  const auto r = run("sweep " + sweep + " --out " + out + " --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("run v0=0.5: resume from t = "), std::string::npos) << r.output;
  const auto done = cellfield::io::read_checkpoint((rdir / "checkpoint.h5").string());
  EXPECT_NEAR(done.time, 3.0, 1e-9);
  EXPECT_EQ(cellfield::io::TrajectoryReader((rdir / "trajectory.h5").string()).n_frames(), 13);
  EXPECT_TRUE(fs::exists(fs::path(out) / "sweep.csv"));
}

TEST(Sweep, ErrorsInTheSweepFileNameTheKey) {
  TempDir tmp;
  const auto bad_axis = run("sweep " + write_sweep(tmp, 0.25, "[[axis]]\nkey = \"physics.Caa\"\nvalues = [1.0]\n") +
                            " --out " + tmp.file("o1") + " --print-commands");
  EXPECT_EQ(bad_axis.code, 2) << bad_axis.output;
  EXPECT_NE(bad_axis.output.find("unknown key 'physics.Caa'"), std::string::npos) << bad_axis.output;

  const auto bad_key =
      run("sweep " + write_sweep(tmp, 0.25, std::string("jobz = 2\n") + kAxes2x2) + " --out " + tmp.file("o2"));
  EXPECT_EQ(bad_key.code, 2) << bad_key.output;
  EXPECT_NE(bad_key.output.find("unknown key 'jobz'"), std::string::npos) << bad_key.output;

  const auto no_axis = run("sweep " + write_sweep(tmp, 0.25, "") + " --out " + tmp.file("o3"));
  EXPECT_EQ(no_axis.code, 2) << no_axis.output;
  EXPECT_NE(no_axis.output.find("no [[axis]]"), std::string::npos) << no_axis.output;

  const auto range = run("sweep " + write_sweep(tmp, 0.25, "[[axis]]\nkey = \"physics.eps\"\nvalues = [-1.0]\n") +
                         " --out " + tmp.file("o4"));
  EXPECT_EQ(range.code, 2) << range.output;
  EXPECT_NE(range.output.find("'physics.eps'"), std::string::npos) << range.output;
}

TEST(Sweep, RefusesARunMadeWithOtherParameters) {
  TempDir tmp;
  const std::string out = tmp.file("out");
  ASSERT_EQ(run("sweep " + write_sweep(tmp, 0.25, "[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5]\n") + " --out " +
                out + " --no-analysis")
                .code,
            0);
  // The same run name, another fixed parameter.
  std::ofstream(tmp.file("sweep.toml"), std::ios::app) << "";
  std::string text;
  {
    std::ifstream in(tmp.file("sweep.toml"));
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  text.replace(text.find("output.dt=0.25"), 14, "output.dt=0.125");
  std::ofstream(tmp.file("sweep.toml")) << text;
  const auto r = run("sweep " + tmp.file("sweep.toml") + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("output.dt"), std::string::npos) << r.output;
}

// An analysis that exits non-zero marks its run `analysis_failed` and makes
// the sweep fail, even where a summary.json of an earlier pass is still on
// disk (it belongs to another trajectory and is not read).
TEST(Sweep, FailedAnalysisIsReportedNotReplacedByAnOldSummary) {
  TempDir tmp;
  const std::string axis = "[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5]\n";
  const std::string out = tmp.file("out");
  ASSERT_EQ(run("sweep " + write_sweep(tmp, 0.25, axis) + " --out " + out + " --no-figures").code, 0);
  const fs::path rdir = fs::path(out) / "runs" / "v0=0.5";
  ASSERT_TRUE(fs::exists(rdir / "cells" / "summary.json"));
  // The trajectory is now newer than its summary, and the analysis is given a bad option.
  fs::last_write_time(rdir / "trajectory.h5",
                      fs::last_write_time(rdir / "cells" / "summary.json") + std::chrono::seconds(5));
  const auto r = run("sweep " + write_sweep(tmp, 0.25, axis + "[analysis]\nargs = [\"--pixel-size\", \"-1\"]\n") +
                     " --out " + out + " --no-figures");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("analyze v0=0.5 FAILED with exit code "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 of 1 runs failed"), std::string::npos) << r.output;
  std::ifstream in(fs::path(out) / "sweep.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  auto field = [](const std::string& line, std::size_t k) {
    std::stringstream ss(line);
    std::string f;
    for (std::size_t i = 0; i <= k; ++i) std::getline(ss, f, ',');
    return f;
  };
  auto col = [&](const std::string& name) {
    for (std::size_t k = 0;; ++k) {
      const std::string f = field(header, k);
      if (f == name) return field(row, k);
      if (f.empty()) return std::string("(no column ") + name + ")";
    }
  };
  EXPECT_EQ(col("status"), "analysis_failed") << row;
  EXPECT_EQ(col("mu"), "nan") << row;
  EXPECT_NE(col("defect_density"), "nan") << row;  // the defect analysis is up to date and used
}

// Keys that no run uses are named; --strict refuses them before anything runs.
TEST(Sweep, KeysUnusedInEveryRunAreReported) {
  TempDir tmp;
  const std::string sweep =
      write_sweep(tmp, 0.25,
                  "[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5, 1.0]\n[[axis]]\nkey = \"polar.Pa\"\n"
                  "values = [1.0]\n");
  const auto r = run("sweep " + sweep + " --out " + tmp.file("o") + " --print-commands --strict");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set polar.Pa: key 'polar.Pa' (it applies only when model.name is \"polar\" (it is "
                          "\"random\")) is not used (--strict)"),
            std::string::npos)
      << r.output;
  const auto w = run("sweep " + sweep + " --out " + tmp.file("o") + " --print-commands");
  EXPECT_EQ(w.code, 0) << w.output;
  EXPECT_NE(w.output.find("warning: --set polar.Pa: key 'polar.Pa' is not used"), std::string::npos) << w.output;
  // An axis over model.name: polar.Pa is used in one run, so it is not reported.
  const auto m = run("sweep " +
                     write_sweep(tmp, 0.25,
                                 "[[axis]]\nkey = \"model.name\"\nvalues = [\"random\", \"polar\"]\n"
                                 "[[axis]]\nkey = \"polar.Pa\"\nvalues = [1.0]\n") +
                     " --out " + tmp.file("o2") + " --print-commands --strict");
  EXPECT_EQ(m.code, 0) << m.output;
}
