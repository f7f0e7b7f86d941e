#include "coadapt/solver/linear_solver.hpp"

#include <mpi.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>

#include "coadapt/common/error.hpp"
#include "linear_solver_backends.hpp"

namespace coadapt {

void CsrMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const {
  COADAPT_ASSERT(static_cast<int>(x.size()) == n_rows);
  y.resize(n_rows);
  for (int i = 0; i < n_rows; ++i) {
    double s = 0;
    for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k) s += values[k] * x[col_idx[k]];
    y[i] = s;
  }
}

SolveReport solve_linear(const CsrMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                         const LinearSolverOptions& options) {
  COADAPT_CHECK(A.n_rows > 0 && static_cast<int>(A.row_ptr.size()) == A.n_rows + 1,
                "linear system: malformed CSR matrix");
  COADAPT_CHECK(static_cast<int>(b.size()) == A.n_rows, "linear system: right-hand side has ",
                b.size(), " entries for ", A.n_rows, " rows");
  COADAPT_CHECK(options.tolerance > 0 && options.max_iterations > 0,
                "linear solver: tolerance and max iterations must be positive");
  COADAPT_CHECK(options.energy_tolerance >= 0 && std::isfinite(options.energy_tolerance),
                "linear solver: energy tolerance must be finite and >= 0, not ",
                options.energy_tolerance);
  if (static_cast<int>(x.size()) != A.n_rows) x.assign(A.n_rows, 0.0);

  SolveReport report;
  report.type = options.type;
  double b_norm = 0;
  bool finite = true;
  for (const double v : b) {
    b_norm += v * v;
    finite = finite && std::isfinite(v);
  }
  for (const double v : A.values) finite = finite && std::isfinite(v);
  b_norm = std::sqrt(b_norm);
  if (!finite) {
    report.status = SolveStatus::Breakdown;
    report.relative_residual = NAN;
    return report;
  }
  if (b_norm == 0) {
    // The solution of A x = 0 is 0: nothing to iterate.
    x.assign(A.n_rows, 0.0);
    return report;
  }

  // A breakdown can leave NaNs in x: then the initial guess (finite) is the
  // best result there is, and it is what the caller gets.
  const std::vector<double> x0 = x;
  switch (options.type) {
    case SolverType::AmgPcg:
      solve_hypre_amg_pcg(A, b, x, options, report);
      break;
    case SolverType::CgJacobi:
    case SolverType::CgIc:
    case SolverType::Direct:
      solve_eigen(A, b, x, options, report);
      break;
  }

  if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); })) {
    x = x0;
    report.status = SolveStatus::Breakdown;
  }
  // The true residual, the same measure for every solver.
  std::vector<double> r;
  A.multiply(x, r);
  double r_norm = 0;
  for (int i = 0; i < A.n_rows; ++i) r_norm += (b[i] - r[i]) * (b[i] - r[i]);
  report.relative_residual = std::sqrt(r_norm) / b_norm;
  if (!std::isfinite(report.relative_residual)) report.status = SolveStatus::Breakdown;
  report.parameters["tolerance"] = detail::concat(options.tolerance);
  report.parameters["max_iterations"] = std::to_string(options.max_iterations);
  if (options.energy_tolerance > 0 && options.type == SolverType::AmgPcg)
    report.parameters["energy_tolerance"] = detail::concat(options.energy_tolerance);
  if (report.rows_per_rank.empty()) report.rows_per_rank = {A.n_rows};
  // Every rank of a distributed solve reaches this point (all take the
  // same path: they pass the same system), so the gather cannot hang.
  record_peak_rss(report, MPI_COMM_WORLD);
  return report;
}

void record_peak_rss(SolveReport& report, MPI_Comm comm) {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double rss_mb = usage.ru_maxrss / 1024.0;  // Linux: KiB
  report.peak_rss_mb_per_rank.assign(report.rows_per_rank.size(), rss_mb);
  if (report.rows_per_rank.size() > 1)
    MPI_Allgather(&rss_mb, 1, MPI_DOUBLE, report.peak_rss_mb_per_rank.data(), 1, MPI_DOUBLE, comm);
}

namespace {

// The rows of `m` are rows first_row, first_row + 1, ... of the whole matrix.
OffDiagonalCount count_positive_rows(const CsrMatrix& m, int first_row, double tolerance) {
  OffDiagonalCount c;
  for (int i = 0; i < m.n_rows; ++i) {
    const int row = first_row + i;
    double diag = 0;
    for (int k = m.row_ptr[i]; k < m.row_ptr[i + 1]; ++k)
      if (m.col_idx[k] == row) diag = std::abs(m.values[k]);
    int in_row = 0;
    for (int k = m.row_ptr[i]; k < m.row_ptr[i + 1]; ++k)
      if (m.col_idx[k] != row && m.values[k] > tolerance * diag) ++in_row;
    c.entries += in_row;
    c.rows += in_row > 0 ? 1 : 0;
  }
  return c;
}

}  // namespace

OffDiagonalCount count_positive_offdiagonal(const CsrMatrix& A, double tolerance) {
  return count_positive_rows(A, 0, tolerance);
}

int CsrMatrix::count_positive_offdiagonal(double tolerance) const {
  return count_positive_rows(*this, 0, tolerance).entries;
}

OffDiagonalCount count_positive_offdiagonal(const CsrRowBlock& A, double tolerance) {
  OffDiagonalCount c = count_positive_rows(A.rows, A.first_row, tolerance);
  if (A.distributed) {
    int local[2] = {c.entries, c.rows}, total[2] = {0, 0};
    MPI_Allreduce(local, total, 2, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    c.entries = total[0];
    c.rows = total[1];
  }
  return c;
}

}  // namespace coadapt
