// The state of a Simulation as output: the trajectory's layout, frames (whole
// or by ranges of cell ids), checkpoints (whole or in parts) and restoring one,
// also with another patch size or process count (docs/file-format.md).
#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/flood_fill.hpp"
#include "cellfield/io/trajectory.hpp"
#include "patch_sizes.hpp"
#include "terms/area.hpp"

namespace cellfield::solver {

namespace {
// The side of the smallest patch centred on an L x L patch that holds the
// cell: the points where the array departs from its far-field value by more
// than 0.01.
int centred_extent(const double* v, int L) {
  const double far = io::far_field_value(v, L);
  int margin = L / 2;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a)
      if (std::abs(v[std::size_t(b) * L + a] - far) > 0.01) margin = std::min({margin, a, b, L - 1 - a, L - 1 - b});
  return L - 2 * margin;
}

// One patch array of side L_old re-embedded in a patch of side L centred on it:
// padded with the array's far-field value (io::far_field_value; with
// `at_rest`, -1 where that is higher: numerics.growth_padding = "rest") where
// L is larger, its centre kept where L is smaller.
void reembed_array(const double* src, int L_old, int L, double* dst, bool at_rest = false) {
  const int d = (L - L_old) / 2;  // new point (a, b) is old point (a - d, b - d)
  const double far = io::far_field_value(src, L_old);
  std::fill(dst, dst + std::size_t(L) * L, at_rest ? std::min(far, -1.0) : far);
  for (int b = std::max(0, d); b < std::min(L, L_old + d); ++b)
    for (int a = std::max(0, d); a < std::min(L, L_old + d); ++a)
      dst[std::size_t(b) * L + a] = src[std::size_t(b - d) * L_old + (a - d)];
}

double array_sum(const double* v, std::size_t n) {
  double s = 0;
  for (std::size_t k = 0; k < n; ++k) s += v[k];
  return s;
}

// After a re-embedding, a history array of phi (phi^{n-1}, phi^{n-2}) shifted
// by a constant so that its integral differs from phi's as it did before
// (`old_difference`, normally 0). Each array is cut or padded with its own
// far field, and these differ a little from step to step, so without the
// shift the backward-differentiation base (a combination of phi and its
// history with weights summing to one) would carry a change of mass into
// every later step (docs/numerics.md, "Patches below numerics.patch_size").
void match_history_mass(const double* phi, double* hist, std::size_t n, double old_difference) {
  const double shift = (old_difference - (array_sum(hist, n) - array_sum(phi, n))) / double(n);
  for (std::size_t k = 0; k < n; ++k) hist[k] += shift;
}

// A cell's patch arrays (phi, its history, the model fields and theirs)
// re-embedded in a centred patch of side L, its origin moved with them; with
// `phi_at_rest`, phi and its history are padded at rest (reembed_array).
void reembed_cell_state(CellState& c, int L, bool phi_at_rest = false) {
  const int L_old = c.patch.size();
  if (L == L_old) return;
  const Eigen::Index LLo = Eigen::Index(L_old) * L_old;
  auto move = [&](Field& f, bool at_rest) {
    if (f.size() != LLo) return;
    Field g(Eigen::Index(L) * L);
    reembed_array(f.data(), L_old, L, g.data(), at_rest);
    f.swap(g);
  };
  Field phi = std::move(c.patch.phi);
  move(phi, phi_at_rest);
  for (auto& f : c.fields) move(f, false);
  move(c.phi_prev, phi_at_rest);
  move(c.phi_prev2, phi_at_rest);
  for (auto& f : c.fields_prev) move(f, false);
  const int d = (L - L_old) / 2;
  c.patch = CellPatch(L, c.patch.placement().ox - d, c.patch.placement().oy - d);
  c.patch.phi = std::move(phi);
}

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
        const int size = centred_extent(it->second.data() + std::size_t(i) * LLo, L_old);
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
      reembed_array(src, L_old, L, w.data() + std::size_t(i) * LL);
    }
    v.swap(w);
  }
  // The history keeps its integral's difference from phi's (match_history_mass)
  // where the re-embedding cuts into or pads the cell's own arrays
  // (numerics.patch_growth = "cell": a cell on a smaller patch of its own was
  // padded to L_old for the checkpoint; cutting off that padding gives back its
  // arrays as they were, and restore() cuts a grown one back to its own size).
  const auto phi_old = cp.reals.find("phi");
  const auto phi_new = out.reals.find("phi");
  const auto side = cp.ints.find("patch_side");
  auto cuts_own_points = [&](int i) {
    if (side == cp.ints.end() || side->second.size() != std::size_t(n)) return true;
    return L < L_old ? side->second[i] > L : side->second[i] >= L_old;
  };
  if (phi_old != cp.reals.end() && phi_old->second.size() == std::size_t(n) * LLo)
    for (const char* key : {"phi_prev", "phi_prev2"}) {
      const auto h_old = cp.reals.find(key);
      if (h_old == cp.reals.end() || h_old->second.size() != std::size_t(n) * LLo) continue;
      auto& h_new = out.reals.at(key);
      for (int i = 0; i < n; ++i) {
        if (!cuts_own_points(i)) continue;
        const double d = array_sum(h_old->second.data() + std::size_t(i) * LLo, LLo) -
                         array_sum(phi_old->second.data() + std::size_t(i) * LLo, LLo);
        match_history_mass(phi_new->second.data() + std::size_t(i) * LL, h_new.data() + std::size_t(i) * LL, LL, d);
      }
    }
  auto& off = out.ints.at("offset");
  for (auto& o : off) o -= d;
  return out;
}
}  // namespace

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
    l.solver_stats = {"steps",           "rejected_steps", "mean_tau",          "min_tau",        "max_tau",
                      "mean_iterations", "max_iterations", "unconverged_steps", "cells_in_pieces"};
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
                                       {"velocity", 2}, {"polarity", 2}, {"area0", 1},
                                       {"image_field", 2}};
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
  // The time stepping's statistics since the last frame, so that the next
  // frame's (docs/file-format.md, solver) are those of an uninterrupted run.
  cp.reals["step_stats"] = {double(stats_.steps),
                            double(stats_.rejected),
                            double(stats_.iterations),
                            double(stats_.max_iterations),
                            stats_.tau_sum,
                            stats_.tau_min,
                            stats_.tau_max,
                            double(stats_.unconverged)};
  return cp;
}

io::Checkpoint Simulation::checkpoint_part(int first, int last, std::vector<int>& ids) const {
  io::Checkpoint cp;
  ids.clear();
  const auto sizes = checkpoint_cell_sizes();
  for (const auto& [k, n] : sizes) cp.reals[k];
  cp.ints["offset"];
  cp.ints["patch_side"];
  const auto names = model_->field_names();
  auto put = [](std::vector<double>& out, const Field& f) { out.insert(out.end(), f.data(), f.data() + f.size()); };
  for (const auto& own : cells_) {
    if (own.id < first || own.id >= last) continue;
    ids.push_back(own.id);
    // Every cell's arrays at the run's patch size (numerics.patch_growth =
    // "cell": padded with their far-field values), its own size beside them.
    cp.ints["patch_side"].push_back(own.patch.size());
    CellState padded;
    if (own.patch.size() != cfg_.patch) {
      padded = own;
      reembed_cell_state(padded, cfg_.patch);
    }
    const CellState& c = own.patch.size() != cfg_.patch ? padded : own;
    put(cp.reals["phi"], c.patch.phi);
    cp.reals["theta"].push_back(c.theta);
    for (int d = 0; d < 2; ++d) {
      cp.reals["com"].push_back(c.com[d]);
      cp.reals["velocity"].push_back(c.velocity[d]);
      cp.reals["polarity"].push_back(c.polarity[d]);
    }
    cp.reals["area0"].push_back(c.area0);
    for (int d = 0; d < 2; ++d) cp.reals["image_field"].push_back(c.image_field[d]);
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
// Arrays of a checkpoint that are not per cell.
bool whole_array(const std::string& key) { return key == "implicit_control" || key == "step_stats"; }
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
  auto pick = [&](const std::vector<std::string>& keys, auto& out, auto read) {
    for (const auto& key : keys) {
      const std::size_t size = r.size(key);
      auto& o = out[key];
      if (whole_array(key) || size % std::size_t(n) != 0) {
        o = read(key, 0, size);
        continue;
      }
      const std::size_t per = size / std::size_t(n);
      for (int i : ids) {
        const auto v = read(key, std::size_t(i) * per, per);
        o.insert(o.end(), v.begin(), v.end());
      }
    }
  };
  pick(r.real_keys(), sub.reals, [&](const std::string& k, std::size_t f, std::size_t c) { return r.reals(k, f, c); });
  pick(r.int_keys(), sub.ints, [&](const std::string& k, std::size_t f, std::size_t c) { return r.ints(k, f, c); });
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
    // (Checkpoints before numerics.image_correction: none for the first step.)
    if (cp.reals.count("image_field")) {
      const auto& e = need("image_field", 2 * n);
      c.image_field = {e[2 * i], e[2 * i + 1]};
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
    // numerics.patch_growth = "cell": the cell back on its own patch (the
    // points cut off are the padding the checkpoint added).
    if (cfg_.grow_cells)
      if (auto side = cp.ints.find("patch_side"); side != cp.ints.end() && side->second.size() == std::size_t(n)) {
        const int L = int(std::min<long long>(std::max<long long>(side->second[i], patch_floor_), cfg_.patch));
        if (L > 0 && L < cfg_.patch && (cfg_.patch - L) % 2 == 0) reembed_cell_state(c, L);
      }
    mine.push_back(std::move(c));
  }
  cells_ = std::move(mine);
  init_work();
  stats_ = StepStats{};
  if (auto st = cp.reals.find("step_stats"); st != cp.reals.end() && st->second.size() >= 7) {
    const auto& v = st->second;
    stats_.steps = long(v[0]);
    stats_.rejected = long(v[1]);
    stats_.iterations = long(v[2]);
    stats_.max_iterations = long(v[3]);
    stats_.tau_sum = v[4];
    stats_.tau_min = v[5];
    stats_.tau_max = v[6];
    if (v.size() >= 8) stats_.unconverged = long(v[7]);  // (checkpoints before it have 7 entries)
  }
  step_ = cp.step;
  t_ = cfg_.scheme == Scheme::Implicit ? cp.time : step_ * cfg_.tau;
  sums_current_ = false;
}

namespace {
// The side of the smallest centred patch that holds the cell: where phi or its
// history departs from its far field by more than 0.01 (centred_extent), as a
// resume to a smaller patch measures it (reembed_checkpoint).
int cell_extent(const CellState& c) {
  const int L = c.patch.size();
  int need = 0;
  for (const Field* f : {&c.patch.phi, &c.phi_prev, &c.phi_prev2})
    if (f->size() == Eigen::Index(L) * L) need = std::max(need, centred_extent(f->data(), L));
  return need;
}
}  // namespace

void Simulation::resize_cell(int i, int L) {
  // Between steps a cell's patch is re-embedded (reembed_cell_state):
  // - with numerics.growth_padding = "rest", the points it gains in phi and its
  //   history are -1 (or the array's far field where that is lower), not the
  //   far field of the smaller patch (docs/numerics.md, "Patches below
  //   numerics.patch_size");
  // - its history phi^{n-1}, phi^{n-2} is then shifted by a constant so that
  //   its integral differs from phi's as before (match_history_mass).
  auto& c = cells_[i];
  const int L_old = c.patch.size();
  const std::size_t LLo = std::size_t(L_old) * L_old, LL = std::size_t(L) * L;
  Field* hist[2] = {&c.phi_prev, &c.phi_prev2};
  const double m_phi = array_sum(c.patch.phi.data(), LLo);
  double d_prev[2] = {0, 0};
  bool has[2] = {false, false};
  for (int k = 0; k < 2; ++k)
    if ((has[k] = hist[k]->size() == Eigen::Index(LLo))) d_prev[k] = array_sum(hist[k]->data(), LLo) - m_phi;
  reembed_cell_state(c, L, L > L_old && cfg_.growth_pad_at_rest);
  for (int k = 0; k < 2; ++k)
    if (has[k]) match_history_mass(c.patch.phi.data(), hist[k]->data(), LL, d_prev[k]);
  size_work(i);
  prepare_patch_sizes();
  sums_current_ = false;
}

int Simulation::fitted_patch(int need) const {
  // numerics.patch_min: the smallest size the map takes, from patch_min up,
  // that holds an extent of `need` points with a sixteenth of it to spare on
  // each side; the run's largest size if none below it does.
  for (int s = cfg_.patch_min; s < cfg_.patch; s += 2)
    if (patch_size_supported(s, cfg_.implicit.multigrid) && need <= s - 2 * (s / 16)) return s;
  return cfg_.patch;
}

int Simulation::shrink_cells(int floor) {
  if (!cfg_.grow_cells) return 0;
  const int n = n_local();
  std::vector<int> size(n, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const auto& c = cells_[i];
    const int L = c.patch.size();
    if (L <= floor) continue;
    const int need = cell_extent(c);
    int s = floor;
    if (cfg_.patch_min > 0) {
      s = fitted_patch(need);  // (floor is numerics.patch_min here)
    } else {
      while (s > 0 && s < L && need > s - 2 * (s / 10)) s = next_patch_size(s, cfg_.implicit.multigrid, L);
    }
    if (s > 0 && s < L) size[i] = s;
  }
  int shrunk = 0;
  for (int i = 0; i < n; ++i)
    if (size[i] > 0) {
      resize_cell(i, size[i]);
      ++shrunk;
    }
  cells_shrunk_ += shrunk;
  return shrunk;
}

void Simulation::fit_cells_between_steps() {
  // numerics.patch_min, after every accepted step: a cell whose extent (phi
  // and its history, re-centred) comes within a thirty-second of its side of
  // the edge grows to the smallest size that holds it with a sixteenth to
  // spare (fitted_patch), before phi > 0 reaches the edge, so without a
  // rejected try; a cell that fits a smaller size with that sixteenth to spare
  // shrinks to it. The two margins are the hysteresis that keeps a cell from
  // being resized back and forth by steps. Each decision is the cell's own, so
  // it is the same on any thread or process count.
  const int n = n_local();
  std::vector<int> size(n, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const int L = cells_[i].patch.size();
    const int need = cell_extent(cells_[i]);
    const int fit = fitted_patch(need);
    // (Near its edge no size up to L holds it with the sixteenth, so fit > L.)
    if (fit < L || (L < cfg_.patch && need > L - 2 * (L / 32))) size[i] = fit;
  }
  for (int i = 0; i < n; ++i)
    if (size[i] > 0) {  // (fit differs from the cell's size in both cases above)
      const bool grow = size[i] > cells_[i].patch.size();
      resize_cell(i, size[i]);
      if (grow) {
        ++cells_grown_;
        ++cells_grown_early_;
      } else {
        ++cells_shrunk_;
      }
    }
}

std::vector<Simulation::Pieces> Simulation::cell_pieces() {
  const int n = n_local();
  // Count and share side by side, indexed by global id; the other processes'
  // entries stay 0 here, so the maximum over processes assembles them.
  std::vector<double> v(2 * std::size_t(cfg_.n_cells), 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const auto& c = cells_[i];
    const int L = c.patch.size();
    const std::vector<long> sizes = io::pieces_above(c.patch.phi.data(), L, L, 0.0);
    long total = 0;
    for (long s : sizes) total += s;
    v[2 * std::size_t(c.id)] = double(sizes.size());
    v[2 * std::size_t(c.id) + 1] = total > 0 ? double(total - sizes.front()) / double(total) : 0.0;
  }
  comm_->max(v.data(), int(v.size()));
  std::vector<Pieces> out(std::size_t(cfg_.n_cells));
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = {int(v[2 * k]), v[2 * k + 1]};
  return out;
}

int Simulation::patch_extent() {
  const int n = n_local();
  std::vector<int> need(n, 0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) need[i] = cell_extent(cells_[i]);
  int most = 0;
  for (int v : need) most = std::max(most, v);
  return int(global_max(double(most)));
}

}  // namespace cellfield::solver
