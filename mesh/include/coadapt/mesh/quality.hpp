#pragma once
/// \file quality.hpp
/// Euclidean element measures (docs/benchmarks.md): quality, angles, anisotropy.

#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// q(K) = 4√3 |K| / Σ_e |e|² ∈ (0, 1], 1 for an equilateral triangle; ≤ 0
/// for a degenerate or inverted one.
double triangle_quality(const Point2& a, const Point2& b, const Point2& c);

/// Ratio σ₁/σ₂ ≥ 1 of the singular values of the affine map from the
/// equilateral reference triangle onto (a, b, c): 1 for an equilateral triangle.
double triangle_anisotropy(const Point2& a, const Point2& b, const Point2& c);

/// Largest interior angle in degrees.
double triangle_max_angle_deg(const Point2& a, const Point2& b, const Point2& c);

/// Summary over a mesh.
struct QualityStats {
  double quality_min = 0, quality_mean = 0;
  double max_angle_deg = 0;   ///< largest angle of any triangle
  double anisotropy_max = 0;  ///< largest `triangle_anisotropy`
};

/// Per-triangle Euclidean quality (#T values).
std::vector<double> triangle_qualities(const Mesh& mesh);
QualityStats euclidean_quality(const Mesh& mesh);

}  // namespace coadapt
