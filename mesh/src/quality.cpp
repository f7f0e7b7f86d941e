#include "coadapt/mesh/quality.hpp"

#include <algorithm>
#include <cmath>

namespace coadapt {

namespace {
double sq(const Point2& a, const Point2& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  return dx * dx + dy * dy;
}
}  // namespace

double triangle_quality(const Point2& a, const Point2& b, const Point2& c) {
  const double s = sq(a, b) + sq(b, c) + sq(c, a);
  return s > 0 ? 4.0 * std::sqrt(3.0) * signed_area(a, b, c) / s : 0.0;
}

double triangle_anisotropy(const Point2& a, const Point2& b, const Point2& c) {
  // F maps the reference equilateral triangle (0,0), (1,0), (1/2, √3/2) onto (a, b, c).
  const double e1x = b[0] - a[0], e1y = b[1] - a[1];
  const double e2x = c[0] - a[0], e2y = c[1] - a[1];
  const double s3 = std::sqrt(3.0);
  // F = [e1, e2] R⁻¹ with R = [[1, 1/2], [0, √3/2]].
  const double f11 = e1x, f21 = e1y;
  const double f12 = (e2x - 0.5 * e1x) * 2.0 / s3, f22 = (e2y - 0.5 * e1y) * 2.0 / s3;
  // Singular values of a 2x2 matrix from the invariants of FᵀF.
  const double t = f11 * f11 + f12 * f12 + f21 * f21 + f22 * f22;
  const double det = std::abs(f11 * f22 - f12 * f21);
  const double disc = std::sqrt(std::max(0.0, t * t - 4.0 * det * det));
  const double s1 = std::sqrt(0.5 * (t + disc)), s2 = std::sqrt(std::max(0.0, 0.5 * (t - disc)));
  return s2 > 0 ? s1 / s2 : INFINITY;
}

double triangle_max_angle_deg(const Point2& a, const Point2& b, const Point2& c) {
  const double la = sq(b, c), lb = sq(c, a), lc = sq(a, b);
  // The largest angle is opposite the longest edge (law of cosines).
  double l0 = la, l1 = lb, l2 = lc;
  if (l1 > l0) std::swap(l0, l1);
  if (l2 > l0) std::swap(l0, l2);
  const double cosv = (l1 + l2 - l0) / (2.0 * std::sqrt(l1 * l2));
  return std::acos(std::clamp(cosv, -1.0, 1.0)) * 180.0 / M_PI;
}

std::vector<double> triangle_qualities(const Mesh& mesh) {
  std::vector<double> q(mesh.triangles.size());
  for (std::size_t t = 0; t < q.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    q[t] = triangle_quality(mesh.points[tri[0]], mesh.points[tri[1]], mesh.points[tri[2]]);
  }
  return q;
}

QualityStats euclidean_quality(const Mesh& mesh) {
  QualityStats s;
  if (mesh.triangles.empty()) return s;
  s.quality_min = INFINITY;
  double sum = 0;
  for (const auto& tri : mesh.triangles) {
    const auto &a = mesh.points[tri[0]], &b = mesh.points[tri[1]], &c = mesh.points[tri[2]];
    const double q = triangle_quality(a, b, c);
    s.quality_min = std::min(s.quality_min, q);
    sum += q;
    s.max_angle_deg = std::max(s.max_angle_deg, triangle_max_angle_deg(a, b, c));
    s.anisotropy_max = std::max(s.anisotropy_max, triangle_anisotropy(a, b, c));
  }
  s.quality_mean = sum / static_cast<double>(mesh.triangles.size());
  return s;
}

}  // namespace coadapt
