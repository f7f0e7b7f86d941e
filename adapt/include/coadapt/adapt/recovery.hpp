#pragma once
/// \file recovery.hpp
/// Recovery of derivatives of a finite-element solution at the mesh vertices:
/// gradients (ZZ patch averaging, or polynomial-preserving recovery by a local
/// least-squares fit), Hessians (least-squares quadratic fit on the vertex
/// patch, or double L² projection) and, for P2, third derivatives (cubic fit).

#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/solver/fe_problem.hpp"

namespace coadapt {

enum class GradientRecovery {
  Averaging,  ///< ZZ: area-weighted average of the element gradients around a vertex
  Ppr         ///< gradient of a least-squares polynomial fit (degree p + 1) on the vertex patch
};
enum class HessianRecovery {
  LeastSquares,  ///< quadratic (P1) / cubic (P2) least-squares fit on the vertex patch
  L2Projection   ///< double lumped L² projection of the element gradients
};

/// "averaging" | "ppr", "least-squares" | "l2-projection". \throws InputError otherwise.
GradientRecovery parse_gradient_recovery(const std::string& name);
HessianRecovery parse_hessian_recovery(const std::string& name);

/// The four third derivatives (u_xxx, u_xxy, u_xyy, u_yyy) of a function at a point.
using CubicForm = std::array<double, 4>;

/// Vertex → triangle adjacency and the P2 edge numbering of a mesh, shared by
/// the recovery and estimator routines.
class MeshTopology {
 public:
  explicit MeshTopology(const Mesh& mesh);
  const Mesh& mesh() const { return mesh_; }
  /// Triangles around vertex v.
  const int* triangles_begin(int v) const { return &vt_index_[vt_offset_[v]]; }
  const int* triangles_end(int v) const { return &vt_index_[vt_offset_[v + 1]]; }
  /// Index (in `unique_edges(mesh)`) of local edge i of triangle t, i.e. the edge
  /// from vertex i to vertex (i + 1) % 3.
  int triangle_edge(int t, int i) const { return tri_edges_[t][i]; }
  const std::vector<std::array<int, 2>>& edges() const { return edges_; }
  /// Side of triangle t: the pieces the interior marked edges (interfaces,
  /// across which a piecewise coefficient may jump and u's gradient with it)
  /// cut the mesh into, numbered from 0; one side without interfaces.
  int side(int t) const { return side_.empty() ? 0 : side_[t]; }
  int n_sides() const { return n_sides_; }
  /// The sides of vertex v's triangles, ascending (one entry except at interfaces).
  void vertex_sides(int v, std::vector<int>& out) const;

 private:
  const Mesh& mesh_;
  std::vector<int> side_;
  int n_sides_ = 1;
  std::vector<int> vt_offset_, vt_index_;
  std::vector<std::array<int, 3>> tri_edges_;
  std::vector<std::array<int, 2>> edges_;
};

/// Value, gradient and Hessian of a P1/P2 nodal field inside triangle t at
/// barycentric coordinates `b` (weights of the triangle's vertices).
double field_value(const MeshTopology& topo, const NodalField& u, int t,
                   const std::array<double, 3>& b);
std::array<double, 2> field_gradient(const MeshTopology& topo, const NodalField& u, int t,
                                     const std::array<double, 3>& b);
/// The (constant) Hessian of u on triangle t: zero for P1.
Tensor2 field_hessian(const MeshTopology& topo, const NodalField& u, int t);

/// Recovered gradient as a nodal field of the same degree as `u` (for P2 the
/// edge values are the mean of the two endpoint fits at the midpoint; with
/// `Averaging` a P2 field gets its element gradients averaged at the nodes).
/// `collective`: every rank of MPI_COMM_WORLD calls it with the same mesh
/// and field, fits the vertices of its own block (`mpi_own_block`) and gets
/// all of them, bitwise what one rank computes alone (P1 with PPR; the other
/// cases compute everything on every rank).
std::array<std::vector<double>, 2> recover_gradient(const MeshTopology& topo, const NodalField& u,
                                                    GradientRecovery method,
                                                    bool collective = false);

/// One-sided recovered gradients at the vertices of more than one side
/// (interfaces, where u's gradient jumps): (vertex, side) → gradient of the
/// fit on that side's patch alone. P1 with PPR; empty otherwise.
using SidedGradients = std::map<std::pair<int, int>, std::array<double, 2>>;
SidedGradients recover_sided_gradients(const MeshTopology& topo, const NodalField& u,
                                       GradientRecovery method);

/// Recovered Hessian at each vertex (symmetric, possibly indefinite).
/// `collective`: as in `recover_gradient` (the least-squares fits).
std::vector<Tensor2> recover_hessian(const MeshTopology& topo, const NodalField& u,
                                     HessianRecovery method, bool collective = false);

/// Recovered third derivatives at each vertex by a least-squares cubic fit
/// (for the P2 error model).
std::vector<CubicForm> recover_third_derivatives(const MeshTopology& topo, const NodalField& u);

}  // namespace coadapt
