// Run with 2 MPI ranks: the distributed BoomerAMG-PCG solve equals the
// one-rank solve of the same system.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/mpi.hpp"

using namespace coadapt;

TEST(Mpi, TwoRanksEqualOneRank) {
  ASSERT_EQ(mpi_size(), 2) << "run this test under mpirun -np 2";
  ProblemSpec s;
  s.diffusion = "1+x^2; 0.3*x*y; 1+y^2";
  s.rhs = "1 + x*y";
  const Problem problem(s);
  const Mesh mesh = refine_uniform(refine_uniform(triangulate(Domain::lshape(), {0.1})));
  FeProblem fe(mesh, problem, {1});
  fe.assemble();
  LinearSolverOptions o;
  o.tolerance = 1e-13;
  std::vector<double> x2, x1;
  o.distributed = true;
  const SolveReport r2 = solve_linear(fe.matrix(), fe.rhs(), x2, o);
  o.distributed = false;
  const SolveReport r1 = solve_linear(fe.matrix(), fe.rhs(), x1, o);
  ASSERT_TRUE(r2.converged());
  ASSERT_TRUE(r1.converged());
  EXPECT_EQ(r2.parameters.at("ranks"), "2");
  EXPECT_EQ(r1.parameters.at("ranks"), "1");
  // Per rank: the row blocks cover the system, and every rank's memory is reported.
  ASSERT_EQ(r2.rows_per_rank.size(), 2u);
  EXPECT_EQ(r2.rows_per_rank[0] + r2.rows_per_rank[1], fe.matrix().n_rows);
  EXPECT_LE(std::abs(r2.rows_per_rank[0] - r2.rows_per_rank[1]), 1);
  ASSERT_EQ(r2.peak_rss_mb_per_rank.size(), 2u);
  for (const double m : r2.peak_rss_mb_per_rank) EXPECT_GT(m, 1);
  ASSERT_EQ(r1.rows_per_rank, std::vector<int>{fe.matrix().n_rows});
  ASSERT_EQ(r1.peak_rss_mb_per_rank.size(), 1u);
  double diff = 0, norm = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    diff = std::max(diff, std::abs(x1[i] - x2[i]));
    norm = std::max(norm, std::abs(x1[i]));
  }
  EXPECT_LT(diff, 1e-10 * norm);
  EXPECT_LE(r2.iterations, 20);

  // The written-out PCG of the balanced stop (its inner products and
  // matrix-vector products are Hypre's distributed ones) stops where it
  // says on 2 ranks as on 1 (their AMG hierarchies differ, so do the
  // iterates): the true algebraic error, against the 1e-13 solution, is
  // below the tolerance and within a factor 2 of the estimate.
  const auto energy_error = [&](const std::vector<double>& x) {
    std::vector<double> e(x.size()), Ae;
    for (std::size_t i = 0; i < x.size(); ++i) e[i] = x[i] - x1[i];
    fe.matrix().multiply(e, Ae);
    double s = 0;
    for (std::size_t i = 0; i < e.size(); ++i) s += e[i] * Ae[i];
    return std::sqrt(std::max(0.0, s));
  };
  o.energy_tolerance = 1e-6;
  for (const bool distributed : {true, false}) {
    o.distributed = distributed;
    std::vector<double> x;
    const SolveReport r = solve_linear(fe.matrix(), fe.rhs(), x, o);
    ASSERT_TRUE(r.converged()) << distributed;
    EXPECT_TRUE(r.stopped_on_energy) << distributed;
    EXPECT_LT(r.iterations, r2.iterations) << distributed;
    const double error = energy_error(x);
    EXPECT_LE(error, o.energy_tolerance) << distributed;
    EXPECT_GT(r.energy_error_estimate, error / 2) << distributed;
    EXPECT_LT(r.energy_error_estimate, 2 * error) << distributed;
  }
}

// The 3D system: tetrahedra, an anisotropic K, P2; 2 ranks equal 1 to 1e-10.
TEST(Mpi, TwoRanksEqualOneRankIn3d) {
  ASSERT_EQ(mpi_size(), 2) << "run this test under mpirun -np 2";
  ProblemSpec s;
  s.dimension = 3;
  s.diffusion = "1 + x^2; 0.2; 0.1*z; 1; 0; 2";
  s.rhs = "1 + x*y*z";
  const Problem problem(s);
  const VolumeMesh mesh = refine_uniform(structured_box(4, 3, 5, {0, 1, 0, 1, 0, 2}));
  FeProblem3 fe(mesh, problem, {2});
  fe.assemble();
  LinearSolverOptions o;
  o.tolerance = 1e-13;
  std::vector<double> x2, x1;
  o.distributed = true;
  const SolveReport r2 = solve_linear(fe.matrix(), fe.rhs(), x2, o);
  o.distributed = false;
  const SolveReport r1 = solve_linear(fe.matrix(), fe.rhs(), x1, o);
  ASSERT_TRUE(r2.converged());
  ASSERT_TRUE(r1.converged());
  EXPECT_EQ(r2.parameters.at("ranks"), "2");
  double diff = 0, norm = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    diff = std::max(diff, std::abs(x1[i] - x2[i]));
    norm = std::max(norm, std::abs(x1[i]));
  }
  EXPECT_GT(norm, 0.01);
  EXPECT_LT(diff, 1e-10 * norm);
}
