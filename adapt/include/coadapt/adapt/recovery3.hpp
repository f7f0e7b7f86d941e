#pragma once
/// \file recovery3.hpp
/// Recovery on tetrahedral meshes: the gradient and the Hessian of a P1
/// field at each vertex from one least-squares quadratic fit on the vertex
/// patch (polynomial-preserving: exact for quadratics), and the ZZ error
/// indicator ‖G(u_h) − ∇u_h‖ per tetrahedron.

#include <vector>

#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// Vertex → tetrahedron adjacency of a volume mesh.
class VolumeTopology {
 public:
  explicit VolumeTopology(const VolumeMesh& mesh);
  const VolumeMesh& mesh() const { return mesh_; }
  const int* tetrahedra_begin(int v) const { return &index_[offset_[v]]; }
  const int* tetrahedra_end(int v) const { return &index_[offset_[v + 1]]; }

 private:
  const VolumeMesh& mesh_;
  std::vector<int> offset_, index_;
};

/// Gradient and Hessian of the fit at every vertex.
struct Recovered3 {
  std::vector<Point3> gradient;
  std::vector<Tensor3> hessian;  ///< symmetric, possibly indefinite (Tensor3 as a symmetric matrix)
};

/// Fits u (one value per vertex) by a quadratic in coordinates normalised by
/// the patch's covariance, on the vertex's ring of neighbours widened to two
/// or three rings until the fit is determined (boundary vertices).
Recovered3 recover_derivatives3(const VolumeTopology& topo, const std::vector<double>& u);

/// The ZZ indicator per tetrahedron, η_K = ‖G − ∇u_h‖_{L²(K)} with G the P1
/// interpolant of the recovered gradients (integrated exactly).
std::vector<double> zz_indicators3(const VolumeTopology& topo, const std::vector<double>& u,
                                   const std::vector<Point3>& gradient);

}  // namespace coadapt
