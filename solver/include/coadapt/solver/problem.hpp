#pragma once
/// \file problem.hpp
/// `Problem`: −∇·(K∇u) + c u = f in Ω with Dirichlet and Neumann data per
/// boundary marker, its coefficients given as muParser expressions in x, y.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// The textual form of a problem, as in the `Problem` subsection of a problem file.
struct ProblemSpec {
  std::string domain = "square(0,1,0,1)";  ///< see `parse_domain`, or a `.mesh` file
  std::string constants;                   ///< "name=value, name=value"
  std::string definitions;                 ///< "name = expression of x, y, ..." (see `Definitions`)
  std::string diffusion = "1";             ///< "K" (isotropic) or "K11; K12; K22"
  std::string reaction = "0";              ///< c ≥ 0
  std::string rhs = "0";                   ///< f
  std::string exact_solution;              ///< u, empty when unknown
  std::string exact_gradient;              ///< "ux; uy", optional
  std::string dirichlet_markers = "all";   ///< all | none | comma list
  std::string dirichlet_value;             ///< g; empty: the exact solution, or 0 without one
  std::string neumann_markers;             ///< comma list
  std::string neumann_value = "0";         ///< K∇u·n
  std::string solution_bounds;             ///< "lo, hi" (maximum principle), optional
  /// 2, or 3 for a 3D domain (set by the problem-file reader from `domain`):
  /// expressions then take z, `diffusion` is "K" or "K11; K12; K13; K22;
  /// K23; K33" and `exact gradient` "ux; uy; uz".
  int dimension = 2;
};

/// Compiled expressions of a `ProblemSpec`. Evaluation is not thread-safe.
///
/// Every evaluation checks its value: a NaN or infinite value throws
/// `InputError` naming the expression and the point.
class Problem {
 public:
  /// Parses every expression. \throws InputError naming the key and the fault.
  explicit Problem(const ProblemSpec& spec);
  ~Problem();
  Problem(Problem&&) noexcept;
  Problem& operator=(Problem&&) noexcept;

  const ProblemSpec& spec() const;
  int dimension() const;

  /// K(x) as (K11, K12, K22).
  std::array<double, 3> diffusion(const Point2& p) const;
  /// True when K is a constant multiple of the identity.
  bool diffusion_isotropic() const;
  double reaction(const Point2& p) const;
  double rhs(const Point2& p) const;
  double dirichlet_value(const Point2& p) const;
  double neumann_value(const Point2& p) const;

  bool has_exact_solution() const;
  double exact_solution(const Point2& p) const;
  /// The exact gradient: from `exact gradient` when given, otherwise by
  /// fourth-order central differences of the exact solution.
  std::array<double, 2> exact_gradient(const Point2& p) const;

  /// Whether boundary marker `m` carries Dirichlet (resp. Neumann) data.
  /// A marker that is neither gets the natural condition K∇u·n = 0.
  bool is_dirichlet(int marker) const;
  bool is_neumann(int marker) const;

  /// Checks the marker lists against the mesh's markers (a listed marker
  /// that the mesh does not have is an error naming it).
  void check_markers(const Mesh& mesh) const;

  /// The same in 3D (\pre `dimension() == 3`): K as (K11, K12, K13, K22,
  /// K23, K33), and the boundary markers of the mesh's triangles.
  std::array<double, 6> diffusion(const Point3& p) const;
  double reaction(const Point3& p) const;
  double rhs(const Point3& p) const;
  double dirichlet_value(const Point3& p) const;
  double neumann_value(const Point3& p) const;
  double exact_solution(const Point3& p) const;
  std::array<double, 3> exact_gradient(const Point3& p) const;
  void check_markers(const VolumeMesh& mesh) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadapt
