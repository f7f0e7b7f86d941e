#pragma once
/// \file estimators3.hpp
/// The residual estimator of a P1 solution on tetrahedra, with the
/// anisotropic scaling of the 2D one (estimators.hpp), and its L² version.

#include <vector>

#include "coadapt/adapt/estimators.hpp"
#include "coadapt/mesh/volume_mesh.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

/// η_K² = h_min,K² ‖f − c u_h‖²_K + Σ_{F⊂∂K} w_F (h_min,K² / h_{F,K}) ‖[K∇u_h·n]‖²_F
/// for u_h P1 (one value per vertex), h_min,K the smallest height of K,
/// h_{F,K} = 3|K|/|F| its height onto F, w_F = ½ on interior faces, 1 on
/// Neumann and natural faces (against the Neumann value, or 0), 0 on
/// Dirichlet faces; the faces' markers are the mesh's triangles'. On
/// shape-regular meshes it is the classical h_K‖R‖ + h_F^{1/2}‖J‖. The
/// divergence of K∇u_h vanishes on P1 for K constant in the tetrahedron
/// (K's derivatives are left out, as in 2D). Element residuals by a
/// degree-2 rule (4 points), face jumps by a degree-2 rule (3 points).
/// \throws InputError naming a boundary face that is not among the mesh's triangles.
ErrorEstimate residual_estimate3(const VolumeMesh& mesh, const std::vector<double>& u,
                                 const Problem& problem);

/// The L² version: η_L²,K = h_min,K η_K.
ErrorEstimate residual_estimate_L2_3(const VolumeMesh& mesh, const ErrorEstimate& residual);

}  // namespace coadapt
