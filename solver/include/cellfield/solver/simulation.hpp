#pragma once
// The multiphase-field simulation: N cells on their patches, the global sum
// fields, the energy terms, the activity model and the time step.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/models.hpp"
#include "cellfield/solver/patch_solver.hpp"
#include "cellfield/solver/sum_fields.hpp"
#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {

class Simulation {
 public:
  // Builds the initial condition from the parameters (no relaxation yet).
  explicit Simulation(const io::Params& params);
  // Builds from given cells (tests); the model initialises its state.
  Simulation(const io::Params& params, std::vector<CellState> cells);

  // One time step of every cell. Throws RuntimeFailure on a blow-up (NaN or
  // |phi| > 2) naming the step and the cell; the state is then not advanced.
  void step();
  // Passive relaxation (v0 = 0, model frozen), not counted in time or steps.
  void relax(double duration);

  long step_index() const { return step_; }
  // Accumulated wall time of each phase of step() (benchmark breakdown).
  const std::map<std::string, double>& phase_seconds() const { return phase_; }
  void reset_phase_seconds() { phase_.clear(); }
  // Mean BiCGSTAB iterations per cell in the last step (linearized scheme).
  double mean_krylov_iterations() const;
  double time() const { return step_ * cfg_.tau; }
  const SimConfig& config() const { return cfg_; }
  const io::Params& params() const { return params_; }
  const ActivityModel& model() const { return *model_; }
  int n_cells() const { return int(cells_.size()); }
  const std::vector<CellState>& cells() const { return cells_; }
  std::vector<CellState>& cells_mut() {
    sums_current_ = false;
    return cells_;
  }

  // Energy of each term (and the model's) for the current state, and their sum.
  std::map<std::string, double> energies();
  double total_energy();
  // Full chemical potential mu_k = dF/dphi_k (per unit area) on cell k's patch.
  // With `term` set, only that energy term's part (its implicit part included).
  Field chemical_potential(int k, const std::string& term = "");
  // Names of the energy terms in output order.
  std::vector<std::string> energy_names() const;

  // Benchmark aid: the forward and backward FFT of every cell's patch (on a
  // copy), parallel as in step(), without the rest of the step.
  void fft_only_pass();


  // The current state as an io::Frame (level sets in single precision).
  io::Frame frame();
  io::TrajectoryLayout layout() const;
  io::Checkpoint checkpoint(long n_frames) const;
  void restore(const io::Checkpoint& cp);

 private:
  void init_common();
  void ensure_sums();
  void own_contributions(int i);
  void gather_others(int i);
  void advect_cell(int i);
  void assemble_model_sums();
  void update_cell(int i, bool passive, std::string& failure);
  void recentre(int i);
  void measure_com(int i, std::array<double, 2>& com) const;

  io::Params params_;
  SimConfig cfg_;
  std::vector<CellState> cells_;
  std::vector<CellWork> work_;
  TermList terms_;
  std::unique_ptr<ActivityModel> model_;
  std::unique_ptr<PatchSolver> solver_;
  std::unique_ptr<PatchSolver> precond_;  // linearized scheme's preconditioner
  double kappa_ = 0, linear_ = 0;
  std::vector<int> krylov_iterations_;
  std::map<std::string, double> phase_;
  SumFields sums_;
  SumFields model_sums_;  // the model's own sum channels (if any)
  bool sums_current_ = false;
  long step_ = 0;
  int n_threads_ = 1;
  struct Scratch {
    Field mu, g, lap, rhs, tmp;
  };
  std::vector<Scratch> scratch_;  // per-thread work arrays
};

}  // namespace cellfield::solver
