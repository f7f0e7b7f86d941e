#pragma once
/// \file metric.hpp
/// Riemannian metrics: one symmetric positive-definite 2×2 tensor per vertex.
/// The isotropic case M = h⁻² I is a metric like any other.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// A symmetric 2×2 tensor [[m11, m12], [m12, m22]].
struct Tensor2 {
  double m11 = 1, m12 = 0, m22 = 1;
  double det() const { return m11 * m22 - m12 * m12; }
  double trace() const { return m11 + m22; }
  /// eᵀ M e.
  double quad(double ex, double ey) const {
    return m11 * ex * ex + 2 * m12 * ex * ey + m22 * ey * ey;
  }
  bool operator==(const Tensor2& o) const { return m11 == o.m11 && m12 == o.m12 && m22 == o.m22; }
};

inline Tensor2 operator*(double a, const Tensor2& t) { return {a * t.m11, a * t.m12, a * t.m22}; }
inline Tensor2 operator+(const Tensor2& a, const Tensor2& b) {
  return {a.m11 + b.m11, a.m12 + b.m12, a.m22 + b.m22};
}

/// Eigen-decomposition M = λ₁ v₁v₁ᵀ + λ₂ v₂v₂ᵀ with λ₁ ≥ λ₂, v₁ = (cos θ, sin θ).
struct EigenDecomposition {
  double lambda1 = 1, lambda2 = 1;
  double theta = 0;  ///< angle of v₁ in (−π/2, π/2]
};

/// Closed-form eigen-decomposition of a symmetric 2×2 tensor.
EigenDecomposition eigen(const Tensor2& m);
/// R(θ) diag(λ₁, λ₂) R(θ)ᵀ.
Tensor2 from_eigen(double lambda1, double lambda2, double theta);
/// The metric with size h₁ along direction θ and h₂ across it:
/// R(θ) diag(h₁⁻², h₂⁻²) R(θ)ᵀ. \pre h₁, h₂ > 0.
Tensor2 from_sizes(double h1, double h2, double theta);
/// Isotropic metric h⁻² I.
inline Tensor2 isotropic(double h) { return {1 / (h * h), 0, 1 / (h * h)}; }

/// True when all entries are finite and the tensor is positive definite.
bool is_spd(const Tensor2& m);

/// Matrix logarithm and exponential of a symmetric tensor (log needs SPD).
Tensor2 log_tensor(const Tensor2& m);
Tensor2 exp_tensor(const Tensor2& m);
/// M^{1/2} (SPD square root).
Tensor2 sqrt_tensor(const Tensor2& m);
/// M⁻¹.
Tensor2 inverse(const Tensor2& m);

/// Log-Euclidean interpolation exp(Σ wᵢ log Mᵢ): SPD whenever the inputs are.
/// \pre weights.size() == tensors.size(), weights ≥ 0 summing to 1.
Tensor2 interpolate(const std::vector<double>& weights, const std::vector<Tensor2>& tensors);
/// Log-Euclidean interpolation between two tensors: t = 0 gives a, t = 1 gives b.
Tensor2 interpolate(const Tensor2& a, const Tensor2& b, double t);

/// Intersection by simultaneous reduction: the largest metric whose unit ball
/// lies inside both unit balls (it prescribes the smaller size in every direction).
Tensor2 intersect(const Tensor2& a, const Tensor2& b);

/// Clips the principal sizes of `m` to [h_min, h_max] and the anisotropy ratio
/// h_large / h_small to at most `max_anisotropy` (by shrinking the large size,
/// so that the fine resolution is kept).
Tensor2 bound(const Tensor2& m, double h_min, double h_max, double max_anisotropy);

/// Metric length of the edge p→q with the endpoint tensors mp, mq (docs/benchmarks.md):
/// the logarithmic mean of lp = √(eᵀ mp e) and lq = √(eᵀ mq e).
double edge_length(const Point2& p, const Point2& q, const Tensor2& mp, const Tensor2& mq);

/// Element quality in the metric (docs/benchmarks.md): with M̄ the mean of the
/// three vertex tensors, q = 4√3 |K| √det M̄ / Σ eᵀ M̄ e ∈ (0, 1]; ≤ 0 for an
/// inverted or degenerate triangle.
double metric_quality(const Point2& a, const Point2& b, const Point2& c, const Tensor2& ma,
                      const Tensor2& mb, const Tensor2& mc);

/// A metric field given by one tensor per mesh vertex.
struct Metric {
  std::vector<Tensor2> tensors;  ///< #V tensors

  int n_vertices() const { return static_cast<int>(tensors.size()); }

  /// Throws `InputError` naming the first vertex whose tensor is not SPD,
  /// NaN or infinite, with the value; `what` names the source in the message.
  void validate(const std::string& what = "metric") const;
};

/// The vertex metric of a size field: size h per vertex (medit scalar .sol).
Metric metric_from_sizes(const std::vector<double>& h);

/// Bounds every tensor (see `bound`).
void bound(Metric& metric, double h_min, double h_max, double max_anisotropy);

/// C(M) = ∫_Ω √det M dx with √det M interpolated linearly on each triangle
/// (exact for a constant metric: area · √det M).
double complexity(const Mesh& mesh, const Metric& metric);

/// Expected vertex count of a unit mesh of the metric: 2C/√3 (docs/benchmarks.md).
inline double expected_vertices(double complexity) { return 2.0 * complexity / 1.7320508075688772; }

/// Metric length of the domain boundary: Σ ℓ_M over the edges of one
/// triangle (interface edges do not count).
double boundary_length(const Mesh& mesh, const Metric& metric);

/// Expected vertex count of a unit mesh of the metric with its boundary:
/// 2C/√3 + L_∂/2. (Euler: N = T/2 + B/2 + 1 for T triangles and B boundary
/// vertices; T ≈ 4C/√3 unit triangles, B ≈ L_∂ unit boundary edges.) The
/// boundary term is what makes small meshes overshoot 2C/√3: ≈ 8 % at 500
/// isotropic vertices in the unit square.
double expected_vertices_with_boundary(const Mesh& mesh, const Metric& metric);

/// Scale factor α such that the metric α M has `n_vertices` = 2 C(αM)/√3:
/// α = √3 N / (2 C) in 2D. \pre complexity > 0, n_vertices > 0.
double scale_for_vertices(double complexity, double n_vertices);

/// Anisotropic gradation in metric space (Alauzet): along every edge p–q the
/// tensor of p, grown by (1 + ℓ_{M_p}(pq) ln β)⁻², is intersected into q and
/// vice versa, repeated to a fixed point (at most `max_sweeps`). Afterwards the
/// size ratio along every edge is at most β per unit metric length, up to
/// the tolerance of the fixed point. Directions are kept. Returns the sweeps used.
/// \pre beta > 1.
int gradate(const Mesh& mesh, Metric& metric, double beta, int max_sweeps = 50);

/// A metric defined everywhere in the domain, for remeshing.
class MetricField {
 public:
  virtual ~MetricField() = default;
  /// The tensor at p. `hint` is a cache (a background triangle) the field may
  /// use and update; start it at -1.
  virtual Tensor2 at(const Point2& p, int& hint) const = 0;
};

/// A metric given by a function of the position (e.g. `--metric-expr`).
/// Every value is checked: a non-SPD or non-finite tensor throws `InputError`
/// naming the point and the value.
class AnalyticMetric : public MetricField {
 public:
  explicit AnalyticMetric(std::function<Tensor2(const Point2&)> f, double scale = 1.0)
      : f_(std::move(f)), scale_(scale) {}
  Tensor2 at(const Point2& p, int& hint) const override;
  /// A copy with all tensors multiplied by `factor`.
  AnalyticMetric scaled(double factor) const { return AnalyticMetric(f_, scale_ * factor); }

 private:
  std::function<Tensor2(const Point2&)> f_;
  double scale_;
};

/// A metric given at the vertices of a background mesh, interpolated
/// log-Euclidean-linearly inside its triangles (points are located by walking
/// from the hint). Points outside the background mesh (round-off at a
/// boundary) take the value at the nearest point of the last triangle visited.
class BackgroundMetric : public MetricField {
 public:
  /// \pre metric.n_vertices() == mesh.n_vertices(); both are copied; the metric
  /// is validated.
  BackgroundMetric(const Mesh& mesh, const Metric& metric);
  Tensor2 at(const Point2& p, int& hint) const override;
  const Mesh& mesh() const { return locator_.mesh(); }
  const Metric& metric() const { return metric_; }

 private:
  PointLocator locator_;
  Metric metric_;
  std::vector<Tensor2> log_;  ///< log of each vertex tensor
};

/// Samples a field at the vertices of a mesh.
Metric sample(const MetricField& field, const Mesh& mesh);

}  // namespace coadapt
