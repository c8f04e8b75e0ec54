// Same configuration and seed: the same state bit for bit, whatever the
// thread count, and after a checkpoint / resume.
#include <gtest/gtest.h>
#include <unistd.h>
#include <omp.h>

#include <filesystem>

#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/run.hpp"
#include "sim_helpers.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {
io::Params det_params(const std::string& preconditioner = "fft") {
  return test::small_params({"domain.lx=24", "domain.ly=24", "init.n_cells=12", "physics.v0=2.4",
                             "numerics.scheme=\"implicit\"", "init.relax_time=0.01", "run.t_end=0.2", "output.dt=0.05",
                             "output.checkpoint_dt=0.1", "init.packing=0.8",
                             "numerics.preconditioner=\"" + preconditioner + "\""});
}
std::vector<double> state_of(solver::Simulation& s) {
  std::vector<double> v;
  for (const auto& c : s.cells()) {
    v.insert(v.end(), c.patch.phi.data(), c.patch.phi.data() + c.patch.phi.size());
    v.push_back(c.theta);
    v.push_back(c.patch.placement().ox);
    v.push_back(c.patch.placement().oy);
  }
  return v;
}
}  // namespace

TEST(Determinism, OneAndTwoThreadsGiveIdenticalStates) {
  for (const std::string pre : {"fft", "multigrid"}) {
  SCOPED_TRACE("preconditioner " + pre);
  const auto p = det_params(pre);
  std::vector<std::vector<double>> results;
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    solver::Simulation sim(p);
    sim.relax(0.01);
    // 100 steps or t = 1 (the multigrid preconditioner's steps are larger).
    for (int s = 0; s < 100 && sim.time() < 1.0; ++s) sim.step();
    results.push_back(state_of(sim));
  }
  omp_set_num_threads(2);
  ASSERT_EQ(results[0].size(), results[1].size());
  EXPECT_TRUE(results[0] == results[1]) << "states differ between 1 and 2 threads";
  }
}

TEST(Determinism, ResumeFromCheckpointIsBitwiseIdentical) {
  for (const std::string pre : {"fft", "multigrid"}) {
  SCOPED_TRACE("preconditioner " + pre);
  const auto p = det_params(pre);
  const fs::path base = fs::temp_directory_path() / ("cellfield_resume_test_" + pre + "_" + std::to_string(getpid()));
  fs::remove_all(base);
  solver::RunOptions full{(base / "full").string(), false, false, -1};
  const auto sum = solver::run_simulation(p, full);
  // Interrupted two thirds of the way (past the checkpoint at t = 0.1, between
  // two frames, with the implicit scheme's history and step control in the
  // checkpoint written at the stop), then resumed.
  ASSERT_GT(sum.steps, 6);
  solver::RunOptions part{(base / "part").string(), false, false, 2 * sum.steps / 3};
  solver::run_simulation(p, part);
  solver::RunOptions resume{(base / "part").string(), true, false, -1};
  solver::run_simulation(p, resume);
  const auto a = io::read_checkpoint((base / "full" / "checkpoint.h5").string());
  const auto b = io::read_checkpoint((base / "part" / "checkpoint.h5").string());
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.n_frames, b.n_frames);
  EXPECT_TRUE(a.reals == b.reals) << "final states differ after resume";
  EXPECT_TRUE(a.ints == b.ints);
  // The trajectories agree frame by frame too.
  io::TrajectoryReader ra((base / "full" / "trajectory.h5").string());
  io::TrajectoryReader rb((base / "part" / "trajectory.h5").string());
  ASSERT_EQ(ra.n_frames(), rb.n_frames());
  EXPECT_EQ(ra.n_frames(), 5);
  for (int k = 0; k < ra.n_frames(); ++k) {
    const auto fa = ra.read(k), fb = rb.read(k);
    for (std::size_t i = 0; i < fa.cells.size(); ++i) EXPECT_TRUE(fa.cells[i].phi == fb.cells[i].phi);
  }
  fs::remove_all(base);
  }
}
