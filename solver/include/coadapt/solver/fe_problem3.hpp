#pragma once
/// \file fe_problem3.hpp
/// `FeProblem3`: the finite-element discretisation of a 3D `Problem` on a
/// tetrahedral `VolumeMesh` with deal.II's FE_SimplexP<3> (degree 1 or 2),
/// the counterpart of `FeProblem`.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/volume_mesh.hpp"
#include "coadapt/solver/fe_problem.hpp"

namespace coadapt {

/// Discretisation, assembly, solution and errors of a 3D problem on one
/// tetrahedral mesh; used like `FeProblem`. The mesh's triangle markers are
/// the boundary markers (every boundary face must be one of its triangles).
/// `mesh` and `problem` must outlive the object.
class FeProblem3 {
 public:
  /// Builds the deal.II triangulation (coadapt's vertex numbering kept) and
  /// distributes the degrees of freedom. \pre `problem.dimension() == 3`.
  /// \throws InputError for an invalid mesh, a boundary face without a
  /// marker, or degree ∉ {1, 2}.
  FeProblem3(const VolumeMesh& mesh, const Problem& problem, const FeOptions& options = {});
  ~FeProblem3();

  int n_dofs() const;
  int degree() const;

  /// Assembles the stiffness matrix (Dirichlet rows condensed symmetrically)
  /// and the right-hand side. \throws InputError naming the point where the
  /// diffusion tensor is not symmetric positive definite.
  void assemble();
  const CsrMatrix& matrix() const;
  const std::vector<double>& rhs() const;

  SolveReport solve(const LinearSolverOptions& options);
  void set_solution(const std::vector<double>& x);
  const std::vector<double>& solution() const;

  /// The discrete solution at the mesh vertices (#V values).
  std::vector<double> vertex_values() const;
  /// The next solve's initial guess: the interpolant of `f` (Dirichlet values imposed).
  void set_initial_guess(const std::function<double(const Point3&)>& f);

  /// L², H¹-seminorm and energy errors by Witherden–Vincent quadrature exact
  /// to degree 2p + 2; per-tetrahedron contributions in mesh order.
  ErrorNorms errors() const;

  /// VTU with the solution (quadratic tetrahedra for P2), the exact solution
  /// and the error when known, the region and the given per-tetrahedron fields.
  void write_vtu(const std::string& path,
                 const std::map<std::string, std::vector<double>>& cell_fields = {}) const;

  double setup_seconds() const;
  double assemble_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadapt
