#pragma once
// Per-cell state (what a checkpoint stores) and per-cell work arrays (what one
// step computes and the energy terms read).
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver {

struct CellState {
  int id = -1;                           // global cell index (frames' label, RNG stream, output order)
  CellPatch patch;                       // placement + phi
  std::vector<Field> fields;             // model fields on the patch (e.g. Px, Py)
  double theta = std::nan("");           // direction angle (random model; NaN = not set yet)
  std::array<double, 2> com{0, 0};       // unwrapped centre of mass
  std::array<double, 2> velocity{0, 0};  // centre-of-mass velocity over the last step
  std::array<double, 2> polarity{0, 0};  // the model's v_i at the last step (before v0)
  double area0 = std::nan("");           // target of the area constraint (its smooth area at the start)
  // numerics.image_correction: the uniform field of mu (per length) that
  // cancels the patch's periodic images, from the last step (images.hpp).
  std::array<double, 2> image_field{0, 0};
  // The implicit scheme's history (empty otherwise): phi at the last two
  // accepted steps and the model fields at the last one, on the same patch.
  Field phi_prev, phi_prev2;
  std::vector<Field> fields_prev;
};

// Arrays recomputed every step; `own_*` are this cell's contributions to the
// sum fields, `others_*` the sums over all other cells on this patch.
struct CellWork {
  Field w, dw, B, dB;                       // w(phi), w'(phi), B(phi), B'(phi)
  Field d2w;                                // w''(phi) (linearized scheme only)
  Field others_w, others_B;                 // sum_{j != i} w(phi_j), sum_{j != i} B(phi_j)
  Field vx, vy;                             // advection velocity field (models with varying v)
  std::vector<Field> model_own, model_sum;  // model sum-field channels: own part, totals
  bool uniform_velocity = true;
  std::array<double, 2> v{0, 0};  // uniform advection velocity v_i (multiplied by v0)
  // The implicit scheme's step (implicit_step.cpp): the state at the start of
  // the step, the predictor, the time formula's combination of the history, and
  // the fixed-point iteration's vectors (phi then the fields, concatenated):
  // the last map output and residual and Anderson's differences of them.
  Field phi_n, pred, base;
  std::vector<Field> fields_n, field_base, fields_g;
  Field g, f, g_last, f_last;
  std::vector<Field> dG, dF;
  Eigen::MatrixXd gram;  // dF[a] . dF[b] of the differences held (ring positions)
  int n_diff = 0, next_diff = 0;
  // numerics.freeze_tol: the cell's state in the current try (Active, or held
  // fixed: Frozen; Fresh = active again, its last f and g stale), and which of
  // its ring's differences are void (zero: not computed while frozen).
  enum class Sweep { Active, Frozen, Fresh } sweep = Sweep::Active;
  bool own_stale = true;           // its sum-field contributions need computing (phi changed)
  std::vector<char> void_diff;     // per ring position
};

}  // namespace cellfield::solver
