#pragma once
// The back ends behind solve_linear. Private to coadapt::solver.
#include <mpi.h>

#include "coadapt/solver/linear_solver.hpp"

namespace coadapt {

/// Hypre BoomerAMG-preconditioned CG through IJ/ParCSR.
void solve_hypre_amg_pcg(const CsrMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                         const LinearSolverOptions& options, SolveReport& report);

/// Sets `report.peak_rss_mb_per_rank` to every rank's peak resident memory
/// (one entry per entry of `rows_per_rank`). Collective over `comm` when the
/// solve was distributed.
void record_peak_rss(SolveReport& report, MPI_Comm comm);

/// Eigen: CG with Jacobi or IC(0) (natural ordering), or SimplicialLDLT.
void solve_eigen(const CsrMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                 const LinearSolverOptions& options, SolveReport& report);

}  // namespace coadapt
