#pragma once
// The barycentric gradients of a tetrahedron, shared by the recovery and
// the estimators on tetrahedra. Private to the adapt library.
#include <Eigen/Dense>
#include <array>
#include <vector>

#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt::detail {

/// ∇λ_i of the barycentric coordinates and the volume of tetrahedron t.
/// ∇λ_i = −n_i / h_i, n_i the outward unit normal of the face opposite
/// vertex i and h_i the height onto it.
struct TetGeometry {
  double volume;
  std::array<Point3, 4> grad;
};
inline TetGeometry tet_geometry(const VolumeMesh& m, int t) {
  const auto& T = m.tetrahedra[t];
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) A(i, k) = m.points[T[i + 1]][k] - m.points[T[0]][k];
  // x = x₀ + Aᵀ λ, so ∇λ_{i+1} is column i of A⁻¹.
  const Eigen::Matrix3d inv = A.inverse();
  TetGeometry g;
  g.volume = A.determinant() / 6;
  for (int i = 0; i < 3; ++i) g.grad[i + 1] = {inv(0, i), inv(1, i), inv(2, i)};
  for (int k = 0; k < 3; ++k) g.grad[0][k] = -(g.grad[1][k] + g.grad[2][k] + g.grad[3][k]);
  return g;
}

/// ∇u_h on tetrahedron t of the P1 field u (one value per vertex).
inline Point3 element_gradient(const VolumeMesh& m, const std::vector<double>& u, int t,
                               const TetGeometry& g) {
  Point3 d{0, 0, 0};
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) d[k] += u[m.tetrahedra[t][i]] * g.grad[i][k];
  return d;
}

}  // namespace coadapt::detail
