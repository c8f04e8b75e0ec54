// `cellfield sweep SWEEP.toml --out DIR`: a grid of parameter values run as
// child `cellfield run` processes (bounded parallelism), resumable, then
// analysed with `cellfield analyze cells` into DIR/sweep.csv and a phase
// diagram (docs/sweeps.md). The sweep file's parsing and expansion are
// io::parse_sweep / io::expand_sweep; the rule of resuming is
// solver::resume_difference, the same as `run --resume`'s.
//
// Resumability rests on the run's own checkpoints: a run whose checkpoint is at
// its final step is finished and skipped; one with an earlier checkpoint is
// continued with `cellfield run --resume`; one without starts afresh. Children
// die with the sweep (PR_SET_PDEATHSIG), so a killed sweep leaves no orphan
// writing into DIR and the next invocation continues where it stopped.
#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/folder_lock.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/io/sweep.hpp"
#include "cellfield/io/table.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/config.hpp"
#include "cli_checks.hpp"
#include "plot.hpp"
#include "sweep.hpp"

namespace cellfield::apps {

namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string file;
  std::string out;
  int jobs = 0;
  int threads = 0;
  bool print_commands = false;
  bool no_analysis = false;
  bool no_figures = false;
  bool strict = false;
};

using io::SweepRun;
using io::SweepSpec;

enum class RunState { fresh, partial, finished };

struct RunStatus {
  RunState state = RunState::fresh;
  double time = 0;  // of the checkpoint
};

// A run is finished when its checkpoint is at its final time. A checkpoint made
// with other parameters (the sweep file was edited) is an error, not a resume.
RunStatus run_status(const SweepRun& r, const fs::path& dir) {
  RunStatus st;
  const fs::path ckpt = dir / "checkpoint.h5";
  if (!fs::exists(ckpt) || !fs::exists(dir / "trajectory.h5")) return st;
  const io::Checkpoint cp = io::read_checkpoint(ckpt.string());
  const solver::ParamDifference d = solver::resume_difference(r.params, cp.params_toml, ckpt.string());
  if (!d.key.empty())
    throw Error(fmt::format("{}: made with {} = {}, the sweep now asks for {}; remove the folder or use another --out",
                            dir.string(), d.key, d.saved, d.now));
  // The implicit scheme's steps vary, so a run is done by its time.
  const double t_end = r.params.real("run.t_end");
  st.time = cp.time;
  st.state = cp.time >= t_end * (1 - 1e-9) - 1e-12 ? RunState::finished : RunState::partial;
  return st;
}

std::string join_command(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + shell_quote(a);
  return s;
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("sweep: cannot find the cellfield executable (/proc/self/exe)", ExitCode::internal);
  return p.string();
}

std::vector<std::string> run_command(const std::string& exe, const SweepSpec& s, const SweepRun& r, const fs::path& dir,
                                     int threads, bool resume) {
  // Under a launcher (e.g. mpirun -np 4) the run is its last arguments.
  std::vector<std::string> argv = s.launcher;
  argv.insert(argv.end(), {exe, "run"});
  if (!s.base.empty()) argv.push_back(s.base.string());
  argv.insert(argv.end(), {"--out", dir.string()});
  for (const auto& o : r.overrides) argv.insert(argv.end(), {"--set", o});
  argv.insert(argv.end(), {"--threads", std::to_string(threads), "--quiet"});
  // A run without a checkpoint starts again from scratch: its old output goes.
  argv.push_back(resume ? "--resume" : "--force");
  return argv;
}

// --- a small process pool ---------------------------------------------------

volatile sig_atomic_t g_interrupted = 0;
extern "C" void on_signal(int) { g_interrupted = 1; }

struct Task {
  std::string label;  // for messages
  std::vector<std::string> argv;
  fs::path log;
  int threads = 1;  // OMP_NUM_THREADS of the child
};

pid_t spawn(const Task& t) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error(fmt::format("sweep: fork failed: {}", std::strerror(errno)), ExitCode::runtime);
  if (pid > 0) return pid;
  // Child: die with the sweep; output to the task's log.
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != parent) _exit(127);
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  const int fd = open(t.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
  }
  setenv("OMP_NUM_THREADS", std::to_string(t.threads).c_str(), 1);
  std::vector<char*> argv;
  for (const auto& a : t.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execvp(argv[0], argv.data());  // a launcher is found on the PATH
  std::fprintf(stderr, "exec %s failed: %s\n", argv[0], std::strerror(errno));
  _exit(127);
}

// Runs the tasks, at most `jobs` at a time; returns each one's exit status
// (0 = success). On SIGINT / SIGTERM the children are stopped and Error thrown.
std::vector<int> run_pool(const std::vector<Task>& tasks, int jobs) {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: waitpid returns on a signal
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  std::vector<int> status(tasks.size(), -1);
  std::map<pid_t, std::size_t> running;
  std::map<pid_t, std::chrono::steady_clock::time_point> started;
  std::size_t next = 0;
  while (next < tasks.size() || !running.empty()) {
    while (!g_interrupted && next < tasks.size() && int(running.size()) < jobs) {
      const pid_t pid = spawn(tasks[next]);
      running[pid] = next;
      started[pid] = std::chrono::steady_clock::now();
      ++next;
    }
    if (g_interrupted) break;
    int st = 0;
    const pid_t pid = waitpid(-1, &st, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Task& t = tasks[it->second];
    const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    status[it->second] = code;
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - started[pid]).count();
    if (code == 0)
      std::cerr << fmt::format("sweep: {} done ({:.1f} s)\n", t.label, sec);
    else
      std::cerr << fmt::format("sweep: {} FAILED with exit code {} (see {})\n", t.label, code, t.log.string());
    running.erase(it);
  }
  if (g_interrupted) {
    for (const auto& [pid, i] : running) kill(pid, SIGTERM);
    for (const auto& [pid, i] : running) waitpid(pid, nullptr, 0);
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (g_interrupted) throw Error("sweep: interrupted; run the same command again to continue", ExitCode::runtime);
  return status;
}

// --- results ----------------------------------------------------------------

double json_number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : io::kNaN;
}

io::TableValue table_value(const io::ParamValue& v) {
  if (std::holds_alternative<double>(v)) return std::get<double>(v);
  if (std::holds_alternative<long>(v)) return std::int64_t(std::get<long>(v));
  if (std::holds_alternative<bool>(v)) return std::int64_t(std::get<bool>(v));
  return std::get<std::string>(v);
}

void make_figure(const fs::path& out) { run_plot_script("sweep", out.string(), "sweep.csv is complete"); }

void run(const SweepArgs& a) {
  const SweepSpec spec = io::parse_sweep(a.file);
  const std::vector<SweepRun> runs =
      io::expand_sweep(spec, solver::solver_parameters(), [](const io::Params& p) { solver::SimConfig::from(p); });
  io::report_unused(io::unused_in_every_run(runs), spec.file.string(), a.strict);
  const int threads = a.threads > 0 ? a.threads : spec.threads;
  const int hw = std::max(1, int(std::thread::hardware_concurrency()));
  const int jobs = a.jobs > 0 ? a.jobs : spec.jobs > 0 ? spec.jobs : std::max(1, hw / threads);
  const fs::path out = fs::absolute(a.out);
  const std::string exe = self_exe();

  // One sweep per folder (the runs lock their own folders below it);
  // --print-commands only reads.
  std::unique_ptr<io::FolderLock> lock;
  if (!a.print_commands) lock = std::make_unique<io::FolderLock>(out.string(), "sweep");

  std::vector<RunStatus> status;
  for (const SweepRun& r : runs) status.push_back(run_status(r, out / "runs" / r.name));

  if (a.print_commands) {
    // The commands the sweep would run now: finished runs are left out,
    // interrupted ones resume. Rerun --print-commands after a partial pass.
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (status[i].state == RunState::finished) continue;
      std::cout << join_command(run_command(exe, spec, runs[i], out / "runs" / runs[i].name, threads,
                                            status[i].state == RunState::partial))
                << "\n";
    }
    return;
  }

  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw Error(fmt::format("cannot create output folder '{}'", out.string()), ExitCode::runtime);
  {
    nlohmann::json j;
    j["schema"] = "cellfield.sweep/1";
    j["sweep_file"] = fs::absolute(spec.file).string();
    j["base"] = spec.base.string();
    j["set"] = spec.set;
    j["axes"] = nlohmann::json::array();
    const auto reg = solver::solver_parameters();
    for (const io::SweepAxis& ax : spec.axes) {
      std::vector<std::string> vals;
      for (const auto& v : ax.values) vals.push_back(io::format_value(v));
      const io::ParamSpec* ps = reg.find(ax.key);
      j["axes"].push_back({{"key", ax.key}, {"unit", ps ? ps->unit : ""}, {"values", vals}});
    }
    j["runs"] = nlohmann::json::array();
    for (const SweepRun& r : runs) j["runs"].push_back({{"name", r.name}, {"overrides", r.overrides}});
    io::write_json(j, (out / "sweep.json").string());
  }

  std::vector<Task> tasks;
  std::vector<std::size_t> task_run;
  int n_finished = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const fs::path dir = out / "runs" / runs[i].name;
    if (status[i].state == RunState::finished) {
      ++n_finished;
      continue;
    }
    fs::create_directories(dir, ec);
    const bool resume = status[i].state == RunState::partial;
    std::cerr << fmt::format("sweep: run {}: {}\n", runs[i].name,
                             resume ? fmt::format("resume from t = {}", status[i].time) : "start");
    tasks.push_back(
        {"run " + runs[i].name, run_command(exe, spec, runs[i], dir, threads, resume), dir / "run.log", threads});
    task_run.push_back(i);
  }
  std::cerr << fmt::format("sweep: {} runs, {} finished, {} to run ({} at a time, {} thread(s) each)\n", runs.size(),
                           n_finished, tasks.size(), jobs, threads);
  std::vector<bool> ok(runs.size(), true);
  const std::vector<int> codes = run_pool(tasks, jobs);
  for (std::size_t t = 0; t < tasks.size(); ++t) ok[task_run[t]] = codes[t] == 0;
  if (a.no_analysis) return;

  // The analyses (cells, and defects for defect density and creation rate
  // against the swept parameters) of every finished run whose summary is
  // missing or older than its trajectory, each on its own.
  tasks.clear();
  struct AnalysisTask {
    std::size_t run;
    bool defects;
  };
  std::vector<AnalysisTask> which;
  auto stale = [](const fs::path& summary, const fs::path& traj) {
    return !fs::exists(summary) || fs::last_write_time(summary) < fs::last_write_time(traj);
  };
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!ok[i]) continue;
    const fs::path dir = out / "runs" / runs[i].name;
    const fs::path traj = dir / "trajectory.h5";
    if (stale(dir / "cells" / "summary.json", traj)) {
      std::vector<std::string> argv = {
          exe, "analyze", "cells", traj.string(), "--out", (dir / "cells").string(), "--no-figures"};
      argv.insert(argv.end(), spec.analysis_args.begin(), spec.analysis_args.end());
      tasks.push_back({"analyze " + runs[i].name, argv, dir / "analyze.log", threads});
      which.push_back({i, false});
    }
    if (stale(dir / "defects" / "summary.json", traj)) {
      tasks.push_back({"analyze defects " + runs[i].name,
                       {exe, "analyze", "defects", traj.string(), "--out", (dir / "defects").string(), "--no-figures"},
                       dir / "analyze-defects.log",
                       threads});
      which.push_back({i, true});
    }
  }
  // A failed analysis (non-zero exit code) leaves its run's columns empty, even
  // where a summary of an earlier trajectory is still on disk.
  const std::vector<int> acodes = run_pool(tasks, jobs);
  std::vector<int> cells_code(runs.size(), 0), defects_code(runs.size(), 0);
  for (std::size_t t = 0; t < which.size(); ++t)
    (which[t].defects ? defects_code : cells_code)[which[t].run] = acodes[t];

  std::vector<std::string> cols = {"name"};
  for (const io::SweepAxis& ax : spec.axes) cols.push_back(ax.key);
  for (const char* c : {"status", "t_end", "mu", "phase", "mean_q", "k_gamma", "k_gamma_low", "k_gamma_high",
                        "rosette_ratio", "n_rosettes", "n_vertices", "mean_aspect_ratio", "mean_psi6", "n_frames",
                        "n_cells_used", "defect_density", "creation_rate", "mean_speed_plus", "mean_speed_minus"})
    cols.emplace_back(c);
  io::Table table(cols);
  int n_failed = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const fs::path summary = out / "runs" / runs[i].name / "cells" / "summary.json";
    nlohmann::json s;
    std::string st = !ok[i] ? "run_failed" : cells_code[i] != 0 ? "analysis_failed" : "ok";
    if (st == "ok") {
      std::ifstream in(summary);
      try {
        if (in) in >> s;
      } catch (const std::exception&) {
        s = nlohmann::json();
      }
      if (!s.is_object()) st = "analysis_failed";
    }
    std::vector<io::TableValue> row = {runs[i].name};
    for (const auto& v : runs[i].values) row.push_back(table_value(v));
    row.push_back(st);
    row.push_back(runs[i].params.real("run.t_end"));
    row.push_back(json_number(s, "mu"));
    row.push_back(s.is_object() && s.contains("phase") && s["phase"].is_string() ? s["phase"].get<std::string>()
                                                                                 : std::string());
    row.push_back(json_number(s, "mean_q"));
    row.push_back(json_number(s, "k_gamma"));
    const bool ci =
        s.is_object() && s.contains("k_gamma_ci") && s["k_gamma_ci"].is_array() && s["k_gamma_ci"].size() == 2;
    row.push_back(ci && s["k_gamma_ci"][0].is_number() ? s["k_gamma_ci"][0].get<double>() : io::kNaN);
    row.push_back(ci && s["k_gamma_ci"][1].is_number() ? s["k_gamma_ci"][1].get<double>() : io::kNaN);
    for (const char* k :
         {"rosette_ratio", "n_rosettes", "n_vertices", "mean_aspect_ratio", "mean_psi6", "n_frames", "n_cells_used"})
      row.push_back(json_number(s, k));
    nlohmann::json d;
    if (ok[i] && defects_code[i] != 0 && st == "ok") st = "defects_failed";
    if (ok[i] && defects_code[i] == 0) {
      std::ifstream din(out / "runs" / runs[i].name / "defects" / "summary.json");
      try {
        if (din) din >> d;
      } catch (const std::exception&) {
        d = nlohmann::json();
      }
    }
    for (const char* k : {"defect_density", "creation_rate", "mean_speed_plus", "mean_speed_minus"})
      row.push_back(json_number(d, k));
    row[1 + spec.axes.size()] = st;
    if (st != "ok") ++n_failed;
    table.add_row(std::move(row));
  }
  io::write_csv(table, (out / "sweep.csv").string());
  std::cout << fmt::format("sweep: {} runs, {} failed; wrote {}\n", runs.size(), n_failed,
                           (out / "sweep.csv").string());
  std::cout.flush();
  if (!a.no_figures) make_figure(out);
  if (n_failed > 0)
    throw RuntimeFailure(fmt::format("sweep: {} of {} runs failed (their logs are in {}/runs/NAME/)", n_failed,
                                     runs.size(), out.string()));
}

}  // namespace

void register_sweep(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd =
      app.add_subcommand("sweep",
                         "Run a grid of parameter values (resumable, bounded parallelism), analyse every run and draw "
                         "the phase diagram (see docs/sweeps.md)");
  cmd->add_option("SWEEP", a->file, "sweep file (TOML: base config and [[axis]] tables)")->required();
  cmd->add_option("--out", a->out, "output folder: runs/<name>/, sweep.csv, phase_diagram.png")->required();
  cmd->add_option("-j,--jobs", a->jobs, "runs at a time (default: the sweep file's, else cores / threads)")
      ->check(cli::positive);
  cmd->add_option("--threads", a->threads, "OpenMP threads per run (default: the sweep file's, else 1)")
      ->check(cli::positive);
  cmd->add_flag("--print-commands", a->print_commands,
                "print the `cellfield run` command of every unfinished run, one per line, and exit "
                "(for Slurm arrays or GNU parallel)");
  cmd->add_flag("--no-analysis", a->no_analysis, "only run the simulations");
  cmd->add_flag("--no-figures", a->no_figures, "write sweep.csv but no phase diagram");
  cmd->add_flag("--strict", a->strict,
                "a key set in the sweep that no run uses (it does not apply to any run's model, scheme, "
                "confinement or initial condition) is an error, not a warning");
  cmd->callback([a]() { run(*a); });
}

}  // namespace cellfield::apps
