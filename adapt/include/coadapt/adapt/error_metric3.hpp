#pragma once
/// \file error_metric3.hpp
/// The 3D counterparts of error_metric.hpp for the P1 loop on tetrahedra:
/// the error model of the recovered Hessian, its Lq-optimal shape and
/// normalisation to a vertex count, the continuous model's error of a
/// metric (the price of a shape step), the interpolation estimate, the
/// K⁻¹ alignment metric, and the element anisotropy the policy watches.

#include <array>
#include <vector>

#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/estimators.hpp"
#include "coadapt/mesh/metric3.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

/// Q = |H| with its eigenvalues floored at 1e-10 × the largest of the field.
std::vector<Tensor3> error_model3(const std::vector<Tensor3>& hessian);

/// The Lq-optimal exponent α of det(Q)^{−α} Q for P1 in 3D: the vertex
/// density of the optimal metric goes like |D|^{3q/(rq+3)}, so α = ((r − p −
/// 1) q + 2) / (2 (r q + 3)): 1/7 in L² (Loseille–Alauzet's det^{−1/(2p+3)}),
/// 0 in H¹ and L∞.
double lq_exponent3(ErrorNorm norm);

/// det(Q)^{−α} Q at every vertex (unnormalised).
Metric3 lp_shape3(const std::vector<Tensor3>& Q, ErrorNorm norm);

/// Scales the metric so that a unit mesh has `n_vertices` vertices
/// (`expected_vertices3`), applying the bounds after each scaling, a few
/// fixed-point steps.
void normalise_to_vertices3(const VolumeMesh& mesh, Metric3& metric, double n_vertices,
                            double h_min, double h_max, double max_anisotropy);

/// The continuous model's P1 error of a metric M on the error model Q at a
/// common complexity, as `model_error_at_equal_complexity` in 2D: the model
/// error tr(M^{−1/2} Q M^{−1/2}) per element (times √λ_max(M) for the
/// gradient), its L² norm over the tetrahedra, scaled by C^{r/3} (r = 2 for
/// L², 1 for H¹), since N ∝ C in 3D.
double model_error_at_equal_complexity3(const VolumeMesh& mesh, const std::vector<Tensor3>& Q,
                                        const Metric3& metric, ErrorNorm norm);

/// ‖Π_h q − q‖_L² summed over the tetrahedra, q the quadratic of the mean Q
/// of each tetrahedron: exactly ½ Σ_{edges ij} λᵢλⱼ eᵢⱼᵀQeᵢⱼ on it,
/// integrated with the barycentric moments. Per tetrahedron, squared, and
/// the total.
ErrorEstimate interpolation_estimate3(const VolumeMesh& mesh, const std::vector<Tensor3>& Q);

/// The unit-determinant shape (K⁻¹/det(K⁻¹)^{1/3})^w in which the P1
/// stiffness of K looks like the Laplacian's, its size ratio capped at
/// `max_anisotropy`. \throws InputError when K is not SPD.
Tensor3 diffusion_shape3(const std::array<double, 6>& K, double weight, double max_anisotropy);

/// Intersects the diffusion shape, scaled to each vertex's density
/// (det^{1/2}), into the metric wherever K is anisotropic; returns their count.
int intersect_diffusion_alignment3(const VolumeMesh& mesh, Metric3& metric, const Problem& problem,
                                   double weight, double max_anisotropy);

/// The anisotropy of a tetrahedron: σ_max/σ_min of the affine map from the
/// regular tetrahedron onto it (the size ratio of the metric in which it is
/// regular; 1 for a regular one).
double tet_anisotropy(const Point3& a, const Point3& b, const Point3& c, const Point3& d);
/// The largest over the mesh.
double max_tet_anisotropy(const VolumeMesh& mesh);
/// The largest and the 99th percentile over the mesh (one pass).
struct TetAnisotropy {
  double max = 1, p99 = 1;
};
TetAnisotropy tet_anisotropy_stats(const VolumeMesh& mesh);

/// The largest eigenvalue ratio of K at the mesh's vertices (1: isotropic).
double diffusion_anisotropy3(const Problem& problem, const VolumeMesh& mesh);

}  // namespace coadapt
