// BoomerAMG-preconditioned CG through Hypre's IJ/ParCSR interface, on a
// system split in contiguous row blocks over the ranks: either every rank
// holds the whole CSR matrix and contributes its block (the solution is then
// gathered back onto every rank), or every rank holds only its own rows.
#include <HYPRE.h>
#include <HYPRE_krylov.h>
#include <HYPRE_parcsr_ls.h>
#include <_hypre_parcsr_mv.h>  // HYPRE_ParVectorAxpy (not in HYPRE_parcsr_mv.h)
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <utility>
#include <vector>

#include "coadapt/common/error.hpp"
#include "coadapt/solver/mpi.hpp"
#include "linear_solver_backends.hpp"

namespace coadapt {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int coarsen_type(const std::string& s) {
  if (s == "HMIS") return 10;
  if (s == "PMIS") return 8;
  if (s == "Falgout") return 6;
  if (s == "CLJP") return 0;
  throw InputError("Solver/amg coarsening: unknown value '" + s +
                   "' (HMIS | PMIS | Falgout | CLJP)");
}
int interp_type(const std::string& s) {
  if (s == "ext+i") return 6;
  if (s == "classical") return 0;
  if (s == "standard") return 8;
  if (s == "ext") return 14;
  throw InputError("Solver/amg interpolation: unknown value '" + s +
                   "' (ext+i | classical | standard | ext)");
}
int relax_type(const std::string& s) {
  if (s == "hybrid-sym-gs") return 6;
  if (s == "l1-sym-gs") return 8;
  if (s == "l1-jacobi") return 18;
  if (s == "jacobi") return 0;
  throw InputError("Solver/amg smoother: unknown value '" + s +
                   "' (hybrid-sym-gs | l1-sym-gs | l1-jacobi | jacobi)");
}

/// RAII owners of the Hypre objects.
struct IJMatrix {
  HYPRE_IJMatrix m = nullptr;
  ~IJMatrix() {
    if (m) HYPRE_IJMatrixDestroy(m);
  }
};
struct IJVector {
  HYPRE_IJVector v = nullptr;
  ~IJVector() {
    if (v) HYPRE_IJVectorDestroy(v);
  }
  /// Creates and initialises the rows [ilower, iupper] of a ParCSR vector.
  void create(MPI_Comm comm, int ilower, int iupper) {
    HYPRE_IJVectorCreate(comm, ilower, iupper, &v);
    HYPRE_IJVectorSetObjectType(v, HYPRE_PARCSR);
    HYPRE_IJVectorInitialize(v);
  }
};
struct Solvers {
  HYPRE_Solver pcg = nullptr, amg = nullptr;
  ~Solvers() {
    if (pcg) HYPRE_ParCSRPCGDestroy(pcg);
    if (amg) HYPRE_BoomerAMGDestroy(amg);
  }
};

/// PCG with BoomerAMG, written out because Hypre's PCG exposes no step
/// sizes: the energy-norm estimate of `LinearSolverOptions::energy_tolerance`
/// needs s_j = α_j (r_j, z_j) = ‖x_{j+1} − x_j‖²_A of every step. The
/// iteration is Hypre's (the same preconditioner call, z cleared first).
void pcg_with_energy_estimate(HYPRE_ParCSRMatrix A, HYPRE_ParVector b, HYPRE_ParVector x,
                              HYPRE_Solver amg, MPI_Comm comm, int ilower, int iupper,
                              const LinearSolverOptions& options, SolveReport& report) {
  IJVector ir, iz, ip, iq;
  HYPRE_ParVector r = nullptr, z = nullptr, p = nullptr, q = nullptr;
  for (auto [v, out] :
       {std::pair{&ir, &r}, std::pair{&iz, &z}, std::pair{&ip, &p}, std::pair{&iq, &q}}) {
    v->create(comm, ilower, iupper);
    HYPRE_IJVectorAssemble(v->v);
    HYPRE_IJVectorGetObject(v->v, reinterpret_cast<void**>(out));
  }
  const auto precondition = [&] {  // z = B r
    HYPRE_ParVectorSetConstantValues(z, 0.0);
    HYPRE_BoomerAMGSolve(amg, A, r, z);
  };
  const auto dot = [](HYPRE_ParVector u, HYPRE_ParVector v) {
    HYPRE_Real d = 0;
    HYPRE_ParVectorInnerProd(u, v, &d);
    return static_cast<double>(d);
  };
  // r = b − A x
  HYPRE_ParVectorCopy(b, r);
  HYPRE_ParCSRMatrixMatvec(-1.0, A, x, 1.0, r);
  const double b_norm = std::sqrt(dot(b, b));
  std::vector<double> r_norm{std::sqrt(dot(r, r))};
  precondition();
  HYPRE_ParVectorCopy(z, p);
  double gamma = dot(r, z);
  std::vector<double> step;  // s_j
  // ‖x* − x_m‖_A from the last steps (−1: not enough of them or no decay).
  const auto energy_estimate = [&]() -> double {
    const std::size_t m = step.size();
    if (m < 3 || step[m - 2] <= 0 || step[m - 3] <= 0) return -1;
    const double q2 = std::max(step[m - 1] / step[m - 2], step[m - 2] / step[m - 3]);
    if (!(q2 < 0.9)) return -1;
    return std::sqrt(step[m - 1] * q2 / (1 - q2));
  };
  report.status = SolveStatus::NotConverged;
  for (int it = 0;; ++it) {
    if (r_norm.back() <= options.tolerance * b_norm) {
      report.status = SolveStatus::Converged;
      break;
    }
    const double e = energy_estimate();
    if (e >= 0 && e <= options.energy_tolerance) {
      report.status = SolveStatus::Converged;
      report.stopped_on_energy = true;
      break;
    }
    if (it >= options.max_iterations) break;
    HYPRE_ParCSRMatrixMatvec(1.0, A, p, 0.0, q);
    const double pq = dot(p, q);
    if (!(pq > 0) || !(gamma > 0) || !std::isfinite(gamma)) {
      report.status = SolveStatus::Breakdown;
      break;
    }
    const double alpha = gamma / pq;
    HYPRE_ParVectorAxpy(alpha, p, x);
    HYPRE_ParVectorAxpy(-alpha, q, r);
    step.push_back(alpha * gamma);
    r_norm.push_back(std::sqrt(dot(r, r)));
    precondition();
    const double gamma_next = dot(r, z);
    HYPRE_ParVectorScale(gamma_next / gamma, p);
    HYPRE_ParVectorAxpy(1.0, z, p);
    gamma = gamma_next;
  }
  const int its = static_cast<int>(step.size());
  report.iterations = its;
  const double rel = b_norm > 0 ? r_norm.back() / b_norm : 0.0;
  report.convergence_factor = its > 0 ? std::pow(rel, 1.0 / its) : 0.0;
  if (its >= 2 && r_norm[its - 2] > 0)
    report.asymptotic_factor = std::sqrt(r_norm[its] / r_norm[its - 2]);
  report.energy_error_estimate = energy_estimate();
  if (report.status != SolveStatus::Breakdown && !std::isfinite(rel))
    report.status = SolveStatus::Breakdown;
}

/// The rows [ilower, ilower + n_local) a rank holds of a system split in
/// contiguous row blocks over `comm`; column indices are global, and
/// `row_ptr` (n_local + 1 entries) indexes `col_idx` and `values` directly
/// (its first entry need not be 0: a view into a whole replicated matrix).
struct RowView {
  MPI_Comm comm = MPI_COMM_SELF;
  int ilower = 0, n_local = 0;
  const int* row_ptr = nullptr;
  const int* col_idx = nullptr;
  const double* values = nullptr;
  int iupper() const { return ilower + n_local - 1; }
};

/// The ParCSR matrix of the rows, preallocated exactly.
HYPRE_ParCSRMatrix build_matrix(const RowView& A, IJMatrix& ij) {
  const int ilower = A.ilower, iupper = A.iupper();
  HYPRE_IJMatrixCreate(A.comm, ilower, iupper, ilower, iupper, &ij.m);
  HYPRE_IJMatrixSetObjectType(ij.m, HYPRE_PARCSR);
  std::vector<HYPRE_Int> diag(A.n_local, 0), offd(A.n_local, 0), rows(A.n_local), ncols(A.n_local);
  for (int i = 0; i < A.n_local; ++i) {
    for (int k = A.row_ptr[i]; k < A.row_ptr[i + 1]; ++k)
      (A.col_idx[k] >= ilower && A.col_idx[k] <= iupper ? diag : offd)[i]++;
    rows[i] = ilower + i;
    ncols[i] = A.row_ptr[i + 1] - A.row_ptr[i];
  }
  HYPRE_IJMatrixSetDiagOffdSizes(ij.m, diag.data(), offd.data());
  HYPRE_IJMatrixInitialize(ij.m);
  const int k0 = A.row_ptr[0];
  HYPRE_IJMatrixSetValues(ij.m, A.n_local, ncols.data(), rows.data(), A.col_idx + k0,
                          A.values + k0);
  HYPRE_IJMatrixAssemble(ij.m);
  HYPRE_ParCSRMatrix parcsr = nullptr;
  HYPRE_IJMatrixGetObject(ij.m, reinterpret_cast<void**>(&parcsr));
  return parcsr;
}

/// A ParCSR vector of the rows with the given local values.
HYPRE_ParVector build_vector(const RowView& A, const double* values, IJVector& v) {
  v.create(A.comm, A.ilower, A.iupper());
  std::vector<HYPRE_Int> rows(A.n_local);
  for (int i = 0; i < A.n_local; ++i) rows[i] = A.ilower + i;
  HYPRE_IJVectorSetValues(v.v, A.n_local, rows.data(), values);
  HYPRE_IJVectorAssemble(v.v);
  HYPRE_ParVector out = nullptr;
  HYPRE_IJVectorGetObject(v.v, reinterpret_cast<void**>(&out));
  return out;
}

void get_values(const RowView& A, const IJVector& v, double* out) {
  std::vector<HYPRE_Int> rows(A.n_local);
  for (int i = 0; i < A.n_local; ++i) rows[i] = A.ilower + i;
  HYPRE_IJVectorGetValues(v.v, A.n_local, rows.data(), out);
}

/// Solves the distributed system with BoomerAMG-PCG (or, for
/// SolverType::CgJacobi, CG with diagonal scaling): `x` holds the rank's rows
/// of the initial guess on entry and of the solution on exit. Sets the
/// report's iterations, status, factors, times (this rank's) and the true
/// relative residual.
void solve_rows(const RowView& A, const double* b, double* x, const LinearSolverOptions& options,
                SolveReport& report) {
  const auto t_setup = Clock::now();
  IJMatrix ij;
  HYPRE_ParCSRMatrix parcsr = build_matrix(A, ij);
  IJVector ib, ix;
  HYPRE_ParVector pb = build_vector(A, b, ib);
  HYPRE_ParVector px = build_vector(A, x, ix);
  const bool amg = options.type == SolverType::AmgPcg;

  const auto& o = options.amg;
  Solvers s;
  if (amg) {
    HYPRE_BoomerAMGCreate(&s.amg);
    HYPRE_BoomerAMGSetCoarsenType(s.amg, coarsen_type(o.coarsening));
    HYPRE_BoomerAMGSetInterpType(s.amg, interp_type(o.interpolation));
    HYPRE_BoomerAMGSetPMaxElmts(s.amg, o.p_max);
    HYPRE_BoomerAMGSetRelaxType(s.amg, relax_type(o.smoother));
    HYPRE_BoomerAMGSetNumSweeps(s.amg, o.sweeps);
    HYPRE_BoomerAMGSetStrongThreshold(s.amg, o.strong_threshold);
    HYPRE_BoomerAMGSetAggNumLevels(s.amg, o.aggressive_levels);
    HYPRE_BoomerAMGSetTol(s.amg, 0.0);
    HYPRE_BoomerAMGSetMaxIter(s.amg, 1);
    HYPRE_BoomerAMGSetPrintLevel(s.amg, 0);
  }

  if (amg && options.energy_tolerance > 0) {
    HYPRE_BoomerAMGSetup(s.amg, parcsr, pb, px);
    report.setup_s = seconds_since(t_setup);
    const auto t_solve = Clock::now();
    pcg_with_energy_estimate(parcsr, pb, px, s.amg, A.comm, A.ilower, A.iupper(), options, report);
    report.solve_s = seconds_since(t_solve);
  } else {
    HYPRE_ParCSRPCGCreate(A.comm, &s.pcg);
    HYPRE_PCGSetTol(s.pcg, options.tolerance);
    HYPRE_PCGSetMaxIter(s.pcg, options.max_iterations);
    HYPRE_PCGSetTwoNorm(s.pcg, 1);
    HYPRE_PCGSetPrintLevel(s.pcg, 0);
    HYPRE_PCGSetLogging(s.pcg, 1);
    if (amg)
      HYPRE_PCGSetPrecond(s.pcg, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSolve),
                          reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSetup), s.amg);
    else
      HYPRE_PCGSetPrecond(s.pcg, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_ParCSRDiagScale),
                          reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_ParCSRDiagScaleSetup),
                          nullptr);
    HYPRE_ParCSRPCGSetup(s.pcg, parcsr, pb, px);
    report.setup_s = seconds_since(t_setup);

    const auto t_solve = Clock::now();
    HYPRE_ParCSRPCGSolve(s.pcg, parcsr, pb, px);
    const int hypre_error = HYPRE_GetError();
    HYPRE_ClearAllErrors();
    report.solve_s = seconds_since(t_solve);

    HYPRE_Int its = 0;
    HYPRE_Real rel = 0;
    HYPRE_PCGGetNumIterations(s.pcg, &its);
    HYPRE_PCGGetFinalRelativeResidualNorm(s.pcg, &rel);
    report.iterations = its;
    report.convergence_factor = its > 0 ? std::pow(rel, 1.0 / its) : 0.0;
    if (!std::isfinite(rel))
      report.status = SolveStatus::Breakdown;
    else if (rel > options.tolerance || (hypre_error & HYPRE_ERROR_CONV))
      report.status = SolveStatus::NotConverged;
    else
      report.status = SolveStatus::Converged;
  }
  {  // The true residual, b − A x, with Hypre's distributed products.
    IJVector ir;
    HYPRE_ParVector r = build_vector(A, b, ir);
    HYPRE_ParCSRMatrixMatvec(-1.0, parcsr, px, 1.0, r);
    HYPRE_Real rr = 0, bb = 0;
    HYPRE_ParVectorInnerProd(r, r, &rr);
    HYPRE_ParVectorInnerProd(pb, pb, &bb);
    report.relative_residual = bb > 0 ? std::sqrt(rr / bb) : 0.0;
  }
  get_values(A, ix, x);
  if (amg) {
    report.parameters["strong_threshold"] = detail::concat(o.strong_threshold);
    report.parameters["coarsening"] = o.coarsening;
    report.parameters["interpolation"] = o.interpolation;
    report.parameters["p_max"] = std::to_string(o.p_max);
    report.parameters["smoother"] = o.smoother;
    report.parameters["aggressive_levels"] = std::to_string(o.aggressive_levels);
    report.parameters["sweeps"] = std::to_string(o.sweeps);
  } else {
    report.parameters["preconditioner"] = "jacobi";
  }
}

/// The row counts of every rank of `comm`.
std::vector<int> gather_counts(MPI_Comm comm, int n_local) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<int> counts(size, n_local);
  if (size > 1) MPI_Allgather(&n_local, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  return counts;
}

}  // namespace

void solve_hypre_amg_pcg(const CsrMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                         const LinearSolverOptions& options, SolveReport& report) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  COADAPT_VERIFY(initialized, "Hypre needs MPI: create a coadapt::MpiSession in main()");
  const MPI_Comm comm = options.distributed ? MPI_COMM_WORLD : MPI_COMM_SELF;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const int n = A.n_rows;
  // Every rank holds the whole matrix and contributes a contiguous row block.
  std::vector<int> lo(size + 1);
  for (int r = 0; r <= size; ++r) lo[r] = static_cast<int>(static_cast<long long>(n) * r / size);
  RowView view;
  view.comm = comm;
  view.ilower = lo[rank];
  view.n_local = lo[rank + 1] - lo[rank];
  view.row_ptr = A.row_ptr.data() + view.ilower;
  view.col_idx = A.col_idx.data();
  view.values = A.values.data();
  std::vector<double> local(x.begin() + view.ilower, x.begin() + view.ilower + view.n_local);
  solve_rows(view, b.data() + view.ilower, local.data(), options, report);

  // Gather the solution onto every rank.
  if (size == 1) {
    x = std::move(local);
  } else {
    std::vector<int> counts(size), displs(size);
    for (int r = 0; r < size; ++r) {
      counts[r] = lo[r + 1] - lo[r];
      displs[r] = lo[r];
    }
    MPI_Allgatherv(local.data(), view.n_local, MPI_DOUBLE, x.data(), counts.data(), displs.data(),
                   MPI_DOUBLE, comm);
  }
  // Times: the slowest rank's.
  if (options.distributed) {
    report.setup_s = mpi_max(report.setup_s);
    report.solve_s = mpi_max(report.solve_s);
  }
  report.parameters["ranks"] = std::to_string(size);
  report.rows_per_rank.resize(size);
  for (int r = 0; r < size; ++r) report.rows_per_rank[r] = lo[r + 1] - lo[r];
}

namespace {
RowView view_of(const CsrRowBlock& A) {
  RowView v;
  v.comm = A.distributed ? MPI_COMM_WORLD : MPI_COMM_SELF;
  v.ilower = A.first_row;
  v.n_local = A.rows.n_rows;
  v.row_ptr = A.rows.row_ptr.data();
  v.col_idx = A.rows.col_idx.data();
  v.values = A.rows.values.data();
  return v;
}

/// The block's row ranges must tile [0, n_global) in rank order.
void check_block(const CsrRowBlock& A) {
  COADAPT_CHECK(A.rows.n_rows >= 0 && static_cast<int>(A.rows.row_ptr.size()) == A.rows.n_rows + 1,
                "distributed system: malformed row block");
  const RowView v = view_of(A);
  const std::vector<int> counts = gather_counts(v.comm, v.n_local);
  int rank = 0;
  MPI_Comm_rank(v.comm, &rank);
  int first = 0;
  for (int r = 0; r < rank; ++r) first += counts[r];
  int total = 0;
  for (const int c : counts) total += c;
  COADAPT_VERIFY(first == A.first_row && total == A.n_global, "rank ", rank, "'s rows start at ",
                 A.first_row, " (expected ", first, ") and the blocks cover ", total, " of ",
                 A.n_global, " rows");
}
}  // namespace

SolveReport solve_distributed(const CsrRowBlock& A, const std::vector<double>& b,
                              std::vector<double>& x, const LinearSolverOptions& options) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  COADAPT_VERIFY(initialized, "Hypre needs MPI: create a coadapt::MpiSession in main()");
  COADAPT_CHECK(options.type == SolverType::AmgPcg || options.type == SolverType::CgJacobi,
                "a distributed system is solved with amg-pcg or cg-jacobi, not ",
                to_string(options.type));
  COADAPT_CHECK(options.tolerance > 0 && options.max_iterations > 0,
                "linear solver: tolerance and max iterations must be positive");
  check_block(A);
  const int n_local = A.rows.n_rows;
  COADAPT_CHECK(static_cast<int>(b.size()) == n_local, "distributed system: right-hand side has ",
                b.size(), " entries for ", n_local, " rows");
  if (static_cast<int>(x.size()) != n_local) x.assign(n_local, 0.0);
  const RowView view = view_of(A);
  SolveReport report;
  report.type = options.type;
  solve_rows(view, b.data(), x.data(), options, report);
  if (A.distributed) {
    report.setup_s = mpi_max(report.setup_s);
    report.solve_s = mpi_max(report.solve_s);
  }
  report.rows_per_rank = gather_counts(view.comm, n_local);
  report.parameters["ranks"] = std::to_string(report.rows_per_rank.size());
  report.parameters["tolerance"] = detail::concat(options.tolerance);
  report.parameters["max_iterations"] = std::to_string(options.max_iterations);
  if (options.energy_tolerance > 0 && options.type == SolverType::AmgPcg)
    report.parameters["energy_tolerance"] = detail::concat(options.energy_tolerance);
  record_peak_rss(report, view.comm);
  return report;
}

void multiply_distributed(const CsrRowBlock& A, const std::vector<double>& x,
                          std::vector<double>& y) {
  check_block(A);
  COADAPT_CHECK(static_cast<int>(x.size()) == A.rows.n_rows, "distributed product: x has ",
                x.size(), " entries for ", A.rows.n_rows, " rows");
  const RowView view = view_of(A);
  IJMatrix ij;
  HYPRE_ParCSRMatrix parcsr = build_matrix(view, ij);
  IJVector ix, iy;
  HYPRE_ParVector px = build_vector(view, x.data(), ix);
  HYPRE_ParVector py = build_vector(view, x.data(), iy);
  HYPRE_ParCSRMatrixMatvec(1.0, parcsr, px, 0.0, py);
  y.resize(x.size());
  get_values(view, iy, y.data());
}

}  // namespace coadapt
