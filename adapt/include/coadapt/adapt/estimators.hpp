#pragma once
/// \file estimators.hpp
/// A posteriori error estimators for P1/P2 solutions: the ZZ recovery-based
/// estimator and the residual estimator with anisotropic scaling (Kunert).

#include <array>
#include <utility>
#include <vector>

#include "coadapt/adapt/recovery.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

/// A point of a triangle quadrature rule: barycentric coordinates and a
/// weight (the weights sum to 1; multiply by the area).
struct TriangleQuadraturePoint {
  std::array<double, 3> b;
  double w;
};
/// Dunavant's 7-point rule, exact to degree 5 (the estimators' rule).
const std::array<TriangleQuadraturePoint, 7>& triangle_quadrature_degree5();

/// η² per triangle and η = √Σ η_K².
struct ErrorEstimate {
  std::vector<double> cell_squared;
  double total = 0;
};

/// ZZ: η_K² = ∫_K |G(u_h) − ∇u_h|², G the recovered gradient (same degree as
/// u_h). Estimates |u − u_h|_{H¹}; its effectivity is η / |u − u_h|_{H¹}.
/// With `problem`, the energy-norm version η_K² = ∫_K (G − ∇u_h)ᵀ K (G − ∇u_h).
ErrorEstimate zz_estimate(const MeshTopology& topo, const NodalField& u, GradientRecovery method,
                          const Problem* problem = nullptr);
/// Both at once (the plain one first), from one recovery: the loop needs both.
/// `collective`: each rank of MPI_COMM_WORLD recovers and integrates its own
/// block of vertices and triangles, and every rank gets the whole estimate,
/// bitwise what one rank computes alone.
std::pair<ErrorEstimate, ErrorEstimate> zz_estimates(const MeshTopology& topo, const NodalField& u,
                                                     GradientRecovery method,
                                                     const Problem& problem,
                                                     bool collective = false);

/// Residual estimator with Kunert's anisotropic scaling:
/// η_K² = h_min,K² ‖f + ∇·(K∇u_h) − c u_h‖²_K
///       + Σ_{e⊂∂K} w_e (h_min,K² / h_{e,K}) ‖[K∇u_h·n]‖²_e,
/// h_min,K the smallest height of K, h_{e,K} = 2|K|/|e| its height onto e,
/// w_e = ½ on interior edges, 1 on Neumann edges, 0 on Dirichlet edges. On
/// shape-regular meshes it reduces to the classical h_K‖R‖ + h_e^{1/2}‖J‖.
/// (K is taken as smooth inside a triangle: its derivatives are not in the
/// element residual.)
/// `collective`: as in `zz_estimates`, over triangles and edges.
ErrorEstimate residual_estimate(const MeshTopology& topo, const NodalField& u,
                                const Problem& problem, bool collective = false);

/// The L² version of the residual estimator (Kunert): η_L²,K = h_min,K η_K.
/// Unlike the interpolation model and ZZ, it sees the pollution of strongly
/// anisotropic diffusion on meshes not aligned with K (measured on
/// smooth-aniso: it ranks aligned and error-only meshes as the true L² error
/// does, ZZ and the interpolation model rank them the other way).
ErrorEstimate residual_estimate_L2(const Mesh& mesh, const ErrorEstimate& residual);

/// Interpolation-error model estimate of the L² error from the recovered
/// error model Q of `error_model` (P1: |H|): η_K = |K|^{1/2} Σ_{e⊂K}
/// (eᵀQ̄_K e)^{(p+1)/2} / c_p, with Q̄_K the mean vertex tensor and c_1 = 24
/// (the mean of λᵢλⱼ over K is 1/12, the quadratic's interpolation error is
/// ½ Σ λᵢλⱼ eᵀHe), c_2 = 72. An estimate of the rate-relevant part of the L²
/// error (its constant is a model's), used by the policy's error guard.
ErrorEstimate interpolation_estimate(const Mesh& mesh, const std::vector<Tensor2>& Q, int degree);

}  // namespace coadapt
