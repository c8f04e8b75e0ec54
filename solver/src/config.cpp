#include "cellfield/solver/config.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/models.hpp"
#include "cellfield/solver/terms.hpp"
#include "multigrid.hpp"
#include "patch_sizes.hpp"
#include "terms/confinement.hpp"

namespace cellfield::solver {

io::ParamRegistry solver_parameters() {
  io::ParamRegistry r;
  const double inf = std::numeric_limits<double>::infinity();
  r.integer("run.seed", 1, 0, 4294967295L, "1", "seed of every random stream (initial condition, noise)")
      .real("run.t_end", 100.0, 0.0, 1e9, "time", "simulated time to run to")
      .real("domain.lx", 100.0, 1e-3, 1e6, "length", "box width")
      .real("domain.ly", 100.0, 1e-3, 1e6, "length", "box height")
      .text("domain.boundary", "periodic", {"periodic"}, "boundary condition of the box")
      .retire("the box is always periodic; the key only had the value \"periodic\" and was never read")
      .real("numerics.h", 0.15, 1e-4, 10.0, "length", "grid spacing (default = eps: the interface spans ~4 points)")
      .real("numerics.tau", 0.05, 1e-7, 10.0, "time",
            "time step of the stabilized and linearized schemes; the implicit scheme's largest step (its fixed "
            "step with numerics.adaptive = false)")
      .flag("numerics.adaptive", true, "implicit scheme: choose each step from the local error estimate")
      .real("numerics.tau_start", 1e-3, 1e-7, 10.0, "time", "implicit scheme: the first step (at most numerics.tau)")
      .real("numerics.tau_min", 1e-6, 1e-12, 10.0, "time",
            "implicit scheme: smallest step; a step that needs less stops the run with an error")
      .real("numerics.error_tol", 0.1, 1e-9, 1.0, "1",
            "implicit scheme: tolerated local error of phi per step (max-norm, estimated from the predictor)")
      .real("numerics.iteration_tol", 0.0, 0.0, 1.0, "1",
            "implicit scheme: the fixed-point iteration stops when no value of phi or of a model field changes by "
            "more (0: 1e-3 with the multigrid preconditioner, 3e-4 with the FFT map)")
      .flag("numerics.stall_exit", true,
            "implicit scheme, adaptive steps: give up a try early when the fixed-point iteration's contraction, "
            "measured over its last iterations, would not reach numerics.iteration_tol within "
            "numerics.max_iterations (the try is then retried with half the step, as at the limit)")
      .integer("numerics.max_iterations", 40, 1, 10000, "1",
               "implicit scheme: fixed-point iterations per try; a try that needs more is repeated with half the step")
      .integer("numerics.anderson_depth", 5, 0, 50, "1",
               "implicit scheme: iterates that Anderson mixing combines (0 = plain fixed-point iteration)")
      .text("numerics.anderson", "global", {"cell", "global"},
            "implicit scheme: Anderson mixing per cell (cell) or one combination for all cells (global)")
      .text("numerics.cell_sweep", "jacobi", {"jacobi", "colored"},
            "implicit scheme: every fixed-point iteration maps all cells from the same iterate (jacobi), or the "
            "cells colour by colour, touching cells in different colours, each colour reading the new iterate of "
            "the colours before it (colored)")
      .text("numerics.preconditioner", "auto", {"auto", "fft", "multigrid"},
            "implicit scheme: the fixed-point map's linear solve: one multigrid V-cycle of the step's linearisation "
            "with the local stiffness (multigrid; needs numerics.patch_size = m x 2^k, m <= 16), the "
            "constant-coefficient FFT solve (fft, the earlier default), or multigrid where the patch size allows "
            "it and fft otherwise (auto)")
      .integer("numerics.mg_relinearize", 0, 0, 1000, "iterations",
               "implicit scheme, multigrid map: the V-cycle's operator (the local stiffness) is evaluated again at "
               "the current iterate every N fixed-point iterations (0: once per try, at the predictor)")
      .real("numerics.freeze_tol", 0.3, 0.0, 1.0, "1",
            "implicit scheme: a cell whose fixed-point update falls below this fraction of numerics.iteration_tol "
            "is held fixed (not mapped, not mixed) until every other cell has converged; then all cells are mapped "
            "again and the try converges only if all of them meet the tolerance (0: every cell every iteration)")
      .integer("numerics.patch_size", 160, 8, 4096, "points", "side of each cell's square patch")
      .integer("numerics.patch_min", 0, 0, 4096, "points",
               "implicit scheme, numerics.patch_growth = \"cell\": the smallest patch a cell's own patch shrinks "
               "to, below numerics.patch_size: after every accepted step (and at output times) a cell shrinks to "
               "the smallest size from this up that the map takes and that holds it with a sixteenth of its side "
               "to spare on each side, and grows to that size once it comes within a thirty-second of its side of "
               "the edge (0: numerics.patch_size, no patch below it; docs/numerics.md)")
      .text("numerics.growth_padding", "auto", {"auto", "rest", "far_field"},
            "implicit scheme, numerics.patch_growth = \"cell\": what the points a cell's patch gains when it grows "
            "between steps or after a try hold: rest = -1, the field at rest, standing for the domain beyond the "
            "patch (or the array's far field where that is lower); far_field = the far-field value of the smaller "
            "patch (the earlier rule), which locks in the far field's rise while a cell is pressed and makes it "
            "climb over repeated growths; auto = rest with numerics.patch_min > 0, far_field otherwise "
            "(docs/numerics.md)")
      .text("numerics.image_correction", "off", {"off", "on"},
            "on: replace the field that the periodic copies of each cell's patch add to its chemical potential when "
            "the Cahn-Hilliard flux moves the cell (a dipole) by that of the box's copies, as on the whole domain "
            "(trajectories 5-10 times closer to the whole box's over a few time units; in long runs it let a "
            "stretched cell grow to most of the box, docs/numerics.md, \"The patch's periodic images\"); off: the "
            "patch's own images")
      .real("numerics.image_taper", 0.0, 0.0, 1e6, "length",
            "with numerics.image_correction = \"on\": the correction is whole while the cell (phi > -0.9) stays "
            "this far from its patch's edge and falls linearly to zero at half of it, since its source sits on "
            "the patch's seam (0: an eighth of the cell's patch side; a patch that holds its cell closely, "
            "numerics.patch_min, needs a distance of a few grid spacings instead, docs/numerics.md)")
      .flag("numerics.grow_patch", true,
            "implicit scheme: a cell that reaches its patch edge makes `cellfield run` grow every patch (by at least "
            "a fifth, to a size the preconditioner takes) and go on from the last accepted step, as --resume with a "
            "larger numerics.patch_size does; false: the run stops there (exit 4), that state in the checkpoint")
      .text("numerics.patch_growth", "cell", {"cell", "all"},
            "implicit scheme, with numerics.grow_patch: cell = only the cell that reaches its patch edge gets a "
            "larger patch (in place, up to the largest patch of the run; beyond it every patch may take the new "
            "size, and the run goes on as with all), and a grown cell's patch shrinks back at an output time when "
            "the cell fits a smaller one with a tenth to spare (numerics.shrink_patch); no cell's patch is ever "
            "smaller than numerics.patch_size (but see numerics.patch_min). all = every patch grows together (the "
            "earlier rule)")
      .flag("numerics.shrink_patch", true,
            "implicit scheme, with numerics.grow_patch: patches that have grown shrink back to numerics.patch_size "
            "at an output or checkpoint time when every cell fits in it with a tenth of its side to spare on each "
            "side (as --resume with the smaller size does; the trajectory keeps the largest size, later frames "
            "padded with each array's far-field value)")
      .real("numerics.stabilization", 1000.0, 0.0, 1e8, "1/time*length^2",
            "S: the constant part of the stabilized step's operator (>= stiffness of the explicit terms), and of the "
            "implicit scheme's fixed-point map")
      .text("numerics.scheme", "implicit", {"implicit", "stabilized", "linearized"},
            "time step: implicit (BDF2 solved to convergence, adaptive), stabilized (Lie splitting, one FFT solve "
            "per step) or linearized (splitting, implicit local linearisation, BiCGSTAB)")
      .real("numerics.krylov_tol", 1e-9, 1e-14, 1e-2, "1", "relative tolerance of the linearized scheme's BiCGSTAB")
      .integer("numerics.krylov_max_iter", 60, 1, 10000, "1", "iteration limit of the linearized scheme's BiCGSTAB")
      .text("numerics.advection", "corrected", {"corrected", "conservative", "advective"},
            "varying velocities: v.grad phi with its area change given back at the interface (corrected), "
            "flux form 2 div(phit v) (conservative), or v.grad phi as written (advective)")
      .real("physics.eps", 0.15, 1e-4, 100.0, "length", "interface width parameter epsilon")
      .real("physics.v0", 0.0, 0.0, 1e6, "length/time", "activity: scale of the self-propulsion velocity")
      .integer("init.n_cells", 100, 1, 1000000, "1", "number of cells")
      .real("init.packing", 0.9, 0.01, 1.2, "1",
            "area fraction of the box the initial cells cover (or their discs: init.packing_target); sets their "
            "radius")
      .real("init.radius", 0.0, 0.0, 1e6, "length", "initial disc radius (0 = from init.packing)")
      .text("init.method", "lattice", {"lattice", "random", "file"},
            "lattice: jittered triangular-like lattice; random: random sequential placement; file: CSV x,y[,r,theta]")
      .text("init.file", "", {}, "CSV with columns x,y and optionally r, theta (init.method = file)")
      .real("init.jitter", 0.1, 0.0, 0.5, "1", "lattice jitter as a fraction of the lattice spacing")
      .text("init.shape", "clipped", {"clipped", "disc"},
            "clipped: each disc cut back to its Voronoi cell less init.gap, so that no two cells start overlapped "
            "(overlapped interfaces never separate); disc: plain discs")
      .real("init.gap", 0.3, 0.0, 1e6, "length",
            "init.shape = clipped: least distance between the phi = 0 lines of two "
            "neighbouring cells at the start")
      .text("init.packing_target", "covered", {"covered", "discs"},
            "init.shape = clipped: covered = init.packing is the fraction of the box (of a confinement's inside, "
            "the cells then cut at the wall too) that the cut cells cover at the start, their common radius "
            "chosen to give it; discs = the discs' total area before the cut (docs/numerics.md, \"Initial "
            "conditions\")")
      .text("init.area_target", "start", {"start", "disc"},
            "target area of the area constraint (physics.Ar): start = the cell's area as created (clipped); disc = "
            "the uncut disc's, so that the cells fill init.packing of the box (slow: docs/models.md)")
      .real("init.relax_time", 2.0, 0.0, 1e6, "time", "passive relaxation (v0 = 0) before t = 0")
      .real("output.dt", 1.0, 0.0, 1e9, "time", "interval between trajectory frames")
      .real("output.checkpoint_dt", 50.0, 0.0, 1e9, "time", "interval between checkpoints (0 = only at the end)")
      .integer("output.compression", 4, 0, 9, "1", "deflate level of the phase-field patches (0 = none)")
      .text("output.level_sets", "compact", {"compact", "full"},
            "trajectory patches: compact (the box where phi departs from the cell's far field by more than "
            "output.level_set_tolerance, int16 in steps of 2^-14) or full (every patch point, float32); "
            "docs/file-format.md")
      .real("output.level_set_tolerance", 0.01, 0.0, 1.0, "1",
            "output.level_sets = compact: phi within this of the cell's far-field value (outside the box) is stored "
            "as that value")
      .text("model.name", "random", {}, "activity model (see docs/models.md)");
  (void)inf;
  // Each energy term declares its own keys (terms.cpp).
  for (const auto& t : term_registry()) t.declare(r);
  // A model's own keys apply to that model only.
  for (const auto& m : model_registry()) {
    const std::size_t first = r.specs().size();
    m.declare(r);
    std::vector<std::string> own;
    for (std::size_t k = first; k < r.specs().size(); ++k) own.push_back(r.specs()[k].key);
    for (const auto& k : own) r.applies_when(k, "model.name", {m.name});
  }
  // Keys that apply to one choice only: set under another, they are reported
  // as unused (docs/models.md, "Parameters that do not apply").
  for (const char* k :
       {"numerics.adaptive", "numerics.tau_start", "numerics.tau_min", "numerics.error_tol", "numerics.iteration_tol",
        "numerics.max_iterations", "numerics.anderson_depth", "numerics.anderson", "numerics.preconditioner",
        "numerics.cell_sweep", "numerics.grow_patch", "numerics.shrink_patch", "numerics.patch_growth",
        "numerics.patch_min", "numerics.growth_padding", "numerics.mg_relinearize", "numerics.stall_exit",
        "numerics.freeze_tol"})
    r.applies_when(k, "numerics.scheme", {"implicit"});
  for (const char* k : {"numerics.krylov_tol", "numerics.krylov_max_iter"})
    r.applies_when(k, "numerics.scheme", {"linearized"});
  r.applies_when("init.file", "init.method", {"file"});
  r.applies_when("init.jitter", "init.method", {"lattice"});
  r.applies_when("numerics.image_taper", "numerics.image_correction", {"on"});
  r.applies_when("init.gap", "init.shape", {"clipped"});
  r.applies_when("init.packing_target", "init.shape", {"clipped"});
  r.applies_when("output.level_set_tolerance", "output.level_sets", {"compact"});
  return r;
}

ParamDifference resume_difference(const io::Params& now, const std::string& saved_toml, const std::string& source) {
  const io::ParamRegistry reg = solver_parameters();
  const io::Params saved = io::parse_params(reg, saved_toml, source);
  for (const auto& [k, v] : now.values()) {
    // A key that does nothing in this run (its condition does not hold, e.g. a
    // confinement's radius without a confinement) cannot make it differ; a
    // run's config.toml leaves such keys out.
    if (!now.applies(reg, k)) continue;
    // The run may be extended; the patches are re-embedded on resume
    // (Simulation::restore) and the trajectory's level sets rewritten.
    if (k == "run.t_end" || k == "numerics.patch_size" || k == "numerics.grow_patch" || k == "numerics.shrink_patch" ||
        k == "numerics.patch_growth" || k == "numerics.patch_min" || k == "output.level_sets" ||
        k == "output.level_set_tolerance")
      continue;
    const auto it = saved.values().find(k);
    if (it == saved.values().end() || !(it->second == v))
      return {k, io::format_value(v), it == saved.values().end() ? "(absent)" : io::format_value(it->second)};
  }
  return {};
}

namespace {
long steps_for(const io::Params& p, const std::string& key, double tau) {
  const double t = p.real(key);
  const double n = t / tau;
  const long k = std::lround(n);
  if (std::abs(n - k) > 1e-6 * std::max(1.0, n))
    p.fail(key, fmt::format("{} is not a whole number of time steps (numerics.tau = {})", t, tau));
  return k;
}
}  // namespace

SimConfig SimConfig::from(const io::Params& p) {
  SimConfig c;
  c.eps = p.real("physics.eps");
  c.Ca = p.real("physics.Ca");
  c.In = p.real("physics.In");
  c.v0 = p.real("physics.v0");
  c.Ar = p.real("physics.Ar");
  c.tau = p.real("numerics.tau");
  c.stab = p.real("numerics.stabilization");
  c.patch = int(p.integer("numerics.patch_size"));
  c.image_correction = p.text("numerics.image_correction") == "on";
  c.image_taper = p.real("numerics.image_taper");
  c.interaction = p.text("numerics.interaction") == "full" ? InteractionForm::Full : InteractionForm::Local;
  const std::string scheme = p.text("numerics.scheme");
  c.scheme = scheme == "linearized"   ? Scheme::Linearized
             : scheme == "stabilized" ? Scheme::Stabilized
                                      : Scheme::Implicit;
  c.grow_cells =
      c.scheme == Scheme::Implicit && p.flag("numerics.grow_patch") && p.text("numerics.patch_growth") == "cell";
  auto& im = c.implicit;
  im.adaptive = p.flag("numerics.adaptive");
  im.mg_relinearize = int(p.integer("numerics.mg_relinearize"));
  im.tau_start = std::min(p.real("numerics.tau_start"), c.tau);
  im.tau_min = p.real("numerics.tau_min");
  im.error_tol = p.real("numerics.error_tol");
  {
    // The multigrid preconditioner halves the patch down to a grid of at most
    // kMaxCoarsest points a side (multigrid.hpp); "auto" takes it where that is possible.
    const std::string pre = p.text("numerics.preconditioner");
    const bool fits = PatchMultigrid::supports(c.patch);
    im.multigrid = pre == "multigrid" || (pre == "auto" && fits);
    if (c.scheme == Scheme::Implicit && pre == "multigrid" && !fits)
      p.fail("numerics.patch_size",
             fmt::format("{} = {} x 2^k cannot be coarsened to {} points or fewer, which numerics.preconditioner = "
                         "\"multigrid\" needs; use m x 2^k with m <= {} (e.g. 96, 128, 160, 192, 224, 256)",
                         c.patch, PatchMultigrid::coarsest(c.patch), PatchMultigrid::kMaxCoarsest,
                         PatchMultigrid::kMaxCoarsest));
  }
  c.patch_min = int(p.integer("numerics.patch_min"));
  if (c.patch_min > 0 && c.scheme == Scheme::Implicit) {
    if (!c.grow_cells)
      p.fail("numerics.patch_min",
             "applies only with numerics.grow_patch = true and numerics.patch_growth = \"cell\" (each cell's own "
             "patch); set it to 0 or use those");
    if (c.patch_min > c.patch)
      p.fail("numerics.patch_min",
             fmt::format("{} exceeds numerics.patch_size = {} (the patch every cell starts on)", c.patch_min, c.patch));
    if (c.patch_min % 2 != 0) p.fail("numerics.patch_min", "must be even");
    if (!patch_size_supported(c.patch_min, im.multigrid))
      p.fail("numerics.patch_min",
             im.multigrid ? fmt::format("{} is not m x 2^k with m <= {}, which the multigrid preconditioner needs "
                                        "(e.g. 80, 96, 112, 128)",
                                        c.patch_min, PatchMultigrid::kMaxCoarsest)
                          : fmt::format("{} has a prime factor above 7 (FFTW's fast sizes, e.g. 84, 96, 112, 120)",
                                        c.patch_min));
    if (c.patch_min == c.patch) c.patch_min = 0;
  }
  if (c.scheme != Scheme::Implicit) c.patch_min = 0;
  {
    const std::string pad = p.text("numerics.growth_padding");
    c.growth_pad_at_rest = pad == "rest" || (pad == "auto" && c.patch_min > 0);
  }
  // 0: the loosest tolerance that kept every case of the accuracy harness
  // within 2 % of its reference for the map in use (docs/numerics.md).
  im.iteration_tol = p.real("numerics.iteration_tol");
  if (im.iteration_tol == 0.0) im.iteration_tol = im.multigrid ? 1e-3 : 3e-4;
  im.max_iterations = int(p.integer("numerics.max_iterations"));
  im.stall_exit = p.flag("numerics.stall_exit");
  im.freeze = p.real("numerics.freeze_tol");
  im.anderson_depth = int(p.integer("numerics.anderson_depth"));
  im.anderson_global = p.text("numerics.anderson") == "global";
  im.colored = p.text("numerics.cell_sweep") == "colored";
  im.shift = c.stab;
  if (c.scheme == Scheme::Implicit && im.adaptive && im.iteration_tol > 0.1 * im.error_tol)
    p.fail("numerics.iteration_tol",
           fmt::format("{} is above a tenth of numerics.error_tol = {}: the error estimate would measure the "
                       "unfinished iteration, not the time step",
                       im.iteration_tol, im.error_tol));
  if (c.scheme == Scheme::Implicit && im.adaptive && im.tau_min > c.tau)
    p.fail("numerics.tau_min", fmt::format("{} exceeds numerics.tau = {}", im.tau_min, c.tau));
  const std::string adv = p.text("numerics.advection");
  c.advection = adv == "advective"      ? AdvectionForm::Advective
                : adv == "conservative" ? AdvectionForm::Conservative
                                        : AdvectionForm::Corrected;
  c.krylov_tol = p.real("numerics.krylov_tol");
  c.krylov_max_iter = int(p.integer("numerics.krylov_max_iter"));
  c.model = p.text("model.name");
  bool known = false;
  std::string names;
  for (const auto& m : model_registry()) {
    known = known || m.name == c.model;
    names += (names.empty() ? "" : ", ") + m.name;
  }
  if (!known) p.fail("model.name", fmt::format("unknown model \"{}\" (known: {})", c.model, names));
  c.seed = p.integer("run.seed");
  c.t_end = p.real("run.t_end");
  c.compression = int(p.integer("output.compression"));
  c.compact_level_sets = p.text("output.level_sets") == "compact";
  c.level_set_tolerance = p.real("output.level_set_tolerance");

  // numerics.h is the largest spacing allowed: the grid takes the smallest
  // number of points along x with spacing <= numerics.h, and the box height must
  // then be a whole number of those spacings (docs/numerics.md).
  const double lx = p.real("domain.lx");
  const double h = lx / std::ceil(lx / p.real("numerics.h") - 1e-9);
  auto cells_along = [&](const std::string& key) {
    const double L = p.real(key);
    const long n = std::lround(L / h);
    if (n < 4 || std::abs(n * h - L) > 1e-9 * L)
      p.fail(key,
             fmt::format("{} is not a whole number of grid spacings (h = {} from numerics.h and domain.lx)", L, h));
    // Robustness: refuse grids that cannot be allocated before trying.
    if (n > 32768)
      p.fail(key, fmt::format("{} / h = {} grid points along one side; at most 32768 are supported (raise numerics.h)",
                              L, n));
    return int(n);
  };
  c.grid.nx = cells_along("domain.lx");
  c.grid.ny = cells_along("domain.ly");
  c.grid.h = h;
  c.grid.periodic = true;
  if (c.patch > c.grid.nx || c.patch > c.grid.ny)
    p.fail("numerics.patch_size", fmt::format("{} points exceed the grid ({} x {})", c.patch, c.grid.nx, c.grid.ny));
  if (c.patch % 2 != 0) p.fail("numerics.patch_size", "must be even");

  c.output_dt = p.real("output.dt");
  c.checkpoint_dt = p.real("output.checkpoint_dt");
  if (c.scheme != Scheme::Implicit || !c.implicit.adaptive) {
    // Fixed steps: every output time must be a whole number of them.
    c.n_steps = steps_for(p, "run.t_end", c.tau);
    c.frame_every = c.output_dt > 0 ? steps_for(p, "output.dt", c.tau) : 0;
    if (c.output_dt > 0 && c.frame_every < 1) p.fail("output.dt", "shorter than one time step");
    c.checkpoint_every = c.checkpoint_dt > 0 ? steps_for(p, "output.checkpoint_dt", c.tau) : 0;
  }

  c.n_cells = int(p.integer("init.n_cells"));
  c.packing = p.real("init.packing");
  const std::string m = p.text("init.method");
  c.init = m == "lattice" ? InitMethod::Lattice : m == "random" ? InitMethod::Random : InitMethod::File;
  c.init_file = p.text("init.file");
  if (c.init == InitMethod::File && c.init_file.empty()) p.fail("init.file", "required when init.method = \"file\"");
  c.jitter = p.real("init.jitter");
  c.clip_discs = p.text("init.shape") == "clipped";
  c.init_gap = p.real("init.gap");
  c.area_target_disc = p.text("init.area_target") == "disc";
  c.packing_covered = p.text("init.packing_target") == "covered";
  c.radius_from_packing = p.real("init.radius") <= 0;
  c.relax_time = p.real("init.relax_time");
  c.radius = p.real("init.radius");

  // Confinement: the packing then refers to the area inside the wall.
  const std::string conf = p.text("domain.confinement");
  auto& cf = c.confinement;
  cf.kind = conf == "circle"   ? ConfinementKind::Circle
            : conf == "square" ? ConfinementKind::Square
            : conf == "mask"   ? ConfinementKind::Mask
                               : ConfinementKind::None;
  cf.Co = p.real("physics.Co");
  cf.cx = p.real("confinement.center_x") < 0 ? 0.5 * c.grid.lx() : p.real("confinement.center_x");
  cf.cy = p.real("confinement.center_y") < 0 ? 0.5 * c.grid.ly() : p.real("confinement.center_y");
  cf.radius =
      p.real("confinement.radius") > 0 ? p.real("confinement.radius") : 0.5 * std::min(c.grid.lx(), c.grid.ly());
  cf.mask = p.text("confinement.mask");
  double free_area = c.grid.lx() * c.grid.ly();
  if (cf.kind == ConfinementKind::Mask && cf.mask.empty())
    p.fail("confinement.mask", "required when domain.confinement = \"mask\"");
  if (cf.kind != ConfinementKind::None) {
    long inside = 0;
    cf.distance = std::make_shared<const std::vector<double>>(confinement_distance(c));
    for (double d : *cf.distance) inside += d < 0;
    cf.area = double(inside) * h * h;
    if (inside == 0) p.fail("domain.confinement", "no grid point lies inside the wall");
    free_area = cf.area;
  }
  if (c.radius <= 0) c.radius = std::sqrt(c.packing * free_area / (c.n_cells * M_PI));
  // A patch must hold a cell with room to deform: at least two interface widths
  // of margin on each side of the initial disc.
  const double margin = 2.0 * 4.0 * std::sqrt(2.0) * c.eps;
  if (c.init != InitMethod::File && c.patch * h < 2 * c.radius + margin)
    p.fail("numerics.patch_size",
           fmt::format("a patch of {} points ({:.4g} length units) is too small for cells of radius {:.3g}: "
                       "need at least {:.3g} length units",
                       c.patch, c.patch * h, c.radius, 2 * c.radius + margin));
  if (h > c.eps * 1.0000001)
    p.fail("numerics.h",
           fmt::format("{} exceeds physics.eps = {}: the diffuse interface would not be resolved", h, c.eps));
  return c;
}

}  // namespace cellfield::solver
