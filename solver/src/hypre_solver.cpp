// BoomerAMG-preconditioned CG through Hypre's IJ/ParCSR interface. Every rank
// holds the same CSR matrix; rank r contributes the contiguous row block
// [lo_r, hi_r] and the solution is gathered back onto every rank.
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
  // Contiguous row blocks.
  std::vector<int> lo(size + 1);
  for (int r = 0; r <= size; ++r) lo[r] = static_cast<int>(static_cast<long long>(n) * r / size);
  const int ilower = lo[rank], iupper = lo[rank + 1] - 1, n_local = iupper - ilower + 1;

  const auto t_setup = Clock::now();
  IJMatrix ij;
  HYPRE_IJMatrixCreate(comm, ilower, iupper, ilower, iupper, &ij.m);
  HYPRE_IJMatrixSetObjectType(ij.m, HYPRE_PARCSR);
  {
    std::vector<HYPRE_Int> diag(n_local, 0), offd(n_local, 0);
    for (int i = ilower; i <= iupper; ++i)
      for (int k = A.row_ptr[i]; k < A.row_ptr[i + 1]; ++k)
        (A.col_idx[k] >= ilower && A.col_idx[k] <= iupper ? diag : offd)[i - ilower]++;
    HYPRE_IJMatrixSetDiagOffdSizes(ij.m, diag.data(), offd.data());
  }
  HYPRE_IJMatrixInitialize(ij.m);
  {
    std::vector<HYPRE_Int> rows(n_local), ncols(n_local);
    for (int i = 0; i < n_local; ++i) {
      rows[i] = ilower + i;
      ncols[i] = A.row_ptr[ilower + i + 1] - A.row_ptr[ilower + i];
    }
    const int k0 = A.row_ptr[ilower];
    HYPRE_IJMatrixSetValues(ij.m, n_local, ncols.data(), rows.data(), A.col_idx.data() + k0,
                            A.values.data() + k0);
  }
  HYPRE_IJMatrixAssemble(ij.m);
  HYPRE_ParCSRMatrix parcsr = nullptr;
  HYPRE_IJMatrixGetObject(ij.m, reinterpret_cast<void**>(&parcsr));

  IJVector ib, ix;
  std::vector<HYPRE_Int> rows(n_local);
  for (int i = 0; i < n_local; ++i) rows[i] = ilower + i;
  ib.create(comm, ilower, iupper);
  ix.create(comm, ilower, iupper);
  HYPRE_IJVectorSetValues(ib.v, n_local, rows.data(), b.data() + ilower);
  HYPRE_IJVectorSetValues(ix.v, n_local, rows.data(), x.data() + ilower);
  HYPRE_IJVectorAssemble(ib.v);
  HYPRE_IJVectorAssemble(ix.v);
  HYPRE_ParVector pb = nullptr, px = nullptr;
  HYPRE_IJVectorGetObject(ib.v, reinterpret_cast<void**>(&pb));
  HYPRE_IJVectorGetObject(ix.v, reinterpret_cast<void**>(&px));

  const auto& o = options.amg;
  Solvers s;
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

  if (options.energy_tolerance > 0) {
    HYPRE_BoomerAMGSetup(s.amg, parcsr, pb, px);
    report.setup_s = seconds_since(t_setup);
    const auto t_solve = Clock::now();
    pcg_with_energy_estimate(parcsr, pb, px, s.amg, comm, ilower, iupper, options, report);
    report.solve_s = seconds_since(t_solve);
  } else {
    HYPRE_ParCSRPCGCreate(comm, &s.pcg);
    HYPRE_PCGSetTol(s.pcg, options.tolerance);
    HYPRE_PCGSetMaxIter(s.pcg, options.max_iterations);
    HYPRE_PCGSetTwoNorm(s.pcg, 1);
    HYPRE_PCGSetPrintLevel(s.pcg, 0);
    HYPRE_PCGSetLogging(s.pcg, 1);
    HYPRE_PCGSetPrecond(s.pcg, reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSolve),
                        reinterpret_cast<HYPRE_PtrToSolverFcn>(HYPRE_BoomerAMGSetup), s.amg);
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

  // Gather the solution onto every rank.
  std::vector<double> local(n_local);
  HYPRE_IJVectorGetValues(ix.v, n_local, rows.data(), local.data());
  if (size == 1) {
    x = std::move(local);
  } else {
    std::vector<int> counts(size), displs(size);
    for (int r = 0; r < size; ++r) {
      counts[r] = lo[r + 1] - lo[r];
      displs[r] = lo[r];
    }
    MPI_Allgatherv(local.data(), n_local, MPI_DOUBLE, x.data(), counts.data(), displs.data(),
                   MPI_DOUBLE, comm);
  }
  // Times: the slowest rank's.
  if (options.distributed) {
    report.setup_s = mpi_max(report.setup_s);
    report.solve_s = mpi_max(report.solve_s);
  }
  report.parameters["strong_threshold"] = detail::concat(o.strong_threshold);
  report.parameters["coarsening"] = o.coarsening;
  report.parameters["interpolation"] = o.interpolation;
  report.parameters["p_max"] = std::to_string(o.p_max);
  report.parameters["smoother"] = o.smoother;
  report.parameters["aggressive_levels"] = std::to_string(o.aggressive_levels);
  report.parameters["sweeps"] = std::to_string(o.sweeps);
  report.parameters["ranks"] = std::to_string(size);
  report.rows_per_rank.resize(size);
  for (int r = 0; r < size; ++r) report.rows_per_rank[r] = lo[r + 1] - lo[r];
}

}  // namespace coadapt
