#include "linearized_step.hpp"

#include <Eigen/IterativeLinearSolvers>

#include "cellfield/solver/terms.hpp"

namespace cellfield::solver {
class LinearizedOperator;
}

namespace Eigen::internal {
template <>
struct traits<cellfield::solver::LinearizedOperator> : public traits<Eigen::SparseMatrix<double>> {};
}  // namespace Eigen::internal

namespace cellfield::solver {

// M x = x + tau kappa Lap(Lap x) - tau Lap(A x), matrix-free.
class LinearizedOperator : public Eigen::EigenBase<LinearizedOperator> {
 public:
  using Scalar = double;
  using RealScalar = double;
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic, IsRowMajor = false };

  LinearizedOperator(int L, double h, double tau, double kappa, const Field& A)
      : L_(L), h_(h), tau_(tau), kappa_(kappa), A_(A), t1_(L * L), t2_(L * L), t3_(L * L) {}
  Eigen::Index rows() const { return Eigen::Index(L_) * L_; }
  Eigen::Index cols() const { return rows(); }

  template <typename Rhs>
  Eigen::Product<LinearizedOperator, Rhs, Eigen::AliasFreeProduct> operator*(const Eigen::MatrixBase<Rhs>& x) const {
    return Eigen::Product<LinearizedOperator, Rhs, Eigen::AliasFreeProduct>(*this, x.derived());
  }

  void apply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    t1_ = x.array();
    laplacian(t1_, L_, h_, t2_);  // Lap x
    laplacian(t2_, L_, h_, t3_);  // Lap^2 x
    t1_ = A_ * t1_;
    laplacian(t1_, L_, h_, t2_);  // Lap(A x)
    y = (x.array() + tau_ * kappa_ * t3_ - tau_ * t2_).matrix();
  }

 private:
  int L_;
  double h_, tau_, kappa_;
  const Field& A_;
  mutable Field t1_, t2_, t3_;
};

// FFT inverse of the constant-coefficient operator, as an Eigen preconditioner.
class FftPreconditioner {
 public:
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic };
  FftPreconditioner() = default;
  void set(const PatchSolver* s, int t) {
    solver_ = s;
    t_ = t;
  }
  template <typename M>
  FftPreconditioner& analyzePattern(const M&) {
    return *this;
  }
  template <typename M>
  FftPreconditioner& factorize(const M&) {
    return *this;
  }
  template <typename M>
  FftPreconditioner& compute(const M&) {
    return *this;
  }
  template <typename Rhs>
  Eigen::VectorXd solve(const Rhs& b) const {
    buf_ = b.array();
    solver_->solve(buf_, t_);
    return buf_.matrix();
  }
  Eigen::ComputationInfo info() { return Eigen::Success; }

 private:
  const PatchSolver* solver_ = nullptr;
  int t_ = 0;
  mutable Field buf_;
};

}  // namespace cellfield::solver

namespace Eigen::internal {
template <typename Rhs>
struct generic_product_impl<cellfield::solver::LinearizedOperator, Rhs, SparseShape, DenseShape, GemvProduct>
    : generic_product_impl_base<cellfield::solver::LinearizedOperator, Rhs,
                                generic_product_impl<cellfield::solver::LinearizedOperator, Rhs>> {
  using Scalar = typename Product<cellfield::solver::LinearizedOperator, Rhs>::Scalar;
  template <typename Dest>
  static void scaleAndAddTo(Dest& dst, const cellfield::solver::LinearizedOperator& lhs, const Rhs& rhs,
                            const Scalar& alpha) {
    Eigen::VectorXd x = rhs, y(x.size());
    lhs.apply(x, y);
    dst += alpha * y;
  }
};
}  // namespace Eigen::internal

namespace cellfield::solver {

LinearizedStats solve_linearized(int L, double h, double tau, double kappa, const Field& A, const PatchSolver& pre,
                                 int t, double tol, int max_iter, Field& rhs) {
  LinearizedOperator op(L, h, tau, kappa, A);
  Eigen::BiCGSTAB<LinearizedOperator, FftPreconditioner> solver;
  solver.preconditioner().set(&pre, t);
  solver.setTolerance(tol);
  solver.setMaxIterations(max_iter);
  solver.compute(op);
  Eigen::VectorXd b = rhs.matrix();
  // Initial guess: the preconditioner's solution.
  Eigen::VectorXd x0 = solver.preconditioner().solve(b);
  Eigen::VectorXd x = solver.solveWithGuess(b, x0);
  rhs = x.array();
  return {int(solver.iterations()), solver.error()};
}

}  // namespace cellfield::solver
