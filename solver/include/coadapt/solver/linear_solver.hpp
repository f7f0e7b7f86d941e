#pragma once
/// \file linear_solver.hpp
/// Sparse linear systems and the solvers coadapt compares: Hypre BoomerAMG-PCG
/// (the default, MPI-parallel), Eigen CG with Jacobi or incomplete Cholesky,
/// and a sparse direct solver.

#include <map>
#include <string>
#include <vector>

namespace coadapt {

/// A square sparse matrix in compressed sparse row form, column indices sorted
/// within each row. `row_ptr` has n_rows + 1 entries.
struct CsrMatrix {
  int n_rows = 0;
  std::vector<int> row_ptr;
  std::vector<int> col_idx;
  std::vector<double> values;
  std::size_t n_nonzeros() const { return values.size(); }
  /// y = A x. \pre x.size() == n_rows.
  void multiply(const std::vector<double>& x, std::vector<double>& y) const;
  /// Count of positive off-diagonal entries (M-matrix violations) above
  /// `tolerance` × the row's diagonal.
  int count_positive_offdiagonal(double tolerance = 1e-12) const;
};

enum class SolverType { AmgPcg, CgJacobi, CgIc, Direct };

/// "amg-pcg" | "cg-jacobi" | "cg-ic" | "direct". \throws InputError otherwise.
SolverType parse_solver_type(const std::string& name);
std::string to_string(SolverType type);

/// BoomerAMG settings (the solver state co-adaptation may change).
struct AmgOptions {
  double strong_threshold = 0.25;  ///< in (0, 1)
  /// The default for 3D problems (a problem file that does not set the
  /// threshold gets it): the 3D stencils have more, weaker couplings, and
  /// 0.25 makes coarsening too slow (the customary 3D value is 0.5; 0.6
  /// measured fastest on P1/P2 Poisson and rotated anisotropic diffusion).
  static constexpr double strong_threshold_3d = 0.6;
  std::string coarsening = "HMIS";         ///< HMIS | PMIS | Falgout | CLJP
  std::string interpolation = "ext+i";     ///< ext+i | classical | standard | ext
  int p_max = 4;                           ///< interpolation truncation (elements per row), 0: none
  std::string smoother = "hybrid-sym-gs";  ///< hybrid-sym-gs | l1-sym-gs | l1-jacobi | jacobi
  int aggressive_levels = 0;               ///< levels of aggressive coarsening
  int sweeps = 1;                          ///< smoother sweeps per level (pre and post)
};

struct LinearSolverOptions {
  SolverType type = SolverType::AmgPcg;
  double tolerance = 1e-10;  ///< relative residual ‖b − Ax‖₂ / ‖b‖₂
  int max_iterations = 2000;
  /// AMG-PCG: also stop once the estimated algebraic error in the energy
  /// norm, ‖x* − x‖_A, is at most this (0: off; the other solvers ignore it).
  /// The estimate sums CG's steps, ‖x_{j+1} − x_j‖²_A = α_j (r_j, z_j), whose
  /// tail is ‖x* − x_m‖²_A (Hestenes–Stiefel; Strakoš & Tichý 2002), and
  /// extrapolates the tail from the steps' measured decay q²:
  /// ‖x* − x_m‖²_A ≈ s_{m−1} q² / (1 − q²), q² the larger of the last two
  /// step ratios (three steps at least; no energy stop while q² > 0.9).
  double energy_tolerance = 0;
  AmgOptions amg;
  /// AMG: solve on all MPI ranks (true) or on this rank alone (false).
  bool distributed = true;
};

enum class SolveStatus { Converged, NotConverged, Breakdown };
std::string to_string(SolveStatus status);

/// What a linear solve did.
struct SolveReport {
  SolverType type = SolverType::AmgPcg;
  SolveStatus status = SolveStatus::Converged;
  int iterations = 0;
  double relative_residual = 0;   ///< true ‖b − Ax‖₂ / ‖b‖₂ after the solve
  double convergence_factor = 0;  ///< (‖r_k‖ / ‖b‖)^(1/k) of the solver's residuals
  /// The last iterations' factor (‖r_k‖ / ‖r_{k−2}‖)^(1/2) (AMG-PCG with an
  /// energy tolerance; else 0): the rate at which the iterations would go on.
  double asymptotic_factor = 0;
  /// Estimated ‖x* − x‖_A of the returned x (AMG-PCG with an energy
  /// tolerance and at least three iterations; else −1).
  double energy_error_estimate = -1;
  bool stopped_on_energy =
      false;           ///< the energy tolerance, not the residual's, ended the iterations
  double setup_s = 0;  ///< preconditioner set-up (AMG hierarchy, IC, factorisation)
  double solve_s = 0;  ///< iterations
  std::map<std::string, std::string> parameters;  ///< the settings used
  /// The rows (DoFs) each rank owns in the solve, and each rank's peak
  /// resident memory so far (MiB): one entry per rank of the solve.
  std::vector<int> rows_per_rank;
  std::vector<double> peak_rss_mb_per_rank;
  bool converged() const { return status == SolveStatus::Converged; }
};

/// Solves A x = b. `x` is the initial guess on entry (resized to zeros when
/// its size is wrong) and the solution on exit. Never throws for a solver
/// that fails to converge: the status says so and `x` is the last iterate.
/// With AMG and `distributed`, every rank passes the same A and b and gets
/// the whole x (rows are split in contiguous blocks across ranks).
SolveReport solve_linear(const CsrMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                         const LinearSolverOptions& options);

/// The rows a rank holds of a square matrix split in contiguous row blocks
/// over the ranks of MPI_COMM_WORLD (rank r holds the r-th block): rows
/// [first_row, first_row + rows.n_rows) of n_global, with global column
/// indices. With `distributed` false the block is the whole matrix on this
/// rank alone (first_row 0, rows.n_rows == n_global).
struct CsrRowBlock {
  int n_global = 0;
  int first_row = 0;
  CsrMatrix rows;  ///< the local rows; `rows.multiply` does not apply (global columns)
  bool distributed = false;
};

/// Positive off-diagonal entries (M-matrix violations) above `tolerance` ×
/// the row's |diagonal|, and the rows with at least one, over all ranks of
/// a distributed block. Collective when `A.distributed`.
struct OffDiagonalCount {
  int entries = 0;
  int rows = 0;
};
OffDiagonalCount count_positive_offdiagonal(const CsrRowBlock& A, double tolerance = 1e-12);
/// The same for a whole matrix on this rank.
OffDiagonalCount count_positive_offdiagonal(const CsrMatrix& A, double tolerance = 1e-12);

/// Solves A x = b on the ranks of a row block, each rank passing its own
/// rows of A, b and x (the initial guess on entry, resized to zeros when
/// its size is wrong; the rank's rows of the solution on exit). AMG-PCG, as
/// `solve_linear`, or CG with Jacobi scaling (SolverType::CgJacobi); the
/// report's times are the slowest rank's. Collective.
/// \throws InputError for another solver type.
SolveReport solve_distributed(const CsrRowBlock& A, const std::vector<double>& b,
                              std::vector<double>& x, const LinearSolverOptions& options);

/// y = A x on a row block: x and y are the rank's rows. Collective.
void multiply_distributed(const CsrRowBlock& A, const std::vector<double>& x,
                          std::vector<double>& y);

}  // namespace coadapt
