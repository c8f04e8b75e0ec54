#pragma once
// The multiphase-field simulation: N cells on their patches, the global sum
// fields, the energy terms, the activity model and the time step.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/cell_state.hpp"
#include "cellfield/solver/comm.hpp"
#include "cellfield/solver/decomposition.hpp"
#include "cellfield/solver/config.hpp"
#include "cellfield/solver/models.hpp"
#include "cellfield/solver/patch_solver.hpp"
#include "cellfield/solver/sum_fields.hpp"
#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {
class SpectralSolver;
struct MultigridData;
}

namespace cellfield::solver {

class Simulation {
 public:
  // Builds the initial condition from the parameters (no relaxation yet). With
  // a communicator of several processes, each builds and keeps the cells its
  // block owns (docs/parallel.md); every public call is then collective
  // unless it says otherwise.
  // `blocks` = {px, py} imposes the split of the box (0: chosen, Decomposition).
  explicit Simulation(const io::Params& params, std::shared_ptr<const Comm> comm = serial_comm(),
                      std::array<int, 2> blocks = {0, 0});
  // Builds from given cells (tests, one process); the model initialises its state.
  Simulation(const io::Params& params, std::vector<CellState> cells);
  ~Simulation();
  Simulation(Simulation&&) noexcept;

  // One time step of every cell: for the implicit scheme one accepted step of
  // the size the step control proposes (after as many rejected tries as it
  // takes), for the others one step of numerics.tau. Throws RuntimeFailure on
  // a blow-up (NaN or |phi| > 2), a cell at its patch edge or a step that
  // cannot be made, naming the step and the cell; phi, the fields and the time
  // are then those of the last accepted step (the model's work arrays and the
  // sum fields may hold the failed try).
  void step();
  // After step() or advance_to() threw: whether the state held is the last
  // accepted step's, whole (implicit scheme: a try that failed is undone, so a
  // checkpoint of it can be resumed, e.g. with a larger numerics.patch_size);
  // false for the other schemes, whose failed step has changed the state.
  bool failure_kept_state() const { return failure_kept_state_; }
  // ... and whether the failure was a cell at its patch edge.
  bool failure_patch_edge() const { return failure_patch_edge_; }
  // Steps until time() == t_target (the last step shortened to land on it
  // exactly), or until max_steps steps were taken (< 0: no limit). Returns the
  // number of steps taken.
  long advance_to(double t_target, long max_steps = -1);
  // Passive relaxation (v0 = 0, model frozen), not counted in time or steps.
  // The implicit scheme calls `progress` with the relaxed time after each step.
  void relax(double duration, const std::function<void(double)>& progress = {});

  long step_index() const { return step_; }
  // What the steps since the last reset_step_stats() did (implicit scheme).
  struct StepStats {
    long steps = 0, rejected = 0, iterations = 0, max_iterations = 0;
    long unconverged = 0;  // rejected tries whose iteration did not converge (or |phi| > 2)
    long maps = 0;         // cell maps evaluated (this process's cells; numerics.freeze_tol skips some)
    double tau_sum = 0, tau_min = 0, tau_max = 0;
  };
  const StepStats& step_stats() const { return stats_; }
  void reset_step_stats() { stats_ = StepStats{}; }
  // The step the implicit scheme will try next.
  double next_tau() const { return tau_next_; }
  // Accumulated wall time of each phase of step() (benchmark breakdown).
  const std::map<std::string, double>& phase_seconds() const { return phase_; }
  void reset_phase_seconds() { phase_.clear(); }
  // Mean BiCGSTAB iterations per cell in the last step (linearized scheme).
  double mean_krylov_iterations() const;
  double time() const { return t_; }
  const SimConfig& config() const { return cfg_; }
  const io::Params& params() const { return params_; }
  const ActivityModel& model() const { return *model_; }
  // Cells of the run (all processes) and those held here (all of them on one
  // process), in the order of their global ids (CellState::id).
  int n_cells() const { return cfg_.n_cells; }
  int n_local() const { return int(cells_.size()); }
  // The side of the smallest centred patch that holds every cell (where phi or
  // its history departs from its far field by more than 0.01), over all
  // processes (collective).
  int patch_extent();
  // Each cell's region phi > 0 in 4-connected pieces (docs/numerics.md, "A
  // cell in pieces"): per global cell id, the number of pieces and the fraction
  // of its points with phi > 0 outside the largest, over all processes
  // (collective).
  struct Pieces {
    int count = 0;
    double outside_largest = 0;
  };
  std::vector<Pieces> cell_pieces();
  // numerics.patch_growth = "cell": every cell whose patch has grown above
  // `floor` and that fits a smaller size of the growth's ladder from `floor` up
  // with a tenth of that size to spare on each side (phi and its history) is
  // re-embedded in the smallest such patch. Local to each process. Returns the
  // number of cells shrunk here.
  int shrink_cells(int floor);
  // numerics.patch_growth = "cell": restore() gives each cell its saved patch
  // size, but at least L (the numerics.patch_size a resumed run asks for; 0, the
  // default: the saved size).
  void set_patch_floor(int L) { patch_floor_ = L; }
  // Cells whose patch grew (in place) or shrank since the start, on this process.
  long cells_grown() const { return cells_grown_; }
  long cells_shrunk() const { return cells_shrunk_; }
  long cells_grown_early() const { return cells_grown_early_; }  // of cells_grown(): numerics.patch_min
  const Comm& comm() const { return *comm_; }
  const Decomposition& decomposition() const { return decomp_; }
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
  // The local Jacobian d mu_k(x) / d phi_k(x) of the terms (or of `term`),
  // without the -kappa Laplace(phi) part (EnergyTerm::add_local_jacobian).
  Field local_jacobian(int k, const std::string& term = "");
  // Names of the energy terms in output order.
  std::vector<std::string> energy_names() const;

  // Diagnostic of the implicit step's iteration (bench/map_spectrum.cpp;
  // docs/numerics.md, "The spectrum of the map"). From the current state, a
  // try of step tau is solved to a fixed-point update of 1e-10 (plain
  // iteration counts of the default controls are taken first); at that fixed
  // point U* the largest eigenvalues of the linearisation E = dG/dU of the map
  // U -> G(U) (Anderson mixing aside) are estimated by Arnoldi's method with
  // finite differences, and the try is undone: the state is as before. The
  // plain iteration's error is multiplied by E, so eigenvalues near 1 are the
  // modes the iteration is slow on. Implicit scheme, one process.
  struct MapMode {
    double re = 0, im = 0;                      // the eigenvalue (Ritz value)
    double residual = 0;                        // Arnoldi's estimate of its residual
    std::vector<std::pair<int, double>> cells;  // (cell id, share of the mode's squared norm), largest first
    double phi_at_peak = 0;                     // phi of U* where the mode's largest component sits (in cells[0])
    double others_B_at_peak = 0;                // the other cells' sum of B there (their interfaces)
    // The mode as a translation of the two leading cells' facing interfaces
    // along the line of their centres (from cells[0] toward cells[1]):
    // amplitude of each (units of the mode; the same sign = both move the same
    // way) and the share of each cell's facing part explained by it.
    double shift0 = 0, shift1 = 0, explained0 = 0, explained1 = 0;
    // The two leading cells' components at the grid points both patches hold:
    // sum y0 y1 / sqrt(sum y0^2 sum y1^2) (-1: one cell gains phi where the
    // other loses it, as when their common interface moves; +1: both gain).
    double correlation = 0;
    int extent = 0;  // grid points (of all cells) that hold 90 % of the mode's squared norm
    // The mode on the two leading cells where it exceeds 1 % of its largest
    // value: (grid x, grid y, cell id, component, phi of U*).
    std::vector<std::array<double, 5>> samples;
  };
  struct MapSpectrum {
    double te = 0;                    // the step's implicit weight (BDF2: tau (1 + r) / (1 + 2 r))
    int iterations_default = 0;       // the try at the default controls (-1: did not converge)
    int iterations_plain = 0;         // the same without Anderson mixing (-1: did not converge)
    int iterations_tight = 0;         // the solve to 1e-10 (Anderson mixing)
    double fixed_point_residual = 0;  // max |G(U*) - U*|
    std::vector<MapMode> modes;       // largest |eigenvalue| first
  };
  // With stiffness_at_solution, the multigrid operators are set up again at U*
  // (what numerics.mg_relinearize approaches) instead of the try's predictor.
  MapSpectrum map_spectrum(double tau, int krylov_dim, int n_modes, bool stiffness_at_solution = false);

  // Benchmark aid: the forward and backward FFT of every cell's patch (on a
  // copy), parallel as in step(), without the rest of the step.
  void fft_only_pass();

  // The current state as an io::Frame (level sets in single precision); on
  // several processes the frame holds the cells of this process only and
  // frame_header() the rest (collective: the energies are summed).
  io::Frame frame();
  io::Frame frame_header();
  // This process's cells with ids in [first, last) as frame records.
  std::vector<io::CellRecord> frame_cells(int first, int last) const;
  io::TrajectoryLayout layout() const;
  // The whole state (one process only: see checkpoint_part for several).
  io::Checkpoint checkpoint(long n_frames) const;
  // The checkpoint arrays of this process's cells with ids in [first, last):
  // per-cell keys, the cells' values one after the other in id order, and the
  // ids they belong to in `ids`; checkpoint_header() the arrays of the run.
  io::Checkpoint checkpoint_part(int first, int last, std::vector<int>& ids) const;
  io::Checkpoint checkpoint_header(long n_frames) const;
  // Values per cell of each per-cell checkpoint array.
  std::map<std::string, std::size_t> checkpoint_cell_sizes() const;
  // Restores a checkpoint; on several processes each keeps the cells it owns
  // (by the checkpoint's centres of mass), whatever the process count that wrote it.
  void restore(const io::Checkpoint& cp);
  // The same from the file, reading only this process's cells.
  void restore(const io::CheckpointReader& r);

 private:
  void init_common();
  void init_work();
  void size_work(int i);  // cell i's work arrays, zero, on its patch
  // The patch solves (the implicit map's FFT and multigrid solves, the model's)
  // for every patch size a local cell has; serial (FFTW plans).
  void prepare_patch_sizes();
  // Re-embeds cell i's patch arrays in a centred patch of side L (larger: padded
  // with each array's far-field value; smaller: the cell must fit) and sizes
  // its work arrays; serial.
  void resize_cell(int i, int L);
  void fit_cells_between_steps();    // numerics.patch_min (implicit_accept)
  int fitted_patch(int need) const;  // numerics.patch_min
  // Restores the cells `ids`, whose arrays cp holds in that order.
  void restore_cells(const io::Checkpoint& cp, const std::vector<int>& ids);
  // Cells whose centre left this process's block go to its owner (several processes).
  void migrate();
  // The failure of the cell with the lowest id among all processes ("" = none).
  std::string agree_failure(const std::vector<std::string>& local) const;
  double global_max(double v);
  std::function<void(SumFields&)> timed_halo_exchange();
  void ensure_sums();
  void own_contributions(int i);
  void gather_others(int i);
  void advect_cell(int i);
  void assemble_model_sums();
  void update_cell(int i, bool passive, std::string& failure);
  // Moves cell i's patch onto its centre of mass when it is more than `tolerance` points off.
  void recentre(int i, double tolerance = 0.5);
  void measure_com(int i, std::array<double, 2>& com) const;
  // The advection term A of cell i's velocity field (v0 not applied) at its
  // phi, in numerics.advection's form ("corrected": the change of int phi given
  // back at the interface); s1, s2 are scratch.
  void advection_term(int i, Field& s1, Field& s2, Field& A) const;
  // numerics.image_correction: sets cell i's image field from the moment of its
  // motion over the last step less its advection's part (none when passive),
  // after its velocity is measured (images.hpp).
  void set_image_field(int i, bool passive);
  // The implicit scheme (implicit_step.cpp).
  void implicit_setup();
  bool implicit_try(double tau, bool passive, std::string& failure, double& error, int& iterations);
  void implicit_map(int i, double te, bool passive, double& residual);
  void anderson_mix(int iteration);
  // One sweep of the fixed-point map over every cell not held fixed
  // (numerics.freeze_tol), each cell's update in cell_residual_: all from the
  // current iterate, or colour by colour (numerics.cell_sweep = "colored"),
  // each colour's map output unpacked into its cells for the colours after it.
  void map_sweep(double te, bool passive);
  // numerics.cell_sweep = "colored": colours the cells (colour_, n_colours_) so
  // that touching cells differ, greedily in cell order over all processes.
  void colour_cells();
  void implicit_accept(double tau, bool passive);
  void implicit_reject();
  // numerics.patch_growth = "cell", after a try that put a cell's phi > 0 on
  // its patch's outer ring: each such cell below the run's patch size gets the
  // next size of the ladder (at most the run's). False (on every process) if
  // one of them already has the run's size: the run's size must grow.
  bool grow_edge_cells();
  void implicit_step(bool passive, double tau_cap);
  double implicit_te(double tau) const;        // the implicit weight te of a step tau (BDF2 or BE)
  double planned_tau() const;                  // the next try: tau_next_ within BDF2's step ratio
  bool stalled(const std::vector<double>& residuals) const;  // numerics.stall_exit: give the try up
  double landing_cap(double remaining) const;  // the step that lands on a target `remaining` away
  void stabilized_step();

  io::Params params_;
  SimConfig cfg_;
  std::shared_ptr<const Comm> comm_;
  Decomposition decomp_;
  int anderson_k_ = 0;  // differences held by every cell's Anderson history
  std::vector<CellState> cells_;
  std::vector<CellWork> work_;
  TermList terms_;
  std::unique_ptr<ActivityModel> model_;
  std::unique_ptr<PatchSolver> solver_;
  std::unique_ptr<PatchSolver> precond_;      // linearized scheme's preconditioner
  std::map<int, std::unique_ptr<SpectralSolver>> spectral_;  // implicit scheme's solves, by patch size
  std::unique_ptr<MultigridData> multigrid_;  // implicit scheme's multigrid preconditioner (if chosen)
  long cells_grown_ = 0, cells_shrunk_ = 0,
       cells_grown_early_ = 0;                // numerics.patch_growth = "cell": patches resized in place
  int patch_floor_ = 0;                       // set_patch_floor
  bool multigrid_stale_ = true;                // the operators are set up again at a try's first map
  bool freezing_ = false;  // inside a try with numerics.freeze_tol: ensure_sums skips cells held fixed
  // numerics.cell_sweep = "colored": each local cell's colour, the number of
  // colours, and the colour being mapped (-1: all), for which alone
  // ensure_sums gathers the others' sums.
  std::vector<int> colour_;
  int n_colours_ = 1, sweep_colour_ = -1;
  double t_ = 0.0;                            // simulated time
  int history_ = 0;                           // accepted implicit steps held in phi_prev (1) and phi_prev2 (2)
  double tau_prev_ = 0.0, tau_prev2_ = 0.0;   // the last two accepted steps
  double tau_next_ = 0.0;                     // the step control's proposal
  StepStats stats_;
  bool failure_kept_state_ = false, failure_patch_edge_ = false;
  std::vector<double> cell_residual_, cell_error_;
  std::vector<std::string> cell_failure_;
  double kappa_ = 0, linear_ = 0;
  std::vector<int> krylov_iterations_;
  std::map<std::string, double> phase_;
  SumFields sums_;
  SumFields model_sums_;  // the model's own sum channels (if any)
  bool sums_current_ = false;
  long step_ = 0;
  int n_threads_ = 1;
  struct Scratch {
    Field mu, g, lap, rhs, tmp, adv;
  };
  std::vector<Scratch> scratch_;  // per-thread work arrays
};

}  // namespace cellfield::solver
