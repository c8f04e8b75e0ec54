#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/initial_conditions.hpp"
#include "central4.hpp"
#include "phase_timer.hpp"
#include "kernels.hpp"
#include "spectral_solver.hpp"
#include "terms/area.hpp"
#include "linearized_step.hpp"
#include "parallel/cell_bytes.hpp"
#include "parallel/halo.hpp"

namespace cellfield::solver {

namespace {
constexpr double kClamp = 1.0 - 1e-12;  // |phi| bound before artanh

}  // namespace

Simulation::Simulation(const io::Params& params, std::shared_ptr<const Comm> comm, std::array<int, 2> blocks)
    : params_(params), cfg_(SimConfig::from(params)), comm_(std::move(comm)) {
  if (comm_->size() > 1) decomp_ = Decomposition(cfg_.grid, cfg_.patch, comm_->size(), blocks);
  // Every process places every disc (cheap) and builds the cells of its block.
  const auto discs = initial_discs(cfg_);
  const int me = comm_->rank();
  cells_ = make_initial_cells(discs, cfg_, [&](int i) { return decomp_.owner(discs[i].x, discs[i].y) == me; });
  init_common();
}

Simulation::Simulation(const io::Params& params, std::vector<CellState> cells)
    : params_(params), cfg_(SimConfig::from(params)), comm_(serial_comm()), cells_(std::move(cells)) {
  cfg_.n_cells = int(cells_.size());
  for (int i = 0; i < int(cells_.size()); ++i)
    if (cells_[i].id < 0) cells_[i].id = i;
  init_common();
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;

void Simulation::init_common() {
  terms_ = make_terms(params_, cfg_);
  model_ = make_model(params_, cfg_);
  double kappa = 0.0, linear = 0.0;
  for (const auto& t : terms_) {
    kappa += t->implicit_kappa();
    linear += t->implicit_linear();
  }
  n_threads_ = std::max(1, omp_get_max_threads());
  const int L = cfg_.patch;
  solver_ = std::make_unique<PatchSolver>(L, cfg_.grid.h, cfg_.tau, cfg_.stab, linear, kappa, n_threads_);
  kappa_ = kappa;
  linear_ = linear;
  if (cfg_.scheme == Scheme::Linearized)
    precond_ = PatchSolver::linear_operator(L, cfg_.grid.h, cfg_.tau * linear, cfg_.tau * kappa, n_threads_);
  if (comm_->size() == 1) decomp_ = Decomposition(cfg_.grid, cfg_.patch, 1);
  const Window win = decomp_.window(comm_->rank());
  sums_ = SumFields(cfg_.grid, 2, win);
  if (comm_->size() > 1) sums_.complete = timed_halo_exchange();
  scratch_.resize(n_threads_);
  for (auto& s : scratch_)
    for (Field* f : {&s.mu, &s.g, &s.lap, &s.rhs, &s.tmp}) f->setZero(L * L);
  const auto names = model_->field_names();
  ModelContext ctx{cfg_.grid, cfg_.tau, step_, std::uint64_t(cfg_.seed)};
  for (int i = 0; i < n_local(); ++i) {
    auto& c = cells_[i];
    if (c.patch.size() != L) throw Error(fmt::format("internal: cell {} patch is not {}", c.id, L), ExitCode::internal);
    // The model fills what is not set yet (fields, a NaN direction).
    if (c.fields.size() != names.size()) c.fields.assign(names.size(), Field::Constant(L * L, std::nan("")));
    model_->init_cell(c.id, c, ctx);
    measure_com(i, c.com);
    if (!std::isfinite(c.area0)) c.area0 = smooth_area(c.patch.phi, cfg_.grid.h);
    // A patch more than a point off the cell's centre of mass is centred on it
    // (a cell cut back to its Voronoi polygon), so that the window of the
    // process owning the centre holds the patch (docs/parallel.md).
    if (std::isfinite(c.com[0])) recentre(i, 1.0);
  }
  const int nch = model_->n_sum_channels();
  if (nch > 0) {
    model_sums_ = SumFields(cfg_.grid, nch, win);
    if (comm_->size() > 1) model_sums_.complete = timed_halo_exchange();
  }
  if (cfg_.scheme == Scheme::Implicit) implicit_setup();
  init_work();
  // A cell whose centre of mass is not in the block of its disc's centre.
  migrate();
  sums_current_ = false;
}

void Simulation::init_work() {
  const int L = cfg_.patch, n = n_local(), nch = model_->n_sum_channels();
  work_.assign(n, CellWork{});
  for (auto& w : work_) {
    for (Field* f : {&w.w, &w.dw, &w.B, &w.dB, &w.others_w, &w.others_B}) f->setZero(L * L);
    if (nch > 0) {
      w.model_own.assign(nch, Field::Zero(L * L));
      w.model_sum.assign(nch, Field::Zero(L * L));
    }
  }
  krylov_iterations_.assign(n, 0);
  cell_residual_.assign(n, 0.0);
  cell_error_.assign(n, 0.0);
  cell_failure_.assign(n, "");
}

void Simulation::migrate() {
  if (comm_->size() == 1) return;
  const int me = comm_->rank();
  const auto adj = decomp_.adjacent(me);
  std::vector<Message> out(adj.size()), in(adj.size());
  for (std::size_t k = 0; k < adj.size(); ++k) {
    out[k].peer = in[k].peer = adj[k];
    out[k].tag = in[k].tag = 200;
  }
  std::vector<CellState> keep;
  keep.reserve(cells_.size());
  bool changed = false;
  for (auto& c : cells_) {
    const int owner = decomp_.owner(c.com[0], c.com[1]);
    if (owner == me) {
      keep.push_back(std::move(c));
      continue;
    }
    const auto it = std::find(adj.begin(), adj.end(), owner);
    if (it == adj.end())
      throw Error(fmt::format("internal: cell {} moved from process {} to {}, not a neighbour", c.id, me, owner),
                  ExitCode::internal);
    append_cell_bytes(c, out[std::size_t(it - adj.begin())].bytes);
    changed = true;
  }
  comm_->exchange(out, in);
  for (const auto& m : in) {
    std::size_t pos = 0;
    while (pos < m.bytes.size()) {
      keep.push_back(read_cell_bytes(m.bytes, pos));
      changed = true;
    }
  }
  std::sort(keep.begin(), keep.end(), [](const CellState& a, const CellState& b) { return a.id < b.id; });
  cells_ = std::move(keep);
  if (changed) init_work();
  sums_current_ = false;
}

std::string Simulation::agree_failure(const std::vector<std::string>& local) const {
  long long best = std::numeric_limits<long long>::max();
  std::string msg;
  for (std::size_t i = 0; i < local.size(); ++i)
    if (!local[i].empty() && cells_[i].id < best) best = cells_[i].id, msg = local[i];
  if (comm_->size() == 1) return msg;
  const long long none = std::numeric_limits<long long>::max();
  long long key = best == none ? none : best * comm_->size() + comm_->rank();
  comm_->min(&key, 1);
  if (key == none) return "";
  comm_->broadcast(msg, int(key % comm_->size()));
  mark_agreed();  // every process throws it
  return msg;
}

double Simulation::global_max(double v) {
  PhaseTimer t(phase_["reductions"]);
  comm_->max(&v, 1);
  return v;
}

std::function<void(SumFields&)> Simulation::timed_halo_exchange() {
  auto exchange = make_halo_exchange(comm_, decomp_);
  return [this, exchange](SumFields& s) {
    PhaseTimer t(phase_["halo exchange"]);
    exchange(s);
  };
}

std::vector<std::string> Simulation::energy_names() const {
  std::vector<std::string> n;
  for (const auto& t : terms_) n.push_back(t->name());
  if (!model_->energy_name().empty()) n.push_back(model_->energy_name());
  return n;
}

void Simulation::own_contributions(int i) {
  auto& w = work_[i];
  const Field& p = cells_[i].patch.phi;
  const bool second = cfg_.scheme == Scheme::Linearized;
  if (second && w.d2w.size() != p.size()) w.d2w.resize(p.size());
  kernels::interaction_functions(p.data(), int(p.size()), 3.0 / (cfg_.eps * std::sqrt(2.0)), w.w.data(), w.dw.data(),
                                 w.B.data(), w.dB.data(), second ? w.d2w.data() : nullptr);
}

void Simulation::gather_others(int i) {
  auto& w = work_[i];
  const auto& pl = cells_[i].patch.placement();
  sums_.gather_minus(0, pl, w.w.data(), w.others_w.data());
  sums_.gather_minus(1, pl, w.B.data(), w.others_B.data());
}

void Simulation::ensure_sums() {
  if (sums_current_) return;
  const int n = n_local();
  {
    PhaseTimer t(phase_["own w, B"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) own_contributions(i);
  }
  std::vector<io::PatchPlacement> pl(n);
  std::vector<std::vector<const double*>> contrib(2, std::vector<const double*>(n));
  for (int i = 0; i < n; ++i) {
    pl[i] = cells_[i].patch.placement();
    contrib[0][i] = work_[i].w.data();
    contrib[1][i] = work_[i].B.data();
  }
  {
    PhaseTimer t(phase_["assemble sums (incl. halo exchange)"]);
    sums_.assemble(pl, contrib);
  }
  PhaseTimer t(phase_["gather others"]);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) gather_others(i);
  sums_current_ = true;
}

void Simulation::measure_com(int i, std::array<double, 2>& com) const {
  // Weight max(phi, 0): the cell's interior, free of the far-field offset.
  const auto& c = cells_[i];
  const int L = c.patch.size();
  double sw = 0, sx = 0, sy = 0;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double v = c.patch.phi[b * L + a];
      if (v > 0) {
        sw += v;
        sx += v * a;
        sy += v * b;
      }
    }
  if (sw <= 0) {
    com = {io::kNaN, io::kNaN};
    return;
  }
  com = {(c.patch.placement().ox + sx / sw) * cfg_.grid.h, (c.patch.placement().oy + sy / sw) * cfg_.grid.h};
}

using central4::dx12h;
using central4::dy12h;

void Simulation::advect_cell(int i) {
  // Lie splitting, first part, explicit: phi* = phi^n - tau v0 A(phi^n). The
  // relaxation step then starts from phi* with its energy evaluated at phi*, so
  // the stabilisation damps the relaxation only and neither lags nor slows the
  // advection (docs/numerics.md). Fourth-order central differences: at h = eps
  // the interface spans ~4 points, where second order slowed a cell by ~15 %.
  auto& cell = cells_[i];
  auto& work = work_[i];
  auto& s = scratch_[omp_get_thread_num()];
  const int L = cfg_.patch;
  const double h = cfg_.grid.h, tau = cfg_.tau;
  const CellView view{cell, work, cfg_.grid};
  Field& phi = cell.patch.phi;
  model_->velocity(cell.id, view, work);
  if (work.uniform_velocity) cell.polarity = work.v;
  const double v0 = cfg_.v0;
  if (v0 == 0.0) return;
  const double c = tau * v0 / (12.0 * h);
  const double* p = phi.data();
  s.rhs = phi;
  double* o = s.rhs.data();
  if (work.uniform_velocity) {
    // A = v . grad phi (advective and conservative forms agree: div v = 0).
    const double vx = work.v[0] * c, vy = work.v[1] * c;
    for (int b = 0; b < L; ++b) {
      const double* r = p + b * L;
      const double *u1 = p + io::wrap_index(b + 1, L) * L, *u2 = p + io::wrap_index(b + 2, L) * L;
      const double *d1 = p + io::wrap_index(b - 1, L) * L, *d2 = p + io::wrap_index(b - 2, L) * L;
      double* orow = o + b * L;
      for (int a = 0; a < 2; ++a) orow[a] -= vx * dx12h(p, L, a, b) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
      for (int a = 2; a < L - 2; ++a)
        orow[a] -=
            vx * (8.0 * (r[a + 1] - r[a - 1]) - (r[a + 2] - r[a - 2])) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
      for (int a = L - 2; a < L; ++a)
        orow[a] -= vx * dx12h(p, L, a, b) + vy * (8.0 * (u1[a] - d1[a]) - (u2[a] - d2[a]));
    }
  } else {
    // A varying v: A = 2 div(phit v), phit = (1 + phi)/2 (conservative: the flux
    // form, which keeps int phi exact, the sum of a central difference over the
    // periodic patch vanishing), or v . grad phi as the equation is written
    // (docs/models.md).
    central4::advection12h(phi, work.vx, work.vy, cfg_.advection == AdvectionForm::Conservative, L, s.g, s.lap, s.tmp);
    s.rhs -= c * s.tmp;
    if (cfg_.advection == AdvectionForm::Corrected) {
      // This form changes int phi; give back the difference at the interface,
      // phi* += lambda (1 - phi*^2), lambda chosen so int phi* = int phi^n.
      const double lost = phi.sum() - s.rhs.sum();
      const double weight = (1.0 - s.rhs.square()).max(0.0).sum();
      if (weight > 0) s.rhs += (lost / weight) * (1.0 - s.rhs.square()).max(0.0);
    }
  }
  phi.swap(s.rhs);
}

void Simulation::update_cell(int i, bool passive, std::string& failure) {
  auto& cell = cells_[i];
  auto& work = work_[i];
  auto& s = scratch_[omp_get_thread_num()];
  const int L = cfg_.patch;
  const double h = cfg_.grid.h, tau = cfg_.tau;
  const CellView view{cell, work, cfg_.grid};
  Field& phi = cell.patch.phi;

  s.mu.setZero();
  for (const auto& t : terms_) t->add_explicit_mu(view, s.mu);
  model_->add_mu(view, s.mu);
  if (cfg_.scheme == Scheme::Linearized) {
    // Full mu(phi*) = explicit part + c phi - kappa Lap phi; rhs = tau Lap mu.
    laplacian(phi, L, h, s.lap);
    s.g = s.mu + linear_ * phi - kappa_ * s.lap;
    laplacian(s.g, L, h, s.rhs);
    s.rhs *= tau;
    // A = convex part of d mu_explicit / d phi (double well + interaction).
    const double ica = 1.0 / (cfg_.eps * cfg_.Ca), iin = 1.0 / cfg_.In;
    const double cB = 3.0 / (cfg_.eps * std::sqrt(2.0));
    s.tmp = (3.0 * phi.square() - 1.0) * ica + iin * cB * (3.0 * phi.square() - 1.0) * work.others_w;
    if (cfg_.interaction == InteractionForm::Full) s.tmp += iin * work.d2w * work.others_B;
    s.tmp = s.tmp.max(0.0);
    const auto st = solve_linearized(L, h, tau, kappa_, s.tmp, *precond_, omp_get_thread_num(), cfg_.krylov_tol,
                                     cfg_.krylov_max_iter, s.rhs);
    if (!(st.error <= cfg_.krylov_tol * 100)) {
      failure = fmt::format(
          "linearized step: BiCGSTAB did not converge for cell {} at step {} ({} iterations, "
          "relative residual {:.3g}); lower numerics.tau",
          cell.id, step_, st.iterations, st.error);
      return;
    }
    krylov_iterations_[i] = st.iterations;
    s.rhs -= s.rhs.mean();  // the exact solution has zero mean: keep int phi exact
    s.rhs += phi;
  } else {
    // rhs = phi + tau Lap(N(phi) - S phi): stabilised semi-implicit relaxation.
    s.g = s.mu - cfg_.stab * phi;
    // Fused: the right-hand side goes straight into the FFT input buffer.
    double* in = solver_->buffer(omp_get_thread_num());
    add_scaled_laplacian(phi.data(), s.g.data(), L, tau / (h * h), in);
    solver_->solve_buffer(omp_get_thread_num(), s.rhs);
  }

  // Blow-up check before the state changes.
  const double amax = s.rhs.abs().maxCoeff();
  if (!std::isfinite(amax) || amax > 2.0) {
    failure = fmt::format(
        "blow-up at step {} (t = {:.6g}) in cell {}: max |phi| = {:.3g}; "
        "lower numerics.tau or raise numerics.stabilization",
        step_, time(), cell.id, amax);
    return;
  }
  if (!passive) {
    const ModelContext ctx{cfg_.grid, tau, step_, std::uint64_t(cfg_.seed), t_};
    model_->advance(cell.id, cell, view, ctx);
  }
  phi.swap(s.rhs);

  // The cell must stay clear of its patch edge, or the patch is too small.
  double edge = -1.0;
  for (int k = 0; k < L; ++k) edge = std::max({edge, phi[k], phi[(L - 1) * L + k], phi[k * L], phi[k * L + L - 1]});
  if (edge > 0.0) {
    failure = fmt::format(
        "cell {} reached the edge of its {}x{} patch at step {} (t = {:.6g}); "
        "increase numerics.patch_size",
        cell.id, L, L, step_, time());
    return;
  }
  const auto old = cell.com;
  measure_com(i, cell.com);
  if (!std::isfinite(cell.com[0])) {
    failure = fmt::format("cell {} vanished (no phi > 0 left) at step {}", cell.id, step_);
    return;
  }
  cell.velocity = {(cell.com[0] - old[0]) / tau, (cell.com[1] - old[1]) / tau};
  recentre(i);
}

void Simulation::recentre(int i, double tolerance) {
  auto& c = cells_[i];
  const int L = c.patch.size();
  const double h = cfg_.grid.h;
  const double ex = c.com[0] / h - c.patch.placement().ox - L / 2, ey = c.com[1] / h - c.patch.placement().oy - L / 2;
  if (std::abs(ex) <= tolerance && std::abs(ey) <= tolerance) return;
  const int dx = int(std::lround(ex)), dy = int(std::lround(ey));
  if (dx == 0 && dy == 0) return;
  std::vector<Field*> f;
  for (auto& x : c.fields) f.push_back(&x);
  for (Field* x : {&c.phi_prev, &c.phi_prev2})
    if (x->size() == c.patch.phi.size()) f.push_back(x);
  for (auto& x : c.fields_prev)
    if (x.size() == c.patch.phi.size()) f.push_back(&x);
  c.patch.shift(dx, dy, f, scratch_[omp_get_thread_num()].tmp);
}

void Simulation::assemble_model_sums() {
  const int n = n_local(), nch = model_->n_sum_channels();
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const CellView v{cells_[i], work_[i], cfg_.grid};
    model_->sum_contributions(cells_[i].id, v, work_[i].model_own);
  }
  std::vector<io::PatchPlacement> pl(n);
  std::vector<std::vector<const double*>> contrib(nch, std::vector<const double*>(n));
  for (int i = 0; i < n; ++i) {
    pl[i] = cells_[i].patch.placement();
    for (int c = 0; c < nch; ++c) contrib[c][i] = work_[i].model_own[c].data();
  }
  model_sums_.assemble(pl, contrib);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < nch; ++c) model_sums_.gather(c, cells_[i].patch.placement(), work_[i].model_sum[c].data());
}

void Simulation::step() {
  if (cfg_.scheme == Scheme::Implicit) {
    implicit_step(false, std::numeric_limits<double>::infinity());
  } else {
    stabilized_step();
  }
}

double Simulation::planned_tau() const {
  // BDF2's step ratio stays at most 2.
  return history_ >= 1 ? std::min(tau_next_, 2.0 * tau_prev_) : tau_next_;
}

double Simulation::landing_cap(double remaining) const {
  // Land on the target: the last step takes what is left; when less than two
  // steps are left, two equal ones (no sliver of a step before the target).
  const double proposal = planned_tau();
  return remaining > proposal && remaining < 2.0 * proposal ? 0.5 * remaining : remaining;
}

long Simulation::advance_to(double t_target, long max_steps) {
  long taken = 0;
  const double slack = 1e-12 * std::max(1.0, std::abs(t_target));
  if (cfg_.scheme != Scheme::Implicit) {
    const long end = std::lround(t_target / cfg_.tau);
    while (step_ < end && (max_steps < 0 || taken < max_steps)) stabilized_step(), ++taken;
    return taken;
  }
  while (t_ < t_target - slack && (max_steps < 0 || taken < max_steps)) {
    const double remaining = t_target - t_;
    const double cap = landing_cap(remaining);
    const double before = t_;
    implicit_step(false, cap);
    if (std::abs(t_ - t_target) <= slack || (cap == remaining && t_ - before >= remaining)) t_ = t_target;
    ++taken;
  }
  return taken;
}

void Simulation::stabilized_step() {
  const int n = n_local();
  if (model_->n_sum_channels() > 0) assemble_model_sums();
  if (cfg_.v0 != 0.0 || !model_->field_names().empty()) {
    PhaseTimer t(phase_["advect"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) advect_cell(i);
    sums_current_ = false;
  }
  ensure_sums();
  std::vector<std::string> fail(n);
  {
    PhaseTimer t(phase_["relax (incl. FFT)"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) update_cell(i, false, fail[i]);
  }
  sums_current_ = false;
  if (const auto f = agree_failure(fail); !f.empty()) throw RuntimeFailure(f);
  ++step_;
  t_ = step_ * cfg_.tau;
  migrate();
}

void Simulation::relax(double duration, const std::function<void(double)>& progress) {
  if (cfg_.scheme == Scheme::Implicit) {
    // Passive steps with their own time and history; the run then starts
    // afresh (backward Euler, numerics.tau_start) at t = 0.
    const double t_run = t_;
    const long step_run = step_;
    history_ = 0;
    double t = 0;
    while (t < duration * (1 - 1e-12)) {
      const double remaining = duration - t;
      const double cap = landing_cap(remaining);
      try {
        implicit_step(true, cap);
      } catch (const RuntimeFailure& e) {
        throw RuntimeFailure(std::string("during init.relax_time: ") + e.what());
      }
      t += tau_prev_;
      if (progress) progress(std::min(t, duration));
    }
    t_ = t_run;
    step_ = step_run;
    history_ = 0;
    tau_next_ = cfg_.implicit.adaptive ? cfg_.implicit.tau_start : cfg_.tau;
    for (auto& c : cells_) c.velocity = {0, 0};
    return;
  }
  const long steps = std::lround(duration / cfg_.tau);
  for (long k = 0; k < steps; ++k) {
    ensure_sums();
    const int n = n_local();
    std::vector<std::string> fail(n);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) update_cell(i, true, fail[i]);
    sums_current_ = false;
    if (const auto f = agree_failure(fail); !f.empty()) throw RuntimeFailure("during init.relax_time: " + f);
    migrate();
  }
  for (auto& c : cells_) c.velocity = {0, 0};
}

double Simulation::mean_krylov_iterations() const {
  double s = 0;
  for (int k : krylov_iterations_) s += k;
  return krylov_iterations_.empty() ? 0.0 : s / krylov_iterations_.size();
}

void Simulation::fft_only_pass() {
  const int n = n_local();
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& s = scratch_[omp_get_thread_num()];
    s.rhs = cells_[i].patch.phi;
    solver_->transforms_only(s.rhs, omp_get_thread_num());
  }
}

std::map<std::string, double> Simulation::energies() {
  ensure_sums();
  const int n = n_local();
  const auto names = energy_names();
  const int nt = int(terms_.size());
  std::vector<double> e(std::size_t(n) * names.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const CellView v{cells_[i], work_[i], cfg_.grid};
    for (int k = 0; k < nt; ++k) e[std::size_t(i) * names.size() + k] = terms_[k]->energy(v);
    if (int(names.size()) > nt) e[std::size_t(i) * names.size() + nt] = model_->energy(v);
  }
  // Exact sums: the same whatever the split of the cells between processes.
  const auto sums = exact_sums(*comm_, e.data(), n, int(names.size()), n_cells());
  std::map<std::string, double> out;
  for (std::size_t k = 0; k < names.size(); ++k) out[names[k]] = sums[k];
  return out;
}

double Simulation::total_energy() {
  const auto e = energies();
  double s = 0;
  for (const auto& name : energy_names()) s += e.at(name);
  return s;
}

Field Simulation::chemical_potential(int k, const std::string& term) {
  ensure_sums();
  const auto& cell = cells_[k];
  const CellView v{cell, work_[k], cfg_.grid};
  const int L = cfg_.patch;
  Field mu = Field::Zero(L * L);
  double kappa = 0, linear = 0;
  for (const auto& t : terms_) {
    if (!term.empty() && t->name() != term) continue;
    t->add_explicit_mu(v, mu);
    kappa += t->implicit_kappa();
    linear += t->implicit_linear();
  }
  if (term.empty() || term == model_->energy_name()) model_->add_mu(v, mu);
  Field lap;
  laplacian(cell.patch.phi, L, cfg_.grid.h, lap);
  mu += linear * cell.patch.phi - kappa * lap;
  return mu;
}

io::TrajectoryLayout Simulation::layout() const {
  io::TrajectoryLayout l;
  l.grid = cfg_.grid;
  l.n_cells = n_cells();
  l.patch_size = cfg_.patch;
  l.model = model_->name();
  l.energy_terms = energy_names();
  l.cell_fields = model_->field_names();
  l.compression = cfg_.compression;
  l.level_sets = cfg_.compact_level_sets ? io::LevelSetStorage::compact : io::LevelSetStorage::full;
  l.level_set_tolerance = cfg_.level_set_tolerance;
  l.cell_scalars = model_->scalar_names();
  for (const auto& t : terms_) t->describe(l);
  if (cfg_.scheme == Scheme::Implicit)
    l.solver_stats = {"steps", "rejected_steps", "mean_tau", "min_tau", "max_tau", "mean_iterations", "max_iterations"};
  return l;
}

io::Frame Simulation::frame_header() {
  io::Frame f;
  f.grid = cfg_.grid;
  f.time = time();
  f.step = step_;
  f.energy = energies();
  return f;
}

std::vector<io::CellRecord> Simulation::frame_cells(int first, int last) const {
  const auto names = model_->field_names();
  const auto sn = model_->scalar_names();
  std::vector<io::CellRecord> out;
  for (int i = 0; i < n_local(); ++i) {
    const auto& c = cells_[i];
    if (c.id < first || c.id >= last) continue;
    auto& r = out.emplace_back();
    r.label = c.id;
    r.patch = c.patch.placement();
    r.phi.assign(c.patch.phi.data(), c.patch.phi.data() + c.patch.phi.size());
    r.com = c.com;
    r.velocity = c.velocity;
    r.polarity = c.polarity;
    r.orientation = c.theta;
    for (std::size_t q = 0; q < names.size(); ++q)
      r.fields[names[q]].assign(c.fields[q].data(), c.fields[q].data() + c.fields[q].size());
    const CellView v{c, work_[i], cfg_.grid};
    const auto sv = model_->scalar_values(v);
    for (std::size_t q = 0; q < sn.size() && q < sv.size(); ++q) r.scalars[sn[q]] = sv[q];
  }
  return out;
}

io::Frame Simulation::frame() {
  io::Frame f = frame_header();
  f.cells = frame_cells(0, n_cells());
  return f;
}

std::map<std::string, std::size_t> Simulation::checkpoint_cell_sizes() const {
  const std::size_t LL = std::size_t(cfg_.patch) * cfg_.patch;
  std::map<std::string, std::size_t> m{{"phi", LL},     {"theta", 1},    {"com", 2},
                                       {"velocity", 2}, {"polarity", 2}, {"area0", 1}};
  const auto names = model_->field_names();
  for (const auto& nm : names) m["field_" + nm] = LL;
  if (cfg_.scheme == Scheme::Implicit) {
    if (history_ >= 1) m["phi_prev"] = LL;
    if (history_ >= 2) m["phi_prev2"] = LL;
    if (history_ >= 1)
      for (const auto& nm : names) m["field_prev_" + nm] = LL;
  }
  return m;
}

io::Checkpoint Simulation::checkpoint_header(long n_frames) const {
  io::Checkpoint cp;
  cp.step = step_;
  cp.time = time();
  cp.n_frames = n_frames;
  cp.params_toml = params_.to_toml();
  // What the next step needs besides the state: the history of the BDF2
  // formula and the step control (docs/file-format.md).
  if (cfg_.scheme == Scheme::Implicit)
    cp.reals["implicit_control"] = {double(history_), tau_prev_, tau_prev2_, tau_next_};
  return cp;
}

io::Checkpoint Simulation::checkpoint_part(int first, int last, std::vector<int>& ids) const {
  io::Checkpoint cp;
  ids.clear();
  const auto sizes = checkpoint_cell_sizes();
  for (const auto& [k, n] : sizes) cp.reals[k];
  cp.ints["offset"];
  const auto names = model_->field_names();
  auto put = [](std::vector<double>& out, const Field& f) { out.insert(out.end(), f.data(), f.data() + f.size()); };
  for (const auto& c : cells_) {
    if (c.id < first || c.id >= last) continue;
    ids.push_back(c.id);
    put(cp.reals["phi"], c.patch.phi);
    cp.reals["theta"].push_back(c.theta);
    for (int d = 0; d < 2; ++d) {
      cp.reals["com"].push_back(c.com[d]);
      cp.reals["velocity"].push_back(c.velocity[d]);
      cp.reals["polarity"].push_back(c.polarity[d]);
    }
    cp.reals["area0"].push_back(c.area0);
    cp.ints["offset"].push_back(c.patch.placement().ox);
    cp.ints["offset"].push_back(c.patch.placement().oy);
    for (std::size_t q = 0; q < names.size(); ++q) put(cp.reals["field_" + names[q]], c.fields[q]);
    if (sizes.count("phi_prev")) put(cp.reals["phi_prev"], c.phi_prev);
    if (sizes.count("phi_prev2")) put(cp.reals["phi_prev2"], c.phi_prev2);
    if (sizes.count("phi_prev"))
      for (std::size_t q = 0; q < names.size(); ++q) put(cp.reals["field_prev_" + names[q]], c.fields_prev[q]);
  }
  return cp;
}

io::Checkpoint Simulation::checkpoint(long n_frames) const {
  if (comm_->size() > 1)
    throw Error("internal: Simulation::checkpoint on several processes (write it with write_checkpoint_parallel)",
                ExitCode::internal);
  io::Checkpoint cp = checkpoint_header(n_frames);
  std::vector<int> ids;
  io::Checkpoint part = checkpoint_part(0, n_cells(), ids);
  for (auto& [k, v] : part.reals) cp.reals[k] = std::move(v);
  for (auto& [k, v] : part.ints) cp.ints[k] = std::move(v);
  return cp;
}

namespace {
// A checkpoint written with patches of side L_old, its per-cell patch arrays
// (phi, its history, the model fields and theirs) re-embedded in patches of
// side L centred on the old ones (docs/file-format.md, "Resuming with another
// patch size"). A larger patch pads each array with its own far-field value
// (io::far_field_value); a smaller one keeps the centre, and is refused unless
// every cell (where phi departs from its far field by more than 0.01, in phi
// and its history) lies inside it.
io::Checkpoint reembed_checkpoint(const io::Checkpoint& cp, int n, int L_old, int L, const std::vector<int>& ids) {
  io::Checkpoint out = cp;
  const int d = (L - L_old) / 2;  // new point (a, b) is old point (a - d, b - d)
  const std::size_t LLo = std::size_t(L_old) * L_old, LL = std::size_t(L) * L;
  auto is_patch_array = [](const std::string& k) {
    return k == "phi" || k == "phi_prev" || k == "phi_prev2" || k.rfind("field_", 0) == 0;
  };
  if (L < L_old) {
    // Smallest centred patch that holds every cell: the points where phi (or
    // its history) departs from its far-field value by more than 0.01.
    int need = 0, worst = -1;
    for (const char* key : {"phi", "phi_prev", "phi_prev2"}) {
      auto it = cp.reals.find(key);
      if (it == cp.reals.end() || it->second.size() != std::size_t(n) * LLo) continue;
      for (int i = 0; i < n; ++i) {
        const double* v = it->second.data() + std::size_t(i) * LLo;
        const double far = io::far_field_value(v, L_old);
        int margin = L_old / 2;
        for (int b = 0; b < L_old; ++b)
          for (int a = 0; a < L_old; ++a)
            if (std::abs(v[std::size_t(b) * L_old + a] - far) > 0.01)
              margin = std::min({margin, a, b, L_old - 1 - a, L_old - 1 - b});
        const int size = L_old - 2 * margin;
        if (size > need) {
          need = size;
          worst = ids[i];
        }
      }
    }
    if (need > L)
      throw Error(
          fmt::format("--resume: numerics.patch_size = {} is smaller than the checkpoint's {} and cell {} does not fit "
                      "in it (where "
                      "its phi departs from its far field by more than 0.01 needs a centred patch of {} points); use "
                      "numerics.patch_size >= {}",
                      L, L_old, worst, need, need + need % 2));
  }
  for (auto& [key, v] : out.reals) {
    if (!is_patch_array(key) || v.size() != std::size_t(n) * LLo) continue;
    std::vector<double> w(std::size_t(n) * LL);
    for (int i = 0; i < n; ++i) {
      const double* src = cp.reals.at(key).data() + std::size_t(i) * LLo;
      double* dst = w.data() + std::size_t(i) * LL;
      std::fill(dst, dst + LL, io::far_field_value(src, L_old));
      for (int b = std::max(0, d); b < std::min(L, L_old + d); ++b)
        for (int a = std::max(0, d); a < std::min(L, L_old + d); ++a)
          dst[std::size_t(b) * L + a] = src[std::size_t(b - d) * L_old + (a - d)];
    }
    v.swap(w);
  }
  auto& off = out.ints.at("offset");
  for (auto& o : off) o -= d;
  return out;
}
}  // namespace

namespace {
// Arrays of a checkpoint that are not per cell.
bool whole_array(const std::string& key) { return key == "implicit_control"; }
}  // namespace

void Simulation::restore(const io::Checkpoint& cp) {
  const int n = n_cells();
  auto it = cp.reals.find("com");
  if (it == cp.reals.end() || it->second.size() != std::size_t(2 * n))
    throw InputError("checkpoint: 'com' missing or of the wrong size (different configuration?)");
  std::vector<int> ids;
  for (int i = 0; i < n; ++i)
    if (decomp_.owner(it->second[2 * i], it->second[2 * i + 1]) == comm_->rank()) ids.push_back(i);
  if (int(ids.size()) == n) return restore_cells(cp, ids);
  // Several processes: this one's cells only.
  io::Checkpoint sub;
  sub.step = cp.step;
  sub.time = cp.time;
  sub.n_frames = cp.n_frames;
  sub.params_toml = cp.params_toml;
  auto pick = [&](const auto& all, auto& out) {
    for (const auto& [key, v] : all) {
      auto& o = out[key];
      if (whole_array(key) || v.size() % std::size_t(n) != 0) {
        o = v;
        continue;
      }
      const std::size_t per = v.size() / std::size_t(n);
      for (int i : ids) o.insert(o.end(), v.begin() + std::size_t(i) * per, v.begin() + std::size_t(i + 1) * per);
    }
  };
  pick(cp.reals, sub.reals);
  pick(cp.ints, sub.ints);
  restore_cells(sub, ids);
}

void Simulation::restore(const io::CheckpointReader& r) {
  const int n = n_cells();
  if (r.size("com") != std::size_t(2 * n))
    throw InputError("checkpoint: 'com' missing or of the wrong size (different configuration?)");
  const auto com = r.reals("com", 0, std::size_t(2 * n));
  std::vector<int> ids;
  for (int i = 0; i < n; ++i)
    if (decomp_.owner(com[2 * i], com[2 * i + 1]) == comm_->rank()) ids.push_back(i);
  // This process's cells only, read cell by cell (docs/parallel.md, "Output").
  io::Checkpoint sub = r.header();
  for (const auto& key : r.real_keys()) {
    const std::size_t size = r.size(key);
    auto& o = sub.reals[key];
    if (whole_array(key) || size % std::size_t(n) != 0) {
      o = r.reals(key, 0, size);
      continue;
    }
    const std::size_t per = size / std::size_t(n);
    for (int i : ids) {
      const auto v = r.reals(key, std::size_t(i) * per, per);
      o.insert(o.end(), v.begin(), v.end());
    }
  }
  for (const auto& key : r.int_keys()) {
    const std::size_t size = r.size(key);
    auto& o = sub.ints[key];
    if (size % std::size_t(n) != 0) {
      o = r.ints(key, 0, size);
      continue;
    }
    const std::size_t per = size / std::size_t(n);
    for (int i : ids) {
      const auto v = r.ints(key, std::size_t(i) * per, per);
      o.insert(o.end(), v.begin(), v.end());
    }
  }
  restore_cells(sub, ids);
}

void Simulation::restore_cells(const io::Checkpoint& cp_in, const std::vector<int>& ids) {
  // The arrays of cp_in hold the cells `ids`, in that order.
  const int n = int(ids.size()), LL = cfg_.patch * cfg_.patch;
  // A checkpoint with another patch size (numerics.patch_size changed on
  // resume): its patches are re-embedded first.
  const io::Checkpoint* cpp = &cp_in;
  io::Checkpoint reembedded;
  if (auto it = cp_in.reals.find("phi"); it != cp_in.reals.end() && n > 0 && it->second.size() % std::size_t(n) == 0 &&
                                         cp_in.ints.count("offset") &&
                                         cp_in.ints.at("offset").size() == std::size_t(2 * n)) {
    const std::size_t per_cell = it->second.size() / std::size_t(n);
    const int L_old = int(std::lround(std::sqrt(double(per_cell))));
    if (L_old != cfg_.patch && L_old > 0 && std::size_t(L_old) * L_old == per_cell && (cfg_.patch - L_old) % 2 == 0) {
      reembedded = reembed_checkpoint(cp_in, n, L_old, cfg_.patch, ids);
      cpp = &reembedded;
    }
  }
  const io::Checkpoint& cp = *cpp;
  auto need = [&](const std::string& key, std::size_t size) -> const std::vector<double>& {
    auto it = cp.reals.find(key);
    if (it == cp.reals.end() || it->second.size() != size)
      throw InputError(fmt::format("checkpoint: '{}' missing or of the wrong size (different configuration?)", key));
    return it->second;
  };
  const auto& phi = need("phi", std::size_t(n) * LL);
  const auto& theta = need("theta", n);
  const auto& com = need("com", 2 * n);
  const auto& vel = need("velocity", 2 * n);
  const auto& pol = need("polarity", 2 * n);
  auto oit = cp.ints.find("offset");
  if (oit == cp.ints.end() || oit->second.size() != std::size_t(2 * n))
    throw InputError("checkpoint: 'offset' missing or of the wrong size");
  if (cfg_.scheme == Scheme::Implicit) {
    const auto& ctl = need("implicit_control", 4);
    history_ = int(ctl[0]);
    if (history_ < 0 || history_ > 2)
      throw InputError("checkpoint: 'implicit_control' holds a history depth outside 0-2");
    tau_prev_ = ctl[1];
    tau_prev2_ = ctl[2];
    tau_next_ = ctl[3];
  }
  const auto names = model_->field_names();
  // The cells of this process: those whose saved centre of mass lies in its
  // block, whatever the number of processes that wrote the checkpoint.
  std::vector<CellState> mine;
  auto slice = [&](const std::vector<double>& v, int i, Field& out) {
    out.resize(LL);
    std::copy(v.begin() + std::size_t(i) * LL, v.begin() + std::size_t(i + 1) * LL, out.data());
  };
  for (int i = 0; i < n; ++i) {
    CellState c;
    c.id = ids[i];
    c.patch = CellPatch(cfg_.patch, int(oit->second[2 * i]), int(oit->second[2 * i + 1]));
    slice(phi, i, c.patch.phi);
    c.theta = theta[i];
    c.com = {com[2 * i], com[2 * i + 1]};
    c.velocity = {vel[2 * i], vel[2 * i + 1]};
    c.polarity = {pol[2 * i], pol[2 * i + 1]};
    c.fields.resize(names.size());
    for (std::size_t q = 0; q < names.size(); ++q)
      slice(need("field_" + names[q], std::size_t(n) * LL), i, c.fields[q]);
    if (cp.reals.count("area0")) {
      c.area0 = need("area0", n)[i];
    } else {
      // Checkpoints before the area constraint: the target of the cell as built.
      for (const auto& old : cells_)
        if (old.id == c.id) c.area0 = old.area0;
      if (!std::isfinite(c.area0)) c.area0 = smooth_area(c.patch.phi, cfg_.grid.h);
    }
    if (cfg_.scheme == Scheme::Implicit) {
      if (history_ >= 1) slice(need("phi_prev", std::size_t(n) * LL), i, c.phi_prev);
      if (history_ >= 2) slice(need("phi_prev2", std::size_t(n) * LL), i, c.phi_prev2);
      if (history_ >= 1) {
        c.fields_prev.resize(names.size());
        for (std::size_t q = 0; q < names.size(); ++q)
          slice(need("field_prev_" + names[q], std::size_t(n) * LL), i, c.fields_prev[q]);
      }
    }
    mine.push_back(std::move(c));
  }
  cells_ = std::move(mine);
  init_work();
  step_ = cp.step;
  t_ = cfg_.scheme == Scheme::Implicit ? cp.time : step_ * cfg_.tau;
  sums_current_ = false;
}

}  // namespace cellfield::solver
