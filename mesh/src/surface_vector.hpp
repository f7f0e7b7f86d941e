#pragma once
// Small vector algebra on Point3 for the surface mesher.
#include <cmath>

#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt::surface_vector {

inline Point3 add(const Point3& a, const Point3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Point3 sub(const Point3& a, const Point3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Point3 scale(const Point3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Point3& a, const Point3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Point3& a) { return std::sqrt(dot(a, a)); }
inline Point3 unit(const Point3& a) {
  const double n = norm(a);
  return n > 0 ? scale(a, 1 / n) : Point3{0, 0, 1};
}
/// A vector orthogonal to a (not normalised).
inline Point3 perpendicular(const Point3& a) {
  return std::abs(a[0]) < 0.6 ? cross(a, Point3{1, 0, 0}) : cross(a, Point3{0, 1, 0});
}

}  // namespace coadapt::surface_vector
