#pragma once
// Geometric multigrid for the linearised implicit step of one cell on its
// periodic patch (docs/numerics.md, "The multigrid preconditioner"):
//
//   J d = d - te Lap5 (a d - kappa Lap5 d),
//
// with a(x) the local derivative of the chemical potential (all energy terms,
// the other cells frozen). It is solved in the split form
//
//   d - te Lap m = r,   m - a d + kappa Lap d = 0,
//
// by one V-cycle: red-black Gauss-Seidel on the 2x2 block of (d, m) at each
// point, full-weighting restriction of the residuals and of a, bilinear
// interpolation, the 5-point Laplacian re-discretised on every level, and a
// dense LU solve on the coarsest grid (at most kMaxCoarsest points a side) of
// the one equation for d left when m is eliminated.
// One V-cycle from a zero start is a fixed linear map of r (to the rounding of
// single precision, in which the cycle works: it is a preconditioner, its
// output a correction whose residual the caller evaluates in double), so it can
// stand in for the constant-coefficient FFT solve inside an Anderson-accelerated
// iteration.
#include <Eigen/Dense>
#include <map>
#include <vector>

#include "cellfield/solver/cell_patch.hpp"

namespace cellfield::solver {

class PatchMultigrid {
 public:
  // The cycle's arrays (single precision: half the memory traffic of this
  // memory-bound part of the step; docs/numerics.md).
  using Real = float;
  using Array = Eigen::Array<Real, Eigen::Dynamic, 1>;
  static constexpr int kMaxCoarsest = 16;
  // The side of the coarsest grid for an L-point patch: L halved while it is
  // even and the half at least 4 points.
  static int coarsest(int L);
  static bool supports(int L) { return coarsest(L) <= kMaxCoarsest; }

  // The hierarchy of one cell's operator: a and the block inverses per level,
  // the LU factors of the coarsest grid's matrix.
  struct Operator {
    std::vector<Array> a, inv_det;
    Eigen::PartialPivLU<Eigen::MatrixXd> coarse;
    double te = 0;
    // A rank-one part u v^T of the operator (the area constraint), inverted by
    // Sherman-Morrison: z = M u, beta = 1 + v . z (rank_one = false: none).
    bool rank_one = false;
    Field v, z;
    double beta = 1;
  };
  // Per-thread work arrays, per level.
  struct Workspace {
    std::vector<Array> d, m, r1, r2, e1, e2;
  };

  // fine_sweeps / coarse_sweeps: Gauss-Seidel sweeps before and after the
  // coarse correction on the patch's own grid / on the coarser ones.
  PatchMultigrid(int L, double h, double kappa, int fine_sweeps = 1, int coarse_sweeps = 2);

  void setup(const Field& a, double te, Operator& op) const;
  // d = one V-cycle applied to r (from d = m = 0).
  void vcycle(const Operator& op, const Field& r, Field& d, Workspace& ws) const;
  // J d (for tests).
  void apply(const Field& a, double te, const Field& d, Field& out) const;

 private:
  void smooth(const Operator& op, int l, Workspace& ws, int sweeps) const;
  void residual(const Operator& op, int l, Workspace& ws) const;
  void cycle(const Operator& op, int l, Workspace& ws) const;
  void prepare(Workspace& ws) const;

  std::vector<int> n_;     // points a side per level
  std::vector<double> h_;  // spacing per level
  double kappa_;
  int fine_, coarse_;
};

// The implicit scheme's multigrid state: the cells' operators (set up at the
// first map of every try) and the threads' work arrays.
// The implicit scheme's multigrid solves: one hierarchy and its per-thread
// workspaces for each patch size the cells have, one operator per cell.
struct MultigridData {
  struct Size {
    PatchMultigrid mg;
    std::vector<PatchMultigrid::Workspace> ws;  // per thread
  };
  std::map<int, Size> sizes;
  std::vector<PatchMultigrid::Operator> ops;  // per local cell
};

}  // namespace cellfield::solver
