// Run with 2 MPI ranks: the distributed BoomerAMG-PCG solve equals the
// one-rank solve of the same system.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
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
  double diff = 0, norm = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    diff = std::max(diff, std::abs(x1[i] - x2[i]));
    norm = std::max(norm, std::abs(x1[i]));
  }
  EXPECT_LT(diff, 1e-10 * norm);
  EXPECT_LE(r2.iterations, 20);
}
