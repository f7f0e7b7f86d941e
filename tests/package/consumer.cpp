// Uses coadapt through its public headers only: mesh a domain, solve a
// Poisson problem with BoomerAMG, and check the error is small.
#include <cstdio>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/mpi.hpp"

int main(int argc, char** argv) {
  coadapt::MpiSession mpi(argc, argv);
  const coadapt::Mesh mesh = coadapt::triangulate(coadapt::Domain::lshape(), {0.05});
  coadapt::ProblemSpec spec;
  spec.rhs = "2";
  spec.exact_solution = "1 - x^2";
  spec.exact_gradient = "-2*x; 0";
  const coadapt::Problem problem(spec);
  coadapt::FeProblem fe(mesh, problem, {2});
  fe.assemble();
  const coadapt::SolveReport r = fe.solve({});
  const coadapt::ErrorNorms e = fe.errors();
  std::printf("consumer: %d dofs, %d AMG iterations, L2 error %.3e\n", fe.n_dofs(), r.iterations,
              e.L2);
  return r.converged() && e.L2 < 1e-10 ? 0 : 1;
}
