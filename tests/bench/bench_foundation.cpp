// Foundation benchmark: the cost of each phase of one P1 solve at about 10⁶
// DoFs, and coadapt's linear solve against raw Hypre on the same matrix with
// the same settings (run alternately in this process; best of N each).
//
//   bench_foundation [--h 0.0063] [--refinements 2] [--repeat 2] [--json FILE]
//   bench_foundation --cubes 99 [--repeat 2]   (3D: P1 Poisson on the unit cube,
//                     N³ Kuhn cubes, 10⁶ DoFs at N = 99; θ = the 3D default)
//
// Prints a table and a JSON object; it asserts nothing (benchmarks are not tests).
#include <HYPRE.h>
#include <HYPRE_krylov.h>
#include <HYPRE_parcsr_ls.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/mpi.hpp"

using namespace coadapt;
using Clock = std::chrono::steady_clock;
static double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct RawResult {
  double setup_s, solve_s;
  int iterations;
  double residual;
};

// The raw-Hypre anchor: IJ/ParCSR + BoomerAMG(HMIS, ext+i, PMax 4, hybrid
// symmetric GS, θ as coadapt's) + PCG, written directly against the Hypre API.
static RawResult raw_hypre(const CsrMatrix& A, const std::vector<double>& b, double tol,
                           double threshold) {
  const int n = A.n_rows;
  RawResult r{};
  auto t = Clock::now();
  HYPRE_IJMatrix ij;
  HYPRE_IJMatrixCreate(MPI_COMM_WORLD, 0, n - 1, 0, n - 1, &ij);
  HYPRE_IJMatrixSetObjectType(ij, HYPRE_PARCSR);
  std::vector<HYPRE_Int> sizes(n), rows(n), offd(n, 0);
  for (int i = 0; i < n; ++i) {
    sizes[i] = A.row_ptr[i + 1] - A.row_ptr[i];
    rows[i] = i;
  }
  HYPRE_IJMatrixSetDiagOffdSizes(ij, sizes.data(), offd.data());
  HYPRE_IJMatrixInitialize(ij);
  HYPRE_IJMatrixSetValues(ij, n, sizes.data(), rows.data(), A.col_idx.data(), A.values.data());
  HYPRE_IJMatrixAssemble(ij);
  HYPRE_ParCSRMatrix par;
  HYPRE_IJMatrixGetObject(ij, (void**)&par);
  HYPRE_IJVector ib, ix;
  std::vector<double> zero(n, 0.0);
  HYPRE_IJVectorCreate(MPI_COMM_WORLD, 0, n - 1, &ib);
  HYPRE_IJVectorCreate(MPI_COMM_WORLD, 0, n - 1, &ix);
  HYPRE_IJVectorSetObjectType(ib, HYPRE_PARCSR);
  HYPRE_IJVectorSetObjectType(ix, HYPRE_PARCSR);
  HYPRE_IJVectorInitialize(ib);
  HYPRE_IJVectorInitialize(ix);
  HYPRE_IJVectorSetValues(ib, n, rows.data(), b.data());
  HYPRE_IJVectorSetValues(ix, n, rows.data(), zero.data());
  HYPRE_IJVectorAssemble(ib);
  HYPRE_IJVectorAssemble(ix);
  HYPRE_ParVector pb, px;
  HYPRE_IJVectorGetObject(ib, (void**)&pb);
  HYPRE_IJVectorGetObject(ix, (void**)&px);
  HYPRE_Solver amg, pcg;
  HYPRE_BoomerAMGCreate(&amg);
  HYPRE_BoomerAMGSetCoarsenType(amg, 10);
  HYPRE_BoomerAMGSetInterpType(amg, 6);
  HYPRE_BoomerAMGSetPMaxElmts(amg, 4);
  HYPRE_BoomerAMGSetRelaxType(amg, 6);
  HYPRE_BoomerAMGSetStrongThreshold(amg, threshold);
  HYPRE_BoomerAMGSetTol(amg, 0.0);
  HYPRE_BoomerAMGSetMaxIter(amg, 1);
  HYPRE_ParCSRPCGCreate(MPI_COMM_WORLD, &pcg);
  HYPRE_PCGSetTol(pcg, tol);
  HYPRE_PCGSetMaxIter(pcg, 1000);
  HYPRE_PCGSetTwoNorm(pcg, 1);
  HYPRE_PCGSetPrecond(pcg, (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSolve,
                      (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSetup, amg);
  HYPRE_ParCSRPCGSetup(pcg, par, pb, px);
  r.setup_s = since(t);
  t = Clock::now();
  HYPRE_ParCSRPCGSolve(pcg, par, pb, px);
  r.solve_s = since(t);
  HYPRE_Int its;
  HYPRE_PCGGetNumIterations(pcg, &its);
  HYPRE_PCGGetFinalRelativeResidualNorm(pcg, &r.residual);
  r.iterations = its;
  HYPRE_ParCSRPCGDestroy(pcg);
  HYPRE_BoomerAMGDestroy(amg);
  HYPRE_IJMatrixDestroy(ij);
  HYPRE_IJVectorDestroy(ib);
  HYPRE_IJVectorDestroy(ix);
  return r;
}

int main(int argc, char** argv) {
  coadapt::tune_allocator();
  MpiSession mpi(argc, argv);
  double h = 0.0063;
  int refinements = 2, repeat = 2, cubes = 0;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--h" && i + 1 < argc)
      h = std::stod(argv[++i]);
    else if (a == "--refinements" && i + 1 < argc)
      refinements = std::stoi(argv[++i]);
    else if (a == "--repeat" && i + 1 < argc)
      repeat = std::stoi(argv[++i]);
    else if (a == "--cubes" && i + 1 < argc)
      cubes = std::stoi(argv[++i]);
    else if (a == "--json" && i + 1 < argc)
      json = argv[++i];
    else {
      std::fprintf(
          stderr,
          "usage: bench_foundation [--h H] [--refinements R] [--cubes N] [--repeat N] [--json "
          "FILE]\n");
      return 1;
    }
  }
  auto t = Clock::now();
  // 2D: a CGAL mesh refined uniformly; 3D (--cubes): a structured box.
  Mesh mesh;
  VolumeMesh volume;
  if (cubes > 0)
    volume = structured_box(cubes, cubes, cubes, {0, 1, 0, 1, 0, 1});
  else
    mesh = triangulate(Domain::rectangle(0, 1, 0, 1), {h});
  const double cdt_s = since(t);
  const int cdt_vertices = cubes > 0 ? volume.n_vertices() : mesh.n_vertices();
  t = Clock::now();
  for (int k = 0; k < refinements && cubes == 0; ++k) mesh = refine_uniform(mesh);
  const double refine_s = since(t);

  ProblemSpec spec;
  spec.rhs = "2*pi^2*sin(pi*x)*sin(pi*y)";
  spec.exact_solution = "sin(pi*x)*sin(pi*y)";
  spec.exact_gradient = "pi*cos(pi*x)*sin(pi*y); pi*sin(pi*x)*cos(pi*y)";
  if (cubes > 0) {
    spec.dimension = 3;
    spec.rhs = "3*pi^2*sin(pi*x)*sin(pi*y)*sin(pi*z)";
    spec.exact_solution = "sin(pi*x)*sin(pi*y)*sin(pi*z)";
    spec.exact_gradient =
        "pi*cos(pi*x)*sin(pi*y)*sin(pi*z); pi*sin(pi*x)*cos(pi*y)*sin(pi*z); "
        "pi*sin(pi*x)*sin(pi*y)*cos(pi*z)";
  }
  const Problem problem(spec);
  t = Clock::now();
  std::unique_ptr<FeProblem> fe2;
  std::unique_ptr<FeProblem3> fe3;
  if (cubes > 0)
    fe3 = std::make_unique<FeProblem3>(volume, problem, FeOptions{1});
  else
    fe2 = std::make_unique<FeProblem>(mesh, problem, FeOptions{1});
  const double fe_setup_s = since(t);
  if (fe3)
    fe3->assemble();
  else
    fe2->assemble();
  const double assemble_s = fe3 ? fe3->assemble_seconds() : fe2->assemble_seconds();
  const CsrMatrix& matrix = fe3 ? fe3->matrix() : fe2->matrix();
  const std::vector<double>& rhs = fe3 ? fe3->rhs() : fe2->rhs();
  const int n_cells = cubes > 0 ? volume.n_tetrahedra() : mesh.n_triangles();

  LinearSolverOptions options;
  options.tolerance = 1e-10;
  if (cubes > 0) options.amg.strong_threshold = AmgOptions::strong_threshold_3d;
  double best_coadapt = 1e300, best_raw = 1e300, c_setup = 0, c_solve = 0, r_setup = 0, r_solve = 0;
  int c_its = 0, r_its = 0;
  // coadapt's written-out PCG (the balanced stop's; its energy stop off
  // here, so it runs to the same residual tolerance): per-iteration cost
  // against Hypre's PCG.
  double best_own = 1e300, o_setup = 0, o_solve = 0;
  int o_its = 0;
  // Rotate which one runs first: the first run in a process pays for page faults.
  for (int k = 0; k < 3 * repeat; ++k) {
    const int which = (k + k / 3) % 3;
    if (which == 0) {
      const RawResult raw = raw_hypre(matrix, rhs, options.tolerance, options.amg.strong_threshold);
      if (raw.setup_s + raw.solve_s < best_raw) {
        best_raw = raw.setup_s + raw.solve_s;
        r_setup = raw.setup_s;
        r_solve = raw.solve_s;
        r_its = raw.iterations;
      }
    } else {
      LinearSolverOptions o = options;
      if (which == 2) o.energy_tolerance = 1e-300;
      std::vector<double> x;
      const SolveReport rep = solve_linear(matrix, rhs, x, o);
      double& best = which == 1 ? best_coadapt : best_own;
      if (rep.setup_s + rep.solve_s < best) {
        best = rep.setup_s + rep.solve_s;
        (which == 1 ? c_setup : o_setup) = rep.setup_s;
        (which == 1 ? c_solve : o_solve) = rep.solve_s;
        (which == 1 ? c_its : o_its) = rep.iterations;
      }
    }
  }
  if (fe3)
    fe3->solve(options);
  else
    fe2->solve(options);
  t = Clock::now();
  const ErrorNorms e = fe3 ? fe3->errors() : fe2->errors();
  const double error_s = since(t);

  const int n = fe3 ? fe3->n_dofs() : fe2->n_dofs();
  if (mpi_rank() == 0) {
    std::printf(
        "coadapt foundation benchmark: P1 Poisson on (0,1)^%d, %d DoFs, %d %s, %d rank(s), "
        "AMG threshold %g\n",
        cubes > 0 ? 3 : 2, n, n_cells, cubes > 0 ? "tetrahedra" : "triangles", mpi_size(),
        options.amg.strong_threshold);
    if (cubes > 0)
      std::printf("  mesh: structured box, %d^3 cubes (%d vertices) %.3f s\n", cubes, cdt_vertices,
                  cdt_s);
    else
      std::printf(
          "  mesh: CGAL CDT + Delaunay refinement (h=%g, %d vertices) %.3f s; %d uniform "
          "refinements %.3f s\n",
          h, cdt_vertices, cdt_s, refinements, refine_s);
    std::printf("  FE set-up (deal.II triangulation, DoFs, constraints, sparsity) %.3f s\n",
                fe_setup_s);
    std::printf("  assembly %.3f s (%.3f us per DoF)\n", assemble_s, 1e6 * assemble_s / n);
    std::printf("  AMG-PCG to 1e-10, coadapt: setup %.3f s + solve %.3f s, %d iterations\n",
                c_setup, c_solve, c_its);
    std::printf("  AMG-PCG to 1e-10, raw Hypre: setup %.3f s + solve %.3f s, %d iterations\n",
                r_setup, r_solve, r_its);
    std::printf("  ratio coadapt / raw Hypre (setup+solve, best of %d): %.3f (target <= 1.2)\n",
                repeat, best_coadapt / best_raw);
    std::printf(
        "  written-out PCG (balanced stop's, energy stop off): setup %.3f s + solve %.3f s, %d "
        "iterations; "
        "per iteration / Hypre PCG's: %.3f\n",
        o_setup, o_solve, o_its, (o_solve / std::max(1, o_its)) / (c_solve / std::max(1, c_its)));
    std::printf(
        "  error integration (L2 + H1, Witherden-Vincent, degree 2p+3) %.3f s: L2 %.3e, H1 %.3e\n",
        error_s, e.L2, e.H1);
    char buf[2048];
    std::snprintf(
        buf, sizeof buf,
        "{\"n_dofs\": %d, \"n_triangles\": %d, \"cdt_s\": %.4f, \"refine_s\": %.4f, "
        "\"fe_setup_s\": %.4f, "
        "\"assemble_s\": %.4f, \"assemble_us_per_dof\": %.4f, \"coadapt_setup_s\": %.4f, "
        "\"coadapt_solve_s\": %.4f, \"coadapt_iterations\": %d, \"raw_setup_s\": %.4f, "
        "\"raw_solve_s\": %.4f, "
        "\"raw_iterations\": %d, \"ratio\": %.4f, \"own_pcg_solve_s\": %.4f, "
        "\"own_pcg_iterations\": %d, \"error_s\": %.4f, \"error_L2\": %.4e, \"error_H1\": %.4e}\n",
        n, n_cells, cdt_s, refine_s, fe_setup_s, assemble_s, 1e6 * assemble_s / n, c_setup, c_solve,
        c_its, r_setup, r_solve, r_its, best_coadapt / best_raw, o_solve, o_its, error_s, e.L2,
        e.H1);
    std::printf("%s", buf);
    if (!json.empty()) std::ofstream(json) << buf;
  }
  return 0;
}
