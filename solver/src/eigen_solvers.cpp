// Baseline solvers from Eigen: CG + Jacobi, CG + IC(0) in natural ordering
// (AMD ordering is worse here), and SimplicialLDLT.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>

#include "coadapt/common/error.hpp"
#include "linear_solver_backends.hpp"

namespace coadapt {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
using RowMat = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
using ColMat = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

template <typename Solver>
void run_cg(Solver& cg, const RowMat& A, const Eigen::VectorXd& b, Eigen::VectorXd& x,
            const LinearSolverOptions& options, SolveReport& report) {
  cg.setTolerance(options.tolerance);
  cg.setMaxIterations(options.max_iterations);
  auto t = Clock::now();
  cg.compute(A);
  report.setup_s = seconds_since(t);
  if (cg.info() != Eigen::Success) {
    report.status = SolveStatus::Breakdown;
    return;
  }
  t = Clock::now();
  x = cg.solveWithGuess(b, x);
  report.solve_s = seconds_since(t);
  report.iterations = static_cast<int>(cg.iterations());
  const double rel = cg.error();
  report.convergence_factor = report.iterations > 0 ? std::pow(rel, 1.0 / report.iterations) : 0.0;
  report.status = cg.info() == Eigen::Success         ? SolveStatus::Converged
                  : cg.info() == Eigen::NoConvergence ? SolveStatus::NotConverged
                                                      : SolveStatus::Breakdown;
}
}  // namespace

void solve_eigen(const CsrMatrix& csr, const std::vector<double>& b_in, std::vector<double>& x_in,
                 const LinearSolverOptions& options, SolveReport& report) {
  const Eigen::Map<const RowMat> view(csr.n_rows, csr.n_rows,
                                      static_cast<Eigen::Index>(csr.values.size()),
                                      csr.row_ptr.data(), csr.col_idx.data(), csr.values.data());
  const RowMat A = view;
  const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(b_in.data(), csr.n_rows);
  Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(x_in.data(), csr.n_rows);

  switch (options.type) {
    case SolverType::CgJacobi: {
      Eigen::ConjugateGradient<RowMat, Eigen::Lower | Eigen::Upper,
                               Eigen::DiagonalPreconditioner<double>>
          cg;
      run_cg(cg, A, b, x, options, report);
      report.parameters["preconditioner"] = "jacobi";
      break;
    }
    case SolverType::CgIc: {
      Eigen::ConjugateGradient<
          RowMat, Eigen::Lower | Eigen::Upper,
          Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::NaturalOrdering<int>>>
          cg;
      run_cg(cg, A, b, x, options, report);
      report.parameters["preconditioner"] = "ic0-natural";
      break;
    }
    case SolverType::Direct: {
      auto t = Clock::now();
      const ColMat Ac = A;
      Eigen::SimplicialLDLT<ColMat> ldlt;
      ldlt.compute(Ac);
      report.setup_s = seconds_since(t);
      if (ldlt.info() != Eigen::Success) {
        report.status = SolveStatus::Breakdown;
        break;
      }
      t = Clock::now();
      x = ldlt.solve(b);
      report.solve_s = seconds_since(t);
      report.iterations = 1;
      report.status =
          ldlt.info() == Eigen::Success ? SolveStatus::Converged : SolveStatus::Breakdown;
      report.parameters["method"] = "simplicial-ldlt";
      break;
    }
    case SolverType::AmgPcg:
      COADAPT_VERIFY(false, "AMG is not an Eigen solver");
  }
  Eigen::Map<Eigen::VectorXd>(x_in.data(), csr.n_rows) = x;
}

}  // namespace coadapt
