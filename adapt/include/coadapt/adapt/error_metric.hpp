#pragma once
/// \file error_metric.hpp
/// The metric from a discrete solution (continuous-mesh framework): the
/// recovered error model, its Lp-optimal normalisation to a vertex count,
/// bounds, anisotropy cap, gradation, and the diffusion-alignment metric that
/// co-adaptation intersects into it.

#include <string>
#include <vector>

#include "coadapt/adapt/recovery.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/solver/problem.hpp"

namespace coadapt {

enum class ErrorNorm { L2, H1, Linf };
/// "L2" | "H1" | "Linf". \throws InputError otherwise.
ErrorNorm parse_error_norm(const std::string& name);

/// The local error model of a degree-p solution at each vertex: a tensor Q
/// with the error along a unit direction d scaling as (dᵀQd)^{(p+1)/2} h^{p+1}.
/// P1: Q = |H| (eigenvalues in absolute value) of the recovered Hessian. P2:
/// Q(d) ≥ |∂³u/∂d³|^{2/3} for all directions d, the tightest such ellipse
/// through the direction of largest third derivative. Eigenvalues are
/// floored at 1e-10 × the largest one of the field (no zero tensors).
/// `collective`: the P1 Hessian's fits split over the ranks (`recover_hessian`).
std::vector<Tensor2> error_model(const MeshTopology& topo, const NodalField& u,
                                 HessianRecovery method, bool collective = false);

/// The P2 error model tensor of one cubic form (see `error_model`).
Tensor2 metric_from_cubic(const CubicForm& t);

/// Lq-optimal shape of the metric M = det(Q)^{−α} Q, the minimiser of the
/// Lq norm of the model error |D| h^r at a fixed complexity (2D): the vertex
/// density goes like |D|^{2q/(rq+2)}, so α = ((r − p − 1) q + 2) / (2(rq + 2))
/// with r = p + 1 for L² (q = 2: α = 1/(2p + 4), Loseille–Alauzet's
/// det^{−1/6} for P1) and r = p for H¹ (α = 0: the gradient error is graded
/// like Q itself), α = 0 for L∞. (Until this version H¹ used
/// α = 1/(2p + 2), which under-refines where |D| is large: on wavefront-mild
/// at 15.9k vertices its H¹ error was 0.0608 against 0.0520 with α = 0.)
/// The scale is arbitrary: `normalise_to_vertices` fixes it.
Metric lp_shape(const std::vector<Tensor2>& Q, int degree, ErrorNorm norm);

/// Scales the metric so that a unit mesh has `n_vertices` vertices
/// (2C/√3 + L_∂/2: `expected_vertices_with_boundary`),
/// applying the bounds (sizes in [h_min, h_max], anisotropy ≤ max_anisotropy)
/// after each scaling, a few fixed-point steps. Returns the final scale factor.
double normalise_to_vertices(const Mesh& mesh, Metric& metric, double n_vertices, double h_min,
                             double h_max, double max_anisotropy);

/// The continuous model's error of a metric M on the error model Q, at
/// M's complexity C = ∫√det M: the element of M at x has the model error
/// e = tr(M^{−1/2} Q M^{−1/2})^{(p+1)/2} (the error of u along each of its
/// unit-length axes, summed), the gradient error e √λ_max(M); the norm is
/// the L² norm of that over the mesh's triangles (P1 quadrature of the vertex
/// values). Returned scaled to a common complexity, E C^{r/2} (r = p + 1 for
/// L², p for H¹): what the error would be at one vertex count, so that two
/// metrics of different shapes compare at equal cost.
double model_error_at_equal_complexity(const Mesh& mesh, const std::vector<Tensor2>& Q,
                                       const Metric& metric, int degree, ErrorNorm norm);

/// The price of an element-shape decision (an anisotropy cap, an alignment
/// weight): the predicted error with it over the error without, at equal
/// vertex count, and the predicted solve time with it over the solve time
/// without. With the error's rate r in the vertex count (e ∝ N^{−r/d} in
/// dimension d), equal error costs error_ratio^{d/r} times the vertices, and the total
/// time (mesh, assembly, solve, all about linear in N) scales by that and
/// by 1 − s + s·solve_ratio + the work the step adds, s the solve's share
/// of the total.
struct ShapePrice {
  double error_ratio = 1;  ///< predicted error with / without, at equal N
  double solve_ratio = 1;  ///< predicted solve time with / without
  double solve_share = 0;  ///< the solve's share of a cycle's work, in [0, 1]
  int rate_order = 1;      ///< r: the error goes like N^{−r/d}
  int dimension = 2;       ///< d
  /// Work the step adds (a longer remesh), as a share of a cycle's work.
  double added_work_share = 0;
  /// The total time to reach the same error, with / without.
  double equal_error_time_ratio() const;
  /// Taken only when it lowers the total time at equal error.
  bool pays() const { return equal_error_time_ratio() < 1; }
};

/// The shape the P1 stiffness matrix wants: elements that are equilateral in
/// the K⁻¹ metric make it an M-matrix (K-Delaunay / non-obtuse in K⁻¹).
/// Returns the unit-determinant tensor (K⁻¹/√det K⁻¹)^w, its anisotropy ratio
/// capped at `max_anisotropy`; w ∈ [0, 1] weights the alignment (0: isotropic).
Tensor2 diffusion_shape(const std::array<double, 3>& K, double weight, double max_anisotropy);

/// Aligns the metric with K at every vertex where K is anisotropic, and
/// returns their count: intersects the diffusion shape scaled to the same
/// density (√det), elements at least as fine as both, partly aligned with K.
/// Aligned elements make the operator look isotropic to AMG and pollute the
/// L² error less (docs/policy.md, rule 1). (The maximum principle needs the
/// K⁻¹-Delaunay connectivity instead: `delaunay_reconnect` in the K⁻¹ metric.)
int intersect_diffusion_alignment(const Mesh& mesh, Metric& metric, const Problem& problem,
                                  double weight, double max_anisotropy);

}  // namespace coadapt
