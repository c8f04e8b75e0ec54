#pragma once
// The solver's parameters: declared once here (name, default, range, unit,
// doc), then read into a typed SimConfig with the cross-key checks.
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/grid.hpp"
#include "cellfield/io/params.hpp"

namespace cellfield::solver {

enum class InteractionForm { Full, Local };
enum class InitMethod { Lattice, Random, File };
enum class ConfinementKind { None, Circle, Square, Mask };

// A wall around the cells (energy F_CO, docs/models.md): circle (2-norm) or
// square (max-norm) of `radius` (half side) about (cx, cy), or a mask image.
struct Confinement {
  ConfinementKind kind = ConfinementKind::None;
  double cx = 0.0, cy = 0.0, radius = 0.0;
  std::string mask;   // image file (inside = nonzero), kind == Mask
  double Co = 0.004;  // confinement number (weights F_CO by 1/Co)
  double area = 0.0;  // area inside the wall (grid points inside times h^2)
  // The signed distance to the wall on the grid, computed once by
  // SimConfig::from and shared by the copies (confinement_distance).
  std::shared_ptr<const std::vector<double>> distance;
};
enum class Scheme { Implicit, Stabilized, Linearized };

// The implicit scheme's controls (docs/numerics.md, "The implicit step").
struct ImplicitOptions {
  bool adaptive = true;         // numerics.adaptive: step size from the error estimate
  double tau_start = 1e-3;      // numerics.tau_start: the first step (never above numerics.tau)
  double tau_min = 1e-6;        // numerics.tau_min: below this the run stops with an error
  double error_tol = 0.1;       // numerics.error_tol: local error per step, max-norm of phi
  double iteration_tol = 1e-3;  // numerics.iteration_tol: max-norm of the last fixed-point update (0 in the
                                // file: 1e-3 with multigrid, 3e-4 with the FFT map)
  int max_iterations = 40;      // numerics.max_iterations
  bool stall_exit = true;       // numerics.stall_exit: give up a try predicted not to converge in time
  int anderson_depth = 5;       // numerics.anderson_depth (0 = plain fixed-point iteration)
  bool anderson_global = true;  // numerics.anderson = "global": one least-squares problem for all cells
  double shift = 1000.0;        // numerics.stabilization: the constant part of the map's operator
  int mg_relinearize = 0;       // numerics.mg_relinearize: the multigrid operator set up again every N iterations
  double freeze = 0.3;          // numerics.freeze_tol: a cell whose update falls below freeze * iteration_tol is
                                // not mapped again until the others converge (0: every cell every iteration)
  bool colored = false;         // numerics.cell_sweep = "colored": cells mapped colour by colour (contacts
                                // between colours see each other's new iterate), else all at once
  bool multigrid = true;        // numerics.preconditioner: the map's solve by a V-cycle (multigrid, or auto and
                                // a patch size it can coarsen), else by the constant-coefficient FFT solve
};
enum class AdvectionForm { Corrected, Conservative, Advective };

// Every parameter the solver, its terms and its models understand.
io::ParamRegistry solver_parameters();

// A key whose value differs between a run's parameters and those stored in its
// checkpoint (`saved_toml`, from `source`).
struct ParamDifference {
  std::string key, now, saved;  // values in TOML syntax; saved = "(absent)" if not stored
};
// The one rule of resuming (`run --resume`, `sweep`): every parameter must be
// the checkpoint's except run.t_end, which may be extended, numerics.patch_size
// (the patches are re-embedded) and output.level_sets /
// output.level_set_tolerance (how the trajectory stores them). Returns the
// first key that differs, or an empty key.
ParamDifference resume_difference(const io::Params& now, const std::string& saved_toml, const std::string& source);

// The values come from SimConfig::from; the initialisers repeat the declared
// defaults (config.cpp) only so that a default-constructed SimConfig agrees.
struct SimConfig {
  io::Grid grid;
  int patch = 160;  // patch side in grid points (numerics.grow_patch: the largest cell's)
  // numerics.patch_growth = "cell" (implicit scheme, numerics.grow_patch): each
  // cell's patch grows on its own, in place, up to `patch` (Simulation::step)
  // and shrinks back (Simulation::shrink_cells); otherwise every cell's is `patch`.
  bool grow_cells = true;
  // numerics.patch_min (0: none): with grow_cells, the smallest size a cell's
  // patch shrinks to, below numerics.patch_size; after every accepted step each
  // cell is re-fitted (Simulation::fit_cells_between_steps).
  int patch_min = 0;
  // numerics.growth_padding: the points a cell's patch gains in growing in
  // place are -1 (true) or the smaller patch's far field (Simulation::resize_cell).
  bool growth_pad_at_rest = false;
  bool image_correction = false;  // numerics.image_correction = "on" (images.hpp)
  double image_taper = 0.0;       // numerics.image_taper (length; 0: L/8 of each cell's patch)
  double tau = 0.05;     // numerics.tau (implicit scheme: the largest step)
  double stab = 1000.0;  // stabilisation S of the semi-implicit step
  double eps = 0.15, Ca = 0.018, In = 0.025, v0 = 0.0;
  double Ar = 1e-4;  // physics.Ar: area constraint number (0 = none)
  InteractionForm interaction = InteractionForm::Full;
  Scheme scheme = Scheme::Implicit;
  ImplicitOptions implicit;
  AdvectionForm advection = AdvectionForm::Corrected;
  double krylov_tol = 1e-9;
  int krylov_max_iter = 60;
  std::string model = "random";
  long seed = 1;
  double t_end = 100.0;
  long n_steps = 0, frame_every = 1, checkpoint_every = 0;  // fixed-step schemes only
  double output_dt = 1.0, checkpoint_dt = 50.0;
  int compression = 4;
  bool compact_level_sets = true;     // output.level_sets = "compact"
  double level_set_tolerance = 0.01;  // output.level_set_tolerance
  // Initial condition.
  int n_cells = 100;
  double packing = 0.9;
  InitMethod init = InitMethod::Lattice;
  std::string init_file;
  double jitter = 0.1;
  bool clip_discs = true;         // init.shape = clipped
  double init_gap = 0.3;          // init.gap
  bool area_target_disc = false;  // init.area_target = disc: the area constraint's target is the uncut disc's
  bool packing_covered = true;    // init.packing_target = covered (clipped cells, radius from the packing)
  bool radius_from_packing = true;  // init.radius = 0
  double relax_time = 2.0;
  double radius = 0.0;      // derived from packing unless set
  Confinement confinement;  // none unless domain.confinement is set

  // Builds and validates (cross-key checks name the offending keys).
  static SimConfig from(const io::Params& p);
};

}  // namespace cellfield::solver
