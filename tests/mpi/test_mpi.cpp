// Runs under mpirun (docs/parallel.md): the trajectory and the checkpoint of a
// run on 2 and 3 processes are bitwise those of the serial run, a cell driven
// across the box moves between processes, a checkpoint written on 2 processes
// resumes on 3 and ends where the serial run ends, and a failure on one
// process stops them all with the error named once and the frames readable.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "cellfield/io/trajectory.hpp"
#include "e2e/run_cli.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("cellfield-mpi-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& n) const { return (path / n).string(); }
};

// `cellfield args` on n processes of `threads` OpenMP threads each, or serially
// for n = 0.
test::CliResult run(int n, const std::string& args, int threads = 1) {
  const std::string env = "OMP_NUM_THREADS=" + std::to_string(threads) + " OMP_WAIT_POLICY=PASSIVE ";
  if (n == 0) return test::run_cli(args + " --quiet");
  std::string mpirun = std::string(CELLFIELD_MPIEXEC) + " --oversubscribe ";
  if (::geteuid() == 0) mpirun += "--allow-run-as-root ";
  return test::run_command(env + mpirun + "-np " + std::to_string(n) + " " + CELLFIELD_EXE + " " + args + " --quiet");
}

// Eight random cells in a 24 x 12 box: 160 x 80 points, 64-point patches, so
// 2, 3 or 4 processes split it into blocks along x.
std::string small_config(const TempDir& d, const std::string& extra = "") {
  const std::string path = d.file("cfg.toml");
  std::ofstream(path) << "[domain]\nlx = 24.0\nly = 12.0\n[physics]\nv0 = 2.4\n[init]\nn_cells = 8\n"
                         "relax_time = 0.2\n[model]\nname = \"random\"\n[run]\nt_end = 0.5\nseed = 3\n"
                         "[output]\ndt = 0.1\ncheckpoint_dt = 0.25\n[numerics]\npatch_size = 64\n"
                      << extra;
  return path;
}

void expect_same_floats(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0) << what;
}

bool same_double(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Every frame's every array, bitwise (the step statistics of frame
// `skip_solver` excepted, when given).
void expect_same_trajectory(const std::string& a, const std::string& b, int skip_solver = -1) {
  io::TrajectoryReader ra(a), rb(b);
  ASSERT_EQ(ra.n_frames(), rb.n_frames());
  ASSERT_GT(ra.n_frames(), 0);
  for (int k = 0; k < ra.n_frames(); ++k) {
    const io::Frame fa = ra.read(k), fb = rb.read(k);
    const std::string at = "frame " + std::to_string(k) + " of " + b;
    EXPECT_TRUE(same_double(fa.time, fb.time)) << at;
    EXPECT_EQ(fa.step, fb.step) << at;
    ASSERT_EQ(fa.energy.size(), fb.energy.size()) << at;
    for (const auto& [name, e] : fa.energy) EXPECT_TRUE(same_double(e, fb.energy.at(name))) << at << " energy " << name;
    if (k != skip_solver)
      for (const auto& [name, s] : fa.solver) EXPECT_TRUE(same_double(s, fb.solver.at(name)) || (s != s)) << at << name;
    ASSERT_EQ(fa.cells.size(), fb.cells.size()) << at;
    for (std::size_t i = 0; i < fa.cells.size(); ++i) {
      const auto &x = fa.cells[i], &y = fb.cells[i];
      const std::string c = at + " cell " + std::to_string(i);
      EXPECT_EQ(x.label, y.label) << c;
      EXPECT_EQ(x.patch.ox, y.patch.ox) << c;
      EXPECT_EQ(x.patch.oy, y.patch.oy) << c;
      expect_same_floats(x.phi, y.phi, c + " phi");
      for (int d = 0; d < 2; ++d) {
        EXPECT_TRUE(same_double(x.com[d], y.com[d])) << c;
        EXPECT_TRUE(same_double(x.velocity[d], y.velocity[d]) || (x.velocity[d] != x.velocity[d])) << c;
        EXPECT_TRUE(same_double(x.polarity[d], y.polarity[d])) << c;
      }
      EXPECT_TRUE(same_double(x.orientation, y.orientation)) << c;
      for (const auto& [name, f] : x.fields) expect_same_floats(f, y.fields.at(name), c + " " + name);
    }
  }
}

void expect_same_checkpoint(const std::string& a, const std::string& b) {
  const io::Checkpoint ca = io::read_checkpoint(a), cb = io::read_checkpoint(b);
  EXPECT_EQ(ca.step, cb.step);
  EXPECT_TRUE(same_double(ca.time, cb.time));
  EXPECT_EQ(ca.n_frames, cb.n_frames);
  ASSERT_EQ(ca.reals.size(), cb.reals.size());
  for (const auto& [k, v] : ca.reals) {
    ASSERT_TRUE(cb.reals.count(k)) << k;
    const auto& w = cb.reals.at(k);
    ASSERT_EQ(v.size(), w.size()) << k;
    EXPECT_EQ(std::memcmp(v.data(), w.data(), sizeof(double) * v.size()), 0) << "checkpoint array " << k;
  }
  EXPECT_EQ(ca.ints, cb.ints);
}

// `cfg` run on one process into d/serial, then resumed with `more`, serially
// there and on two processes from a copy of the folder in d/two; `two` is the
// two processes' result.
void resume_serially_and_on_two(const TempDir& d, const std::string& cfg, const std::string& more,
                                test::CliResult& two) {
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial")).code, 0);
  fs::copy(d.path / "serial", d.path / "two", fs::copy_options::recursive);
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial") + more).code, 0);
  two = run(2, "run " + cfg + " --out " + d.file("two") + more);
}
}  // namespace

TEST(Mpi, TwoAndThreeProcessesWriteTheSerialTrajectoryBitwise) {
  // Also 1 and 2 threads per process.
  TempDir d;
  const std::string cfg = small_config(d);
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial")).code, 0);
  // The serial run on 2 threads too: the thread count does not matter either.
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial2") + " --threads 2").code, 0);
  expect_same_trajectory(d.file("serial/trajectory.h5"), d.file("serial2/trajectory.h5"));
  for (int n : {2, 3}) {
    const std::string out = d.file("np" + std::to_string(n));
    const auto r = run(n, "run " + cfg + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.output;
    expect_same_trajectory(d.file("serial/trajectory.h5"), out + "/trajectory.h5");
    expect_same_checkpoint(d.file("serial/checkpoint.h5"), out + "/checkpoint.h5");
  }
  // 2 processes x 2 threads.
  const auto r = run(2, "run " + cfg + " --out " + d.file("np2t2"), 2);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_trajectory(d.file("serial/trajectory.h5"), d.file("np2t2/trajectory.h5"));
}

TEST(Mpi, TwoByTwoBlocksWriteTheSerialTrajectoryBitwise) {
  // A square box split in both directions: the halos' corners travel in two hops.
  TempDir d;
  const std::string cfg = small_config(d);
  const std::string set = " --set domain.ly=24 --set init.n_cells=12";
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial") + set).code, 0);
  const auto r = run(4, "run " + cfg + " --out " + d.file("np4") + set + " --blocks 2x2");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_trajectory(d.file("serial/trajectory.h5"), d.file("np4/trajectory.h5"));
  expect_same_checkpoint(d.file("serial/checkpoint.h5"), d.file("np4/checkpoint.h5"));
  // Blocks that do not number the processes.
  const auto bad = run(0, "run " + cfg + " --out " + d.file("bad") + set + " --blocks 2x2");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--blocks 2x2: the blocks must number the 1 processes"), std::string::npos) << bad.output;
}

TEST(Mpi, ACellDrivenAcrossTheBoxMovesBetweenProcesses) {
  // Cell 0 driven along +x at v0 = 3.6 (no rotational noise) crosses from the
  // first of three 8-unit blocks into the third; cell 1 points along y and
  // moves up, across the periodic edge, within its block.
  TempDir d;
  std::ofstream(d.file("cells.csv")) << "x,y,r,theta\n5.0,6.0,2.5,0\n20.0,3.0,2.5,1.5707963267948966\n";
  const std::string cfg = small_config(d, "");
  const std::string set = " --set init.method=\\\"file\\\" --set init.file=\\\"" + d.file("cells.csv") +
                          "\\\" --set init.n_cells=2 --set physics.v0=3.6 --set random.D_r=0 --set run.t_end=4 "
                          "--set output.dt=0.5 --set output.checkpoint_dt=0 --set init.relax_time=0";
  auto r = run(0, "run " + cfg + " --out " + d.file("serial") + set);
  ASSERT_EQ(r.code, 0) << r.output;
  r = run(3, "run " + cfg + " --out " + d.file("np3") + set);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_trajectory(d.file("serial/trajectory.h5"), d.file("np3/trajectory.h5"));
  io::TrajectoryReader t(d.file("np3/trajectory.h5"));
  const double x0 = t.read(0).cells[0].com[0], x1 = t.read(t.n_frames() - 1).cells[0].com[0];
  // Blocks of 3 processes along x: [0, 8), [8, 16), [16, 24) (53, 53, 54 points of 0.15).
  EXPECT_LT(x0, 8.0);
  EXPECT_GT(x1, 16.0) << "cell 0 went from x = " << x0 << " to " << x1;
}

TEST(Mpi, ACheckpointOfTwoProcessesResumesOnThree) {
  TempDir d;
  const std::string cfg = small_config(d, "");
  ASSERT_EQ(run(0, "run " + cfg + " --out " + d.file("serial")).code, 0);
  // Stopped after 8 steps on 2 processes (the checkpoint of t = 0.25 and the
  // one at the stop), then continued on 3.
  auto r = run(2, "run " + cfg + " --out " + d.file("split") + " --stop-after-steps 8");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run(3, "run " + cfg + " --out " + d.file("split") + " --resume");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_trajectory(d.file("serial/trajectory.h5"), d.file("split/trajectory.h5"));
  expect_same_checkpoint(d.file("serial/checkpoint.h5"), d.file("split/checkpoint.h5"));
}

TEST(Mpi, AFailureOnOneProcessStopsAllWithTheErrorNamedOnce) {
  // Cell 1, in the last process's block, is a disc of radius 0.25 without the
  // area constraint: it dissolves into its far field in the first step. Every
  // process stops with exit code 4, the message (naming cell 1) comes once,
  // and frame 0 stays readable.
  TempDir d;
  std::ofstream(d.file("cells.csv")) << "x,y,r\n3.0,6.0,2.5\n20.0,6.0,0.25\n";
  const std::string cfg = small_config(d, "");
  const std::string set = " --set init.method=\\\"file\\\" --set init.file=\\\"" + d.file("cells.csv") +
                          "\\\" --set init.n_cells=2 --set init.relax_time=0 --set physics.Ar=0 --set run.t_end=3";
  const auto r = run(3, "run " + cfg + " --out " + d.file("np3") + set);
  EXPECT_EQ(r.code, 4) << r.output;
  const std::string what = "cell 1 vanished";
  const auto first = r.output.find(what);
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(what, first + 1), std::string::npos) << "printed more than once:\n" << r.output;
  io::TrajectoryReader t(d.file("np3/trajectory.h5"));
  ASSERT_GE(t.n_frames(), 1);
  EXPECT_EQ(t.read(0).cells.size(), 2u);
}

TEST(Mpi, ACellOutgrowingItsPatchWhereNoLargerPatchFitsTheBlocksStopsAndResumesSerially) {
  // Eight elongation cells (v0 = 8, seed 1) on a coarse 108 x 54 grid: cell 7
  // reaches the edge of its 42-point patch at t = 0.79. Serially the run grows
  // its largest patch to 54 points (and that cell's) and goes on; on two processes no larger patch
  // fits their blocks (a block must hold half a patch plus 2 points and its
  // window the box), so the run stops with exit code 4, says why, and leaves
  // the last accepted state as its checkpoint. Resumed on one process it grows
  // the patches there and writes the serial run's trajectory, bit for bit,
  // except the step statistics of the frame interval with the failure (t =
  // 0.75-0.8): the resumed run repeats the failed tries before it grows.
  TempDir d;
  const std::string cfg = d.file("cfg.toml");
  std::ofstream(cfg) << "[run]\nt_end = 0.85\nseed = 1\n[domain]\nlx = 32.4\nly = 16.2\n[numerics]\nh = 0.3\n"
                        "patch_size = 42\nstall_exit = false\nfreeze_tol = 0.0\n[init]\nn_cells = 8\npacking = 1.0\nrelax_time = 0.0\n"
                        "[physics]\neps = 0.3\nv0 = 8.0\n[model]\nname = \"elongation\"\n[output]\ndt = 0.05\n"
                        "checkpoint_dt = 10.0\n";
  const auto serial = run(0, "run " + cfg + " --out " + d.file("serial"));
  ASSERT_EQ(serial.code, 0) << serial.output;
  const auto two = run(2, "run " + cfg + " --out " + d.file("two"));
  ASSERT_EQ(two.code, 4) << two.output;
  EXPECT_NE(two.output.find("reached the edge of its 42x42 patch"), std::string::npos) << two.output;
  EXPECT_NE(two.output.find("numerics.grow_patch: no patch size from 52 up"), std::string::npos) << two.output;
  EXPECT_NE(two.output.find("blocks of 2 processes"), std::string::npos) << two.output;
  const auto resumed = run(0, "run " + cfg + " --out " + d.file("two") + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("the largest patch of the run grows from 42 to 54 points"), std::string::npos)
      << resumed.output;
  expect_same_trajectory(d.file("serial") + "/trajectory.h5", d.file("two") + "/trajectory.h5", 16);
  expect_same_checkpoint(d.file("serial") + "/checkpoint.h5", d.file("two") + "/checkpoint.h5");
}

TEST(Mpi, CellsWithTheirOwnPatchSizesOnTwoProcessesAsSerially) {
  // numerics.patch_growth = "cell": four cells of radius 5 and four of radius
  // 2.5 on 96-point patches in a 48 x 24 box (two blocks along x), resumed
  // with numerics.patch_size = 56: at the first output time the small cells
  // shrink to 56 points on their own, the large ones keep 96, and the run goes
  // on with both sizes. Two processes write the serial run's trajectory and
  // checkpoint (each cell's own size included), bit for bit.
  TempDir d;
  const std::string csv = d.file("cells.csv"), cfg = d.file("cfg.toml");
  std::ofstream(csv) << "x,y,r\n6,6,5\n18,18,5\n30,6,5\n42,18,5\n6,18,2.5\n18,6,2.5\n30,18,2.5\n42,6,2.5\n";
  std::ofstream(cfg) << "[run]\nt_end = 0.1\n[domain]\nlx = 48.0\nly = 24.0\n[numerics]\npatch_size = 96\n"
                        "[init]\nmethod = \"file\"\nfile = \""
                     << csv
                     << "\"\nn_cells = 8\nrelax_time = 0.0\n"
                        "[physics]\nv0 = 1.0\n[output]\ndt = 0.05\ncheckpoint_dt = 10.0\n";
  test::CliResult two{-1, ""};
  ASSERT_NO_FATAL_FAILURE(
      resume_serially_and_on_two(d, cfg, " --resume --set run.t_end=0.3 --set numerics.patch_size=56", two));
  ASSERT_EQ(two.code, 0) << two.output;
  const auto cp = io::read_checkpoint(d.file("two") + "/checkpoint.h5");
  EXPECT_EQ(cp.ints.at("patch_side"), (std::vector<long long>{96, 96, 96, 96, 56, 56, 56, 56}));
  expect_same_trajectory(d.file("serial") + "/trajectory.h5", d.file("two") + "/trajectory.h5");
  expect_same_checkpoint(d.file("serial") + "/checkpoint.h5", d.file("two") + "/checkpoint.h5");
}

TEST(Mpi, GrownPatchesShrinkBackOnTwoProcessesAsSerially) {
  // Eighteen cells on 96-point patches in a 48 x 24 box (320 x 160 points:
  // two blocks along x), resumed with numerics.patch_size = 80: the patches
  // shrink at the first output time (numerics.shrink_patch; the test of every
  // process's cells is one global maximum) and the run goes on to the serial
  // run's trajectory and checkpoint, bit for bit.
  TempDir d;
  const std::string cfg = d.file("cfg.toml");
  std::ofstream(cfg) << "[run]\nt_end = 0.1\n[domain]\nlx = 48.0\nly = 24.0\n[numerics]\npatch_size = 96\n"
                        "[init]\nn_cells = 18\npacking = 0.6\nrelax_time = 0.0\n[physics]\nv0 = 1.0\n"
                        "[output]\ndt = 0.05\ncheckpoint_dt = 10.0\n";
  test::CliResult two{-1, ""};
  ASSERT_NO_FATAL_FAILURE(
      resume_serially_and_on_two(d, cfg, " --resume --set run.t_end=0.2 --set numerics.patch_size=80", two));
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_NE(two.output.find("every patch shrinks from 96 to 80 points"), std::string::npos) << two.output;
  expect_same_trajectory(d.file("serial") + "/trajectory.h5", d.file("two") + "/trajectory.h5");
  expect_same_checkpoint(d.file("serial") + "/checkpoint.h5", d.file("two") + "/checkpoint.h5");
}

TEST(Mpi, PatchesFittedToEachCellOnTwoProcessesAsSerially) {
  // numerics.patch_min: sixteen elongation cells (v0 = 6) in a 32 x 32 box on
  // a coarse grid, 42-point patches fitted to each cell from 32 points up after
  // every step (they shrink at once and the stretching ones grow back between
  // steps). Two processes write the serial run's trajectory and checkpoint
  // (each cell's own size included), bit for bit.
  TempDir d;
  const std::string cfg = d.file("cfg.toml");
  std::ofstream(cfg) << "[run]\nt_end = 1.0\n[domain]\nlx = 32.0\nly = 32.0\n[numerics]\nh = 0.3\npatch_size = 42\n"
                        "patch_min = 32\nstall_exit = false\nfreeze_tol = 0.0\n[init]\nn_cells = 16\npacking = 0.6\n"
                        "relax_time = 0.0\n[physics]\neps = 0.3\nv0 = 6.0\n[model]\nname = \"elongation\"\n"
                        "[output]\ndt = 0.05\ncheckpoint_dt = 10.0\n";
  const auto serial = test::run_cli("run " + cfg + " --out " + d.file("serial") + " --threads 1");
  ASSERT_EQ(serial.code, 0) << serial.output;
  const auto two = run(2, "run " + cfg + " --out " + d.file("two"));
  ASSERT_EQ(two.code, 0) << two.output;
  // (measured: 13 growths, all between steps, and 29 shrinkings)
  const auto summary = serial.output.find("cells' patches grew");
  ASSERT_NE(summary, std::string::npos) << serial.output;
  EXPECT_EQ(serial.output.find("grew 0 and"), std::string::npos) << "no cell grew back: the test does not test it";
  const auto cp = io::read_checkpoint(d.file("two") + "/checkpoint.h5");
  for (long long L : cp.ints.at("patch_side")) EXPECT_TRUE(L >= 32 && L <= 42) << L;
  expect_same_trajectory(d.file("serial") + "/trajectory.h5", d.file("two") + "/trajectory.h5");
  expect_same_checkpoint(d.file("serial") + "/checkpoint.h5", d.file("two") + "/checkpoint.h5");
}

TEST(Mpi, TooManyProcessesForTheBoxIsAUsageError) {
  TempDir d;
  const auto r = run(5, "run " + small_config(d) + " --out " + d.file("np5"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("use at most 4 processes"), std::string::npos) << r.output;
}

TEST(Mpi, ASweepLaunchesEachRunUnderMpirun) {
  // launcher = mpirun -np 2: each run's command starts with it, and the runs'
  // trajectories are those of serial runs of the same parameters.
  TempDir d;
  const std::string cfg = small_config(d);
  std::string launcher = std::string("\"") + CELLFIELD_MPIEXEC + "\", \"--oversubscribe\", ";
  if (::geteuid() == 0) launcher += "\"--allow-run-as-root\", ";
  launcher += "\"-np\", \"2\"";
  std::ofstream(d.file("sweep.toml")) << "base = \"" << cfg << "\"\nset = [\"run.t_end=0.2\"]\nthreads = 1\njobs = 1\n"
                                      << "launcher = [" << launcher << "]\n"
                                      << "[[axis]]\nkey = \"physics.v0\"\nvalues = [1.0, 2.0]\n";
  const auto listed = test::run_cli("sweep " + d.file("sweep.toml") + " --out " + d.file("sw") + " --print-commands");
  ASSERT_EQ(listed.code, 0) << listed.output;
  EXPECT_EQ(listed.output.rfind(std::string(CELLFIELD_MPIEXEC) + " --oversubscribe", 0), 0u) << listed.output;
  const auto r = test::run_cli("sweep " + d.file("sweep.toml") + " --out " + d.file("sw") + " --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* v0 : {"1", "2"}) {
    const std::string name = std::string("v0=") + v0;
    ASSERT_EQ(
        run(0, "run " + cfg + " --out " + d.file("serial" + name) + " --set run.t_end=0.2 --set physics.v0=" + v0).code,
        0);
    expect_same_trajectory(d.file("serial" + name + "/trajectory.h5"), d.file("sw/runs/" + name + "/trajectory.h5"));
  }
}
