#pragma once
/// \file metric3.hpp
/// Riemannian metrics in 3D: one symmetric positive-definite 3×3 tensor per
/// vertex of a tetrahedral mesh, with the algebra of metric.hpp's 2D
/// metrics (eigen-decomposition, log-Euclidean interpolation, intersection,
/// bounds, gradation, complexity).

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

/// A symmetric 3×3 tensor, its entries in MMG's memory order
/// (m11, m12, m13, m22, m23, m33).
struct Tensor3 {
  double m11 = 1, m12 = 0, m13 = 0, m22 = 1, m23 = 0, m33 = 1;
  double det() const {
    return m11 * (m22 * m33 - m23 * m23) - m12 * (m12 * m33 - m23 * m13) +
           m13 * (m12 * m23 - m22 * m13);
  }
  double trace() const { return m11 + m22 + m33; }
  /// eᵀ M e.
  double quad(const Point3& e) const {
    return m11 * e[0] * e[0] + m22 * e[1] * e[1] + m33 * e[2] * e[2] +
           2 * (m12 * e[0] * e[1] + m13 * e[0] * e[2] + m23 * e[1] * e[2]);
  }
  bool operator==(const Tensor3& o) const {
    return m11 == o.m11 && m12 == o.m12 && m13 == o.m13 && m22 == o.m22 && m23 == o.m23 &&
           m33 == o.m33;
  }
};

inline Tensor3 operator*(double a, const Tensor3& t) {
  return {a * t.m11, a * t.m12, a * t.m13, a * t.m22, a * t.m23, a * t.m33};
}
inline Tensor3 operator+(const Tensor3& a, const Tensor3& b) {
  return {a.m11 + b.m11, a.m12 + b.m12, a.m13 + b.m13, a.m22 + b.m22, a.m23 + b.m23, a.m33 + b.m33};
}

/// M = Σ λᵢ vᵢ vᵢᵀ with λ₁ ≥ λ₂ ≥ λ₃ and orthonormal vᵢ.
struct EigenDecomposition3 {
  std::array<double, 3> lambda{1, 1, 1};
  std::array<Point3, 3> vectors{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
};

/// Eigen-decomposition (Eigen's self-adjoint QR iteration: accurate for
/// eigenvalue ratios of 10¹², where the closed form loses the small ones).
EigenDecomposition3 eigen3(const Tensor3& m);
/// Σ λᵢ vᵢ vᵢᵀ.
Tensor3 from_eigen3(const std::array<double, 3>& lambda, const std::array<Point3, 3>& vectors);
/// Sizes hᵢ along the orthonormal directions vᵢ: Σ hᵢ⁻² vᵢ vᵢᵀ. \pre hᵢ > 0.
Tensor3 from_sizes3(const std::array<double, 3>& h, const std::array<Point3, 3>& vectors);
/// h⁻² I.
inline Tensor3 isotropic3(double h) {
  const double l = 1 / (h * h);
  return {l, 0, 0, l, 0, l};
}
/// Finite entries and positive definite (Sylvester's criterion on the
/// eigenvalues, so that a tensor of anisotropy 10⁶ still passes).
bool is_spd(const Tensor3& m);
/// Matrix functions of a symmetric tensor (log needs SPD).
Tensor3 log_tensor(const Tensor3& m);
Tensor3 exp_tensor(const Tensor3& m);
Tensor3 sqrt_tensor(const Tensor3& m);
Tensor3 inverse(const Tensor3& m);
/// Log-Euclidean interpolation exp(Σ wᵢ log Mᵢ). \pre equal sizes, weights ≥ 0 summing to 1.
Tensor3 interpolate(const std::vector<double>& weights, const std::vector<Tensor3>& tensors);
/// exp((1 − t) log a + t log b).
Tensor3 interpolate(const Tensor3& a, const Tensor3& b, double t);
/// Simultaneous reduction: the largest metric whose unit ball lies inside
/// both (the smaller size in every direction).
Tensor3 intersect(const Tensor3& a, const Tensor3& b);
/// Principal sizes clipped to [h_min, h_max], and each at most
/// `max_anisotropy` × the smallest (the large sizes shrink: the fine
/// resolution is kept).
Tensor3 bound(const Tensor3& m, double h_min, double h_max, double max_anisotropy);
/// Metric length of p→q: the logarithmic mean of √(eᵀ M_p e) and √(eᵀ M_q e).
double edge_length(const Point3& p, const Point3& q, const Tensor3& mp, const Tensor3& mq);
/// Mean ratio in the mean metric M̄ of the four vertex tensors:
/// 12 (3 |T|_M̄)^{2/3} / Σ ℓ²_M̄ over the six edges, with |T|_M̄ = |T| √det M̄;
/// 1 for the regular tetrahedron of M̄, ≤ 0 for an inverted or flat one.
double metric_quality(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                      const Tensor3& ma, const Tensor3& mb, const Tensor3& mc, const Tensor3& md);

/// A 3D metric field: one tensor per mesh vertex.
struct Metric3 {
  std::vector<Tensor3> tensors;
  int n_vertices() const { return static_cast<int>(tensors.size()); }
  /// Throws `InputError` naming the first vertex whose tensor is not SPD or
  /// finite, with its value; `what` names the source.
  void validate(const std::string& what = "metric") const;
};

/// C(M) = ∫_Ω √det M dx, √det M linear on each tetrahedron (exact for a
/// constant metric: volume · √det M).
double complexity(const VolumeMesh& mesh, const Metric3& metric);
/// Tetrahedra of a unit mesh of the metric: C over the regular unit
/// tetrahedron's volume √2/12.
inline double expected_tetrahedra(double complexity) {
  return 12 * complexity / 1.4142135623730951;
}
/// Vertices of the remesher's unit mesh of a metric of complexity C:
/// expected_tetrahedra(C) / 4.6. Its meshes have 5.5 tetrahedra per vertex
/// (282k on 51k for the planar shock, 209k on 38k on Fichera's corner) but
/// 1.2× the tetrahedra of 12 C/√2, whose regular unit tetrahedra are bigger
/// than real ones: 5.5 / 1.2.
inline double expected_vertices3(double complexity) {
  return expected_tetrahedra(complexity) / 4.6;
}
/// Scale factor α with C(α M) = target: C scales as α^{3/2} in 3D.
/// \pre complexity > 0, target > 0.
double scale_for_complexity3(double complexity, double target);
/// Alauzet's gradation in metric space, as `gradate` in 2D: along every
/// edge, each end's tensor grown by (1 + ℓ ln β)⁻² is intersected into the
/// other, swept to a fixed point (at most `max_sweeps`). Returns the sweeps.
/// \pre beta > 1.
int gradate(const VolumeMesh& mesh, Metric3& metric, double beta, int max_sweeps = 50);

/// Point location in a tetrahedral mesh: a walk across the face of the most
/// negative barycentric coordinate, started from a bucket grid of the
/// tetrahedra's centroids. A point outside the mesh (round-off at the
/// boundary) gets the last tetrahedron of the walk and its barycentric
/// coordinates clamped to [0, 1] and renormalised. Not thread-safe.
class TetLocator {
 public:
  /// `mesh` is copied. \pre it has tetrahedra.
  explicit TetLocator(const VolumeMesh& mesh);
  ~TetLocator();
  TetLocator(TetLocator&&) noexcept;
  struct Location {
    int tetrahedron = -1;
    std::array<double, 4> weights{};  ///< of the tetrahedron's vertices, ≥ 0, summing to 1
  };
  Location locate(const Point3& p) const;
  const VolumeMesh& mesh() const;
  /// The P1 interpolant of vertex values at p.
  double interpolate(const std::vector<double>& values, const Point3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A metric given at the vertices of a background tetrahedral mesh,
/// interpolated log-Euclidean-linearly inside its tetrahedra. Points are
/// located by walking from a tetrahedron near them (a bucket grid of the
/// tetrahedra's centroids); a point outside the mesh (round-off at the
/// boundary) takes the value at its clamped barycentric coordinates in the
/// last tetrahedron of the walk. Evaluation is not thread-safe.
class BackgroundMetric3 {
 public:
  /// \pre metric.n_vertices() == mesh.n_vertices(); both are copied; the
  /// metric is validated (naming `what`).
  BackgroundMetric3(const VolumeMesh& mesh, const Metric3& metric,
                    const std::string& what = "metric");
  ~BackgroundMetric3();
  BackgroundMetric3(BackgroundMetric3&&) noexcept;
  Tensor3 operator()(const Point3& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadapt
