// `cellfield sweep SWEEP.toml --out DIR`: a grid of parameter values run as
// child `cellfield run` processes (bounded parallelism), resumable, then
// analysed with `cellfield analyze cells` into DIR/sweep.csv and a phase
// diagram (docs/sweeps.md).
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
#include <toml.hpp>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/folder_lock.hpp"
#include "cellfield/io/params.hpp"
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
};

struct Axis {
  std::string key;
  std::vector<io::ParamValue> values;
};

// The sweep file, parsed and checked (docs/sweeps.md).
struct SweepSpec {
  fs::path file;
  fs::path base;                   // absolute; empty = defaults only
  std::vector<std::string> set;    // overrides common to every run
  std::vector<Axis> axes;
  std::vector<std::string> analysis_args;
  int threads = 1;
  int jobs = 0;
};

struct RunSpec {
  std::string name;
  std::vector<io::ParamValue> values;  // one per axis
  std::vector<std::string> overrides;  // spec.set, then key=value per axis
  io::Params params;
  double t_end = 0;  // run.t_end (the implicit scheme's steps vary, so a run is done by its time)
};

[[noreturn]] void fail(const SweepSpec& s, const std::string& what) {
  throw Error(fmt::format("{}: {}", s.file.string(), what));
}

io::ParamValue to_param(const toml::value& v, const SweepSpec& s, const std::string& where) {
  if (v.is_boolean()) return v.as_boolean();
  if (v.is_integer()) return long(v.as_integer());
  if (v.is_floating()) return double(v.as_floating());
  if (v.is_string()) return std::string(v.as_string());
  fail(s, fmt::format("{}: values must be numbers, booleans or strings", where));
}

std::vector<std::string> string_array(const toml::value& v, const SweepSpec& s,
                                      const std::string& key) {
  if (!v.is_array()) fail(s, fmt::format("'{}' must be an array of strings", key));
  std::vector<std::string> out;
  for (const auto& e : v.as_array()) {
    if (!e.is_string()) fail(s, fmt::format("'{}' must be an array of strings", key));
    out.push_back(e.as_string());
  }
  return out;
}

SweepSpec parse_sweep(const std::string& path) {
  SweepSpec s;
  s.file = path;
  if (!fs::exists(path)) throw Error(fmt::format("{}: cannot open sweep file", path));
  toml::value doc;
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(fmt::format("{}: cannot open sweep file", path));
    std::ostringstream text;
    text << in.rdbuf();
    // What toml11 cannot take safely; `args = []` is allowed here (so toml11's
    // crash on `x = []` followed by `x.y = ...` remains, docs/fuzzing.md).
    io::check_toml_text(text.str(), path, /*allow_empty_arrays=*/true);
    std::istringstream is(text.str());
    doc = toml::parse(is, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: malformed TOML: {}", path, e.what()));
  }
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  for (const auto& [key, v] : doc.as_table()) {
    if (key == "base") {
      if (!v.is_string()) fail(s, "'base' must be a string (a config file)");
      const fs::path b = std::string(v.as_string());
      s.base = b.is_absolute() ? b : dir / b;
      if (!fs::exists(s.base)) fail(s, fmt::format("base config '{}' not found", s.base.string()));
    } else if (key == "set") {
      s.set = string_array(v, s, "set");
    } else if (key == "threads" || key == "jobs") {
      if (!v.is_integer() || v.as_integer() < 1) fail(s, fmt::format("'{}' must be a positive integer", key));
      (key == "threads" ? s.threads : s.jobs) = int(v.as_integer());
    } else if (key == "axis") {
      if (!v.is_array()) fail(s, "'axis' must be an array of tables: [[axis]] key = ..., values = [...]");
      for (const auto& a : v.as_array()) {
        if (!a.is_table()) fail(s, "each [[axis]] must be a table with 'key' and 'values'");
        Axis ax;
        for (const auto& [k, e] : a.as_table()) {
          if (k == "key" && e.is_string()) {
            ax.key = e.as_string();
          } else if (k == "values" && e.is_array()) {
            for (const auto& x : e.as_array()) ax.values.push_back(to_param(x, s, "[[axis]] values"));
          } else {
            fail(s, fmt::format("[[axis]]: unknown or mistyped key '{}' (expected key = \"section.name\", "
                                "values = [...])", k));
          }
        }
        if (ax.key.empty()) fail(s, "an [[axis]] has no 'key'");
        if (ax.values.empty()) fail(s, fmt::format("[[axis]] '{}' has no values", ax.key));
        for (const Axis& o : s.axes)
          if (o.key == ax.key) fail(s, fmt::format("[[axis]] '{}' appears twice", ax.key));
        s.axes.push_back(std::move(ax));
      }
    } else if (key == "analysis") {
      if (!v.is_table()) fail(s, "[analysis] must be a table");
      for (const auto& [k, e] : v.as_table()) {
        if (k != "args") fail(s, fmt::format("[analysis]: unknown key '{}' (expected args)", k));
        s.analysis_args = string_array(e, s, "analysis.args");
      }
    } else {
      fail(s, fmt::format("unknown key '{}' (expected base, set, threads, jobs, [[axis]], [analysis])",
                          key));
    }
  }
  if (s.axes.empty()) fail(s, "no [[axis]]: nothing to sweep");
  return s;
}

// The part of a run's folder name for one value: numbers as written (shortest
// form), strings with anything but [A-Za-z0-9.+-] replaced by '_'.
std::string name_part(const io::ParamValue& v) {
  std::string s = std::holds_alternative<std::string>(v) ? std::get<std::string>(v)
                  : std::holds_alternative<double>(v)    ? fmt::format("{}", std::get<double>(v))
                                                         : io::format_value(v);
  for (char& c : s)
    if (!(std::isalnum((unsigned char)c) || c == '.' || c == '-' || c == '+')) c = '_';
  return s;
}

std::vector<RunSpec> expand(const SweepSpec& s) {
  // Short axis names (the part after the last dot) unless two axes share one.
  std::vector<std::string> label;
  std::set<std::string> seen, dup;
  for (const Axis& a : s.axes) {
    const std::string l = a.key.substr(a.key.rfind('.') + 1);
    if (!seen.insert(l).second) dup.insert(l);
    label.push_back(l);
  }
  for (std::size_t i = 0; i < label.size(); ++i)
    if (dup.count(label[i])) label[i] = s.axes[i].key;

  const auto reg = solver::solver_parameters();
  std::vector<RunSpec> runs;
  std::vector<std::size_t> idx(s.axes.size(), 0);
  while (true) {
    RunSpec r;
    r.overrides = s.set;
    for (std::size_t i = 0; i < s.axes.size(); ++i) {
      const io::ParamValue& v = s.axes[i].values[idx[i]];
      r.values.push_back(v);
      r.overrides.push_back(s.axes[i].key + "=" + io::format_value(v));
      r.name += (i ? "_" : "") + label[i] + "=" + name_part(v);
    }
    // Every combination is validated before anything runs: a typo fails now.
    try {
      r.params = io::load_params(reg, s.base.string(), r.overrides);
      r.t_end = solver::SimConfig::from(r.params).t_end;
    } catch (const Error& e) {
      throw Error(fmt::format("{}: run {}: {}", s.file.string(), r.name, e.what()), e.code());
    }
    runs.push_back(std::move(r));
    // Odometer over the axes, the last one fastest.
    std::size_t k = s.axes.size();
    while (k > 0 && ++idx[k - 1] == s.axes[k - 1].values.size()) idx[--k] = 0;
    if (k == 0) break;
  }
  return runs;
}

enum class RunState { fresh, partial, finished };

struct RunStatus {
  RunState state = RunState::fresh;
  double time = 0;  // of the checkpoint
};

// A run is finished when its checkpoint is at its final step. A checkpoint made
// with other parameters (the sweep file was edited) is an error, not a resume.
RunStatus run_status(const RunSpec& r, const fs::path& dir) {
  RunStatus st;
  const fs::path ckpt = dir / "checkpoint.h5";
  if (!fs::exists(ckpt) || !fs::exists(dir / "trajectory.h5")) return st;
  const io::Checkpoint cp = io::read_checkpoint(ckpt.string());
  const io::Params saved = io::parse_params(solver::solver_parameters(), cp.params_toml, ckpt.string());
  for (const auto& [k, v] : r.params.values()) {
    if (k == "run.t_end") continue;
    const auto it = saved.values().find(k);
    if (it == saved.values().end() || !(it->second == v))
      throw Error(fmt::format("{}: made with {} = {}, the sweep now asks for {}; remove the folder or "
                              "use another --out",
                              dir.string(), k,
                              it == saved.values().end() ? "(absent)" : io::format_value(it->second),
                              io::format_value(v)));
  }
  st.time = cp.time;
  st.state = cp.time >= r.t_end * (1 - 1e-9) - 1e-12 ? RunState::finished : RunState::partial;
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

std::vector<std::string> run_command(const std::string& exe, const SweepSpec& s, const RunSpec& r,
                                     const fs::path& dir, int threads, bool resume) {
  std::vector<std::string> argv = {exe, "run"};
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
  execv(argv[0], argv.data());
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
  struct sigaction old_int {}, old_term {};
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
  if (g_interrupted)
    throw Error("sweep: interrupted; run the same command again to continue", ExitCode::runtime);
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
  const SweepSpec spec = parse_sweep(a.file);
  const std::vector<RunSpec> runs = expand(spec);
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
  for (const RunSpec& r : runs) status.push_back(run_status(r, out / "runs" / r.name));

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
    for (const Axis& ax : spec.axes) {
      std::vector<std::string> vals;
      for (const auto& v : ax.values) vals.push_back(io::format_value(v));
      const io::ParamSpec* ps = reg.find(ax.key);
      j["axes"].push_back({{"key", ax.key}, {"unit", ps ? ps->unit : ""}, {"values", vals}});
    }
    j["runs"] = nlohmann::json::array();
    for (const RunSpec& r : runs) j["runs"].push_back({{"name", r.name}, {"overrides", r.overrides}});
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
    tasks.push_back({"run " + runs[i].name, run_command(exe, spec, runs[i], dir, threads, resume),
                     dir / "run.log", threads});
    task_run.push_back(i);
  }
  std::cerr << fmt::format("sweep: {} runs, {} finished, {} to run ({} at a time, {} thread(s) each)\n",
                           runs.size(), n_finished, tasks.size(), jobs, threads);
  std::vector<bool> ok(runs.size(), true);
  const std::vector<int> codes = run_pool(tasks, jobs);
  for (std::size_t t = 0; t < tasks.size(); ++t) ok[task_run[t]] = codes[t] == 0;
  if (a.no_analysis) return;

  // Analysis of every finished run whose summary is missing or older than its trajectory.
  tasks.clear();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!ok[i]) continue;
    const fs::path dir = out / "runs" / runs[i].name;
    const fs::path summary = dir / "cells" / "summary.json";
    if (fs::exists(summary) && fs::last_write_time(summary) >= fs::last_write_time(dir / "trajectory.h5"))
      continue;
    std::vector<std::string> argv = {exe, "analyze", "cells", (dir / "trajectory.h5").string(),
                                     "--out", (dir / "cells").string(), "--no-figures"};
    argv.insert(argv.end(), spec.analysis_args.begin(), spec.analysis_args.end());
    tasks.push_back({"analyze " + runs[i].name, argv, dir / "analyze.log", threads});
    // Defects too, for defect density and creation rate against the swept parameters.
    tasks.push_back({"analyze defects " + runs[i].name,
                     {exe, "analyze", "defects", (dir / "trajectory.h5").string(), "--out",
                      (dir / "defects").string(), "--no-figures"},
                     dir / "analyze-defects.log",
                     threads});
  }
  const std::vector<int> acodes = run_pool(tasks, jobs);

  std::vector<std::string> cols = {"name"};
  for (const Axis& ax : spec.axes) cols.push_back(ax.key);
  for (const char* c : {"status", "t_end", "mu", "phase", "mean_q", "k_gamma", "k_gamma_low", "k_gamma_high",
                        "rosette_ratio", "n_rosettes", "n_vertices", "mean_aspect_ratio", "mean_psi6",
                        "n_frames", "n_cells_used", "defect_density", "creation_rate", "mean_speed_plus",
                        "mean_speed_minus"})
    cols.emplace_back(c);
  io::Table table(cols);
  int n_failed = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const fs::path summary = out / "runs" / runs[i].name / "cells" / "summary.json";
    nlohmann::json s;
    std::string st = ok[i] ? "ok" : "run_failed";
    if (ok[i]) {
      std::ifstream in(summary);
      try {
        if (in) in >> s;
      } catch (const std::exception&) {
        s = nlohmann::json();
      }
      if (!s.is_object()) st = "analysis_failed";
    }
    if (st != "ok") ++n_failed;
    std::vector<io::TableValue> row = {runs[i].name};
    for (const auto& v : runs[i].values) row.push_back(table_value(v));
    row.push_back(st);
    row.push_back(runs[i].params.real("run.t_end"));
    row.push_back(json_number(s, "mu"));
    row.push_back(s.is_object() && s.contains("phase") && s["phase"].is_string() ? s["phase"].get<std::string>()
                                                                                  : std::string());
    row.push_back(json_number(s, "mean_q"));
    row.push_back(json_number(s, "k_gamma"));
    const bool ci = s.is_object() && s.contains("k_gamma_ci") && s["k_gamma_ci"].is_array() &&
                    s["k_gamma_ci"].size() == 2;
    row.push_back(ci && s["k_gamma_ci"][0].is_number() ? s["k_gamma_ci"][0].get<double>() : io::kNaN);
    row.push_back(ci && s["k_gamma_ci"][1].is_number() ? s["k_gamma_ci"][1].get<double>() : io::kNaN);
    for (const char* k : {"rosette_ratio", "n_rosettes", "n_vertices", "mean_aspect_ratio", "mean_psi6",
                          "n_frames", "n_cells_used"})
      row.push_back(json_number(s, k));
    nlohmann::json d;
    if (ok[i]) {
      std::ifstream din(out / "runs" / runs[i].name / "defects" / "summary.json");
      try {
        if (din) din >> d;
      } catch (const std::exception&) {
        d = nlohmann::json();
      }
    }
    for (const char* k : {"defect_density", "creation_rate", "mean_speed_plus", "mean_speed_minus"})
      row.push_back(json_number(d, k));
    table.add_row(std::move(row));
  }
  (void)acodes;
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
  CLI::App* cmd = app.add_subcommand(
      "sweep",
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
  cmd->callback([a]() { run(*a); });
}

}  // namespace cellfield::apps
