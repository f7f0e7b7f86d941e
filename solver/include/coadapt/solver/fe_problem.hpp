#pragma once
/// \file fe_problem.hpp
/// `FeProblem`: the finite-element discretisation of a `Problem` on a `Mesh`
/// with deal.II's simplex Lagrange elements (FE_SimplexP, degree 1 or 2).

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/solver/linear_solver.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

struct FeOptions {
  int degree = 1;  ///< 1 | 2
  /// With several ranks in MPI_COMM_WORLD: split the system over them. The
  /// cells are partitioned by METIS, the degrees of freedom numbered rank by
  /// rank (an interface DoF goes to the lowest rank among its cells'). Each
  /// rank builds its deal.II triangulation from its own cells and a ghost
  /// layer, assembles and integrates only its own cells, and holds only its
  /// own rows of the matrix (`matrix_rows()`). Every rank still holds the
  /// whole `Mesh`, and each solve's solution is gathered onto every rank.
  /// Every rank must construct, assemble, solve, set solutions and write
  /// VTU alike (the steps are collective). With one rank it changes nothing.
  bool distributed = false;
};

/// The files of a distributed VTU output asked for as `path` (X.vtu): the
/// record X.pvtu's path without its extension, and each rank's piece
/// (X-R.vtu, relative to the record's directory).
std::pair<std::string, std::vector<std::string>> parallel_vtu_names(const std::string& path,
                                                                    int ranks);

/// The FE options of a problem solved with `solver`: distributed when the
/// solve is (AMG-PCG on several ranks), so that no rank holds the whole
/// matrix.
FeOptions fe_options_for(int degree, const LinearSolverOptions& solver);

/// Errors of the discrete solution against the exact one (needs an exact solution).
struct ErrorNorms {
  double L2 = 0;  ///< ‖u − u_h‖_{L²(Ω)}
  double H1 = 0;  ///< |u − u_h|_{H¹(Ω)} (seminorm)
  /// ‖K^{1/2}∇(u − u_h)‖_{L²(Ω)}, the energy norm of the diffusion operator
  /// (equal to H1 when K = I): the norm in which the Galerkin solution is
  /// best, and the one that K-aligned meshes trade the H¹ seminorm for.
  double energy = 0;
  /// Per triangle: squared L² and squared H¹-seminorm error contributions.
  std::vector<double> cell_L2_squared, cell_H1_squared;
};

/// A P1 or P2 Lagrange function on a mesh by its nodal values: one value per
/// vertex and, for P2, one per edge midpoint in the order of `unique_edges(mesh)`.
struct NodalField {
  int degree = 1;
  std::vector<double> vertex_values;
  std::vector<double> edge_values;  ///< P2 only
};

/// Discretisation, assembly, solution and error evaluation of one problem on
/// one mesh. Typical use, as in a deal.II tutorial:
///
///     FeProblem fe(mesh, problem, {degree});
///     fe.assemble();
///     SolveReport r = fe.solve(solver_options);
///     ErrorNorms e = fe.errors();
///
/// The mesh's boundary markers select the Dirichlet/Neumann data of `problem`.
/// `mesh` and `problem` must outlive the object.
class FeProblem {
 public:
  /// Builds the deal.II triangulation and distributes the degrees of freedom.
  /// \pre `mesh.check().ok`. \throws InputError for degree ∉ {1, 2}.
  FeProblem(const Mesh& mesh, const Problem& problem, const FeOptions& options = {});
  ~FeProblem();

  int n_dofs() const;
  int degree() const;

  /// Assembles the stiffness matrix (with Dirichlet rows condensed
  /// symmetrically) and the right-hand side.
  void assemble();
  /// The whole matrix. \pre `assemble()` was called, and the system is
  /// not distributed (`is_distributed()`).
  const CsrMatrix& matrix() const;
  /// This rank's rows of the matrix (all of them unless distributed).
  /// \pre `assemble()` was called.
  const CsrRowBlock& matrix_rows() const;
  /// The right-hand side of this rank's rows (all rows unless distributed).
  const std::vector<double>& rhs() const;
  /// Whether the system is split over several ranks (FeOptions::distributed).
  bool is_distributed() const;
  /// The rank that assembles each triangle (all 0 unless distributed).
  std::vector<int> cell_owners() const;
  /// The degree of freedom of each node: the vertices in mesh order, then
  /// (P2) the edge midpoints in the order of `unique_edges(mesh)`. The
  /// numbering of a distributed system differs from a serial one's.
  std::vector<int> node_dofs() const;

  /// Solves the assembled system; the solution is kept.
  SolveReport solve(const LinearSolverOptions& options);
  /// Solves the assembled system into `x` (all `n_dofs()` values; the
  /// initial guess on entry, zeros when its size is wrong) and keeps
  /// nothing: a diagnostic solve beside the loop's own.
  SolveReport solve_copy(const LinearSolverOptions& options, std::vector<double>& x) const;
  /// Sets the solution from a vector of `n_dofs()` values (e.g. solved elsewhere);
  /// the Dirichlet values are imposed.
  void set_solution(const std::vector<double>& x);
  const std::vector<double>& solution() const;

  /// Discrete solution at the mesh vertices (#V values).
  std::vector<double> vertex_values() const;
  /// The discrete solution as nodal values (vertices, and edge midpoints for P2).
  NodalField nodal_field() const;

  /// Sets the initial guess of the next `solve()` to the interpolant of `f`
  /// (e.g. the previous cycle's solution), with the Dirichlet values imposed.
  /// \pre `assemble()` was called.
  void set_initial_guess(const std::function<double(const Point2&)>& f);

  /// L² and H¹-seminorm errors by high-order quadrature (Witherden–Vincent,
  /// exact to degree 2p+3). \pre the problem has an exact solution.
  ErrorNorms errors() const;

  /// Writes a VTU file: the solution (quadratic cells for P2), the exact
  /// solution and the error when known, plus the given per-triangle fields.
  /// Distributed, every rank must call it: each writes its own cells to a
  /// piece and rank 0 the record (`parallel_vtu_names`).
  void write_vtu(const std::string& path,
                 const std::map<std::string, std::vector<double>>& cell_fields = {}) const;

  /// Seconds spent in the constructor (triangulation + DoFs + sparsity) and in `assemble()`.
  double setup_seconds() const;
  double assemble_seconds() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadapt
