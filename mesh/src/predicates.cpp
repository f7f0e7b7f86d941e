// Exact geometric predicates. CGAL's filtered kernel evaluates them in interval
// arithmetic first and falls back to exact arithmetic only when the sign is
// uncertain, so they cost little more than the floating-point formulas.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using KPoint = Kernel::Point_2;
inline KPoint to_cgal(const Point2& p) { return KPoint(p[0], p[1]); }
inline Kernel::Point_3 to_cgal(const Point3& p) { return Kernel::Point_3(p[0], p[1], p[2]); }
}  // namespace

int orient2d(const Point2& a, const Point2& b, const Point2& c) {
  return static_cast<int>(CGAL::orientation(to_cgal(a), to_cgal(b), to_cgal(c)));
}

int incircle(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  // CGAL::side_of_oriented_circle: ON_POSITIVE_SIDE = inside for a CCW triangle.
  return static_cast<int>(
      CGAL::side_of_oriented_circle(to_cgal(a), to_cgal(b), to_cgal(c), to_cgal(d)));
}

int orient3d(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  // CGAL::orientation(p, q, r, s) is POSITIVE when det(q−p, r−p, s−p) > 0.
  return static_cast<int>(CGAL::orientation(to_cgal(a), to_cgal(b), to_cgal(c), to_cgal(d)));
}

bool collinear3d(const Point3& a, const Point3& b, const Point3& c) {
  return CGAL::collinear(to_cgal(a), to_cgal(b), to_cgal(c));
}

}  // namespace coadapt
