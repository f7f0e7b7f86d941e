// Linear solvers on FE matrices: AMG stays bounded where CG-Jacobi grows,
// all solvers agree, and failures are statuses, not exceptions.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

ProblemSpec poisson() {
  ProblemSpec s;
  s.rhs = "2*pi^2*sin(pi*x)*sin(pi*y)";
  s.exact_solution = "sin(pi*x)*sin(pi*y)";
  return s;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

}  // namespace

TEST(LinearSolver, AmgBoundedWhileCgJacobiGrows) {
  const Problem problem(poisson());
  Mesh mesh = triangulate(Domain::rectangle(0, 1, 0, 1), {0.1});
  std::vector<int> amg, jacobi;
  for (int level = 0; level <= 4; ++level) {
    if (level > 0) mesh = refine_uniform(mesh);
    FeProblem fe(mesh, problem, {1});
    fe.assemble();
    LinearSolverOptions o;
    const SolveReport a = fe.solve(o);
    ASSERT_TRUE(a.converged());
    EXPECT_LE(a.relative_residual, 2e-10);
    EXPECT_GT(a.convergence_factor, 0.0);
    EXPECT_LT(a.convergence_factor, 0.3);
    amg.push_back(a.iterations);
    std::vector<double> x(fe.n_dofs(), 0.0);
    o.type = SolverType::CgJacobi;
    o.max_iterations = 100000;
    const SolveReport j = solve_linear(fe.matrix(), fe.rhs(), x, o);
    ASSERT_TRUE(j.converged());
    jacobi.push_back(j.iterations);
    EXPECT_LT(max_diff(x, fe.solution()), 1e-7);
  }
  for (const int its : amg) EXPECT_LE(its, 15);
  // CG iterations grow like 1/h: ×2 per refinement in theory, ×16 over four.
  EXPECT_GE(jacobi.back(), 8 * jacobi.front());
  for (std::size_t k = 1; k < jacobi.size(); ++k) EXPECT_GT(jacobi[k], jacobi[k - 1]);
}

TEST(LinearSolver, AllSolversAgree) {
  const Problem problem(poisson());
  const Mesh mesh = refine_uniform(triangulate(Domain::lshape(), {0.1}));
  FeProblem fe(mesh, problem, {2});
  fe.assemble();
  std::vector<std::vector<double>> x;
  for (const auto type :
       {SolverType::Direct, SolverType::AmgPcg, SolverType::CgJacobi, SolverType::CgIc}) {
    LinearSolverOptions o;
    o.type = type;
    o.tolerance = 1e-12;
    o.max_iterations = 100000;
    std::vector<double> xi;
    const SolveReport r = solve_linear(fe.matrix(), fe.rhs(), xi, o);
    ASSERT_TRUE(r.converged()) << to_string(type);
    EXPECT_LT(r.relative_residual, 1e-10) << to_string(type);
    x.push_back(xi);
  }
  for (std::size_t k = 1; k < x.size(); ++k) EXPECT_LT(max_diff(x[k], x[0]), 1e-8);
}

TEST(LinearSolver, AmgParametersAreUsedAndReported) {
  const Problem problem(poisson());
  const Mesh mesh = refine_uniform(triangulate(Domain::rectangle(0, 1, 0, 1), {0.05}));
  FeProblem fe(mesh, problem, {1});
  fe.assemble();
  LinearSolverOptions o;
  o.amg.coarsening = "PMIS";
  o.amg.interpolation = "classical";
  o.amg.smoother = "l1-jacobi";
  o.amg.strong_threshold = 0.5;
  const SolveReport r = fe.solve(o);
  EXPECT_TRUE(r.converged());
  EXPECT_EQ(r.parameters.at("coarsening"), "PMIS");
  EXPECT_EQ(r.parameters.at("smoother"), "l1-jacobi");
  EXPECT_EQ(r.parameters.at("strong_threshold"), "0.5");
  o.amg.coarsening = "bogus";
  EXPECT_INPUT_ERROR(fe.solve(o), "Solver/amg coarsening: unknown value 'bogus'");
}

TEST(LinearSolver, NotConvergedIsAStatus) {
  const Problem problem(poisson());
  const Mesh mesh = refine_uniform(triangulate(Domain::rectangle(0, 1, 0, 1), {0.05}));
  FeProblem fe(mesh, problem, {1});
  fe.assemble();
  for (const auto type : {SolverType::AmgPcg, SolverType::CgJacobi, SolverType::CgIc}) {
    LinearSolverOptions o;
    o.type = type;
    o.max_iterations = 2;
    const SolveReport r = fe.solve(o);
    EXPECT_EQ(r.status, SolveStatus::NotConverged) << to_string(type);
    EXPECT_GT(r.relative_residual, o.tolerance);
    EXPECT_LE(r.iterations, 2);
  }
}

TEST(LinearSolver, ZeroRightHandSideAndNaN) {
  CsrMatrix A;
  A.n_rows = 2;
  A.row_ptr = {0, 2, 4};
  A.col_idx = {0, 1, 0, 1};
  A.values = {2, -1, -1, 2};
  std::vector<double> x{5, 5};
  EXPECT_TRUE(solve_linear(A, {0, 0}, x, {}).converged());
  EXPECT_EQ(x, (std::vector<double>{0, 0}));
  const SolveReport r = solve_linear(A, {1, NAN}, x, {});
  EXPECT_EQ(r.status, SolveStatus::Breakdown);
  EXPECT_INPUT_ERROR(solve_linear(A, {1}, x, {}), "right-hand side has 1 entries for 2 rows");
}

namespace {
double energy_norm(const CsrMatrix& A, const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> e(a.size()), Ae;
  for (std::size_t i = 0; i < a.size(); ++i) e[i] = a[i] - b[i];
  A.multiply(e, Ae);
  double s = 0;
  for (std::size_t i = 0; i < e.size(); ++i) s += e[i] * Ae[i];
  return std::sqrt(std::max(0.0, s));
}
}  // namespace

TEST(LinearSolver, EnergyToleranceStopsAtTheAlgebraicErrorItEstimates) {
  // Rotated anisotropic diffusion (smooth-aniso's K): a hard case for the
  // estimate's geometric tail.
  ProblemSpec s;
  s.constants = "e=1e-2, c=cos(pi/6), n=sin(pi/6)";
  s.diffusion = "c^2+e*n^2; (1-e)*n*c; n^2+e*c^2";
  s.rhs = "1 + x*y";
  const Problem problem(s);
  const Mesh mesh =
      refine_uniform(refine_uniform(triangulate(Domain::rectangle(0, 1, 0, 1), {0.05})));
  FeProblem fe(mesh, problem, {1});
  fe.assemble();
  const CsrMatrix& A = fe.matrix();
  LinearSolverOptions o;
  o.tolerance = 1e-14;
  std::vector<double> exact;
  ASSERT_TRUE(solve_linear(A, fe.rhs(), exact, o).converged());
  const double scale = energy_norm(A, exact, std::vector<double>(exact.size(), 0.0));

  // Without an energy stop the written-out PCG is Hypre's: the same
  // iterations to the same residual tolerance.
  o.tolerance = 1e-10;
  std::vector<double> x_hypre, x_own;
  const SolveReport hypre = solve_linear(A, fe.rhs(), x_hypre, o);
  o.energy_tolerance = 1e-300;
  const SolveReport own = solve_linear(A, fe.rhs(), x_own, o);
  ASSERT_TRUE(hypre.converged());
  ASSERT_TRUE(own.converged());
  EXPECT_FALSE(own.stopped_on_energy);
  EXPECT_NEAR(own.iterations, hypre.iterations, 1);
  EXPECT_LT(max_diff(x_own, x_hypre), 1e-8);
  EXPECT_EQ(own.parameters.at("energy_tolerance"), "1e-300");

  int last_iterations = 0;
  for (const double relative : {1e-2, 1e-4, 1e-6, 1e-8}) {
    o.tolerance = 1e-14;
    o.energy_tolerance = relative * scale;
    std::vector<double> x;
    const SolveReport r = solve_linear(A, fe.rhs(), x, o);
    ASSERT_TRUE(r.converged()) << relative;
    EXPECT_TRUE(r.stopped_on_energy) << relative;
    const double error = energy_norm(A, exact, x);
    // It stops where it says: the true algebraic error is below the
    // tolerance and the estimate is within a factor 2 of it (measured: 0.95-1.07).
    EXPECT_LE(error, o.energy_tolerance) << relative;
    EXPECT_LE(r.energy_error_estimate, o.energy_tolerance) << relative;
    EXPECT_GT(r.energy_error_estimate, error / 2) << relative;
    EXPECT_LT(r.energy_error_estimate, 2 * error) << relative;
    EXPECT_GT(r.asymptotic_factor, 0.0);
    EXPECT_LT(r.asymptotic_factor, 1.0);
    EXPECT_GT(r.iterations, last_iterations) << relative;
    last_iterations = r.iterations;
  }
  EXPECT_LT(last_iterations, hypre.iterations + 3);

  o.energy_tolerance = NAN;
  std::vector<double> x;
  EXPECT_INPUT_ERROR(solve_linear(A, fe.rhs(), x, o), "energy tolerance must be finite and >= 0");
}
