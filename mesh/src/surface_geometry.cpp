// The geometries of the surface mesher: implicit surfaces (Newton projection
// along ∇f, curvature from the Hessian), the built-in shapes, and
// triangulated surfaces taken as the geometry (closest point by CGAL's AABB
// tree, curvature by quadric fits, ridges and boundary kept as features).
#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <tuple>

#include "bucket_sort.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"
#include "coadapt/mesh/surfmesh.hpp"
#include "surface_vector.hpp"

namespace coadapt {

using namespace surface_vector;

double SurfaceGeometry::distance(const Point3& p) const { return norm(sub(p, project(p))); }

namespace {

double box_diagonal(const std::array<double, 6>& b) {
  return std::hypot(b[1] - b[0], b[3] - b[2], b[5] - b[4]);
}

/// The shape operator's principal pairs from ∇f and the Hessian of f.
SurfaceGeometry::Curvature curvature_from(const Point3& g, const Eigen::Matrix3d& h) {
  const double gn = norm(g);
  const Eigen::Vector3d n(g[0] / gn, g[1] / gn, g[2] / gn);
  const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - n * n.transpose();
  const Eigen::Matrix3d s = p * h * p / gn;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (s + s.transpose()));
  // The normal is an eigenvector of P H P with eigenvalue 0: the two
  // eigenvectors most orthogonal to n are the principal directions.
  std::array<int, 3> idx{0, 1, 2};
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return std::abs(es.eigenvectors().col(a).dot(n)) < std::abs(es.eigenvectors().col(b).dot(n));
  });
  SurfaceGeometry::Curvature c;
  for (int i = 0; i < 2; ++i) c.k[i] = es.eigenvalues()[idx[i]];
  // Re-orthonormalised in the tangent plane: a zero principal curvature
  // shares the normal's eigenvalue, and its eigenvector may mix with n.
  const Point3 nn{n[0], n[1], n[2]};
  const auto v = es.eigenvectors().col(idx[0]);
  Point3 d1{v[0], v[1], v[2]};
  d1 = sub(d1, scale(nn, dot(d1, nn)));
  d1 = norm(d1) > 1e-6 ? unit(d1) : unit(perpendicular(nn));
  c.directions = {d1, cross(nn, d1)};
  return c;
}

/// Marching tetrahedra on a grid of the box (six Kuhn tetrahedra per cell,
/// consistent across cells, so the result is closed wherever the zero set
/// stays inside the box), the vertices then projected onto the surface.
FeaturedSurface marching_tetrahedra(const std::function<double(const Point3&)>& f,
                                    const std::array<double, 6>& box, double h,
                                    const std::string& what,
                                    const std::function<Point3(const Point3&)>& project) {
  std::array<int, 3> n{};
  double cells = 1;
  for (int d = 0; d < 3; ++d) {
    // At least 12 cells across every side: thin shapes keep their topology.
    n[d] = std::max(12, static_cast<int>(std::ceil((box[2 * d + 1] - box[2 * d]) / h)));
    cells *= n[d];
  }
  // A size far finer than the box would need billions of cells: coarsen the
  // grid (the remesher refines afterwards).
  if (cells > 4e6) {
    const double s = std::cbrt(cells / 4e6);
    for (int d = 0; d < 3; ++d) n[d] = std::max(4, static_cast<int>(n[d] / s));
  }
  const auto id = [&](int i, int j, int k) {
    return (static_cast<long>(k) * (n[1] + 1) + j) * (n[0] + 1) + i;
  };
  const auto point = [&](long v) {
    const long i = v % (n[0] + 1), j = (v / (n[0] + 1)) % (n[1] + 1),
               k = v / ((n[0] + 1) * (n[1] + 1));
    return Point3{box[0] + (box[1] - box[0]) * i / n[0], box[2] + (box[3] - box[2]) * j / n[1],
                  box[4] + (box[5] - box[4]) * k / n[2]};
  };
  std::vector<double> value(static_cast<std::size_t>(id(n[0], n[1], n[2]) + 1));
  for (long v = 0; v < static_cast<long>(value.size()); ++v) value[v] = f(point(v));
  FeaturedSurface out;
  std::map<std::pair<long, long>, int> on_edge;
  const auto crossing = [&](long a, long b) {
    if (a > b) std::swap(a, b);
    const auto [it, inserted] = on_edge.emplace(std::make_pair(a, b), 0);
    if (inserted) {
      // Clamped away from the grid vertices so that no two crossings coincide.
      const double t = std::clamp(value[a] / (value[a] - value[b]), 0.05, 0.95);
      const Point3 pa = point(a), pb = point(b);
      it->second = static_cast<int>(out.surface.points.size());
      out.surface.points.push_back(add(pa, scale(sub(pb, pa), t)));
    }
    return it->second;
  };
  const auto emit = [&](int a, int b, int c, const Point3& outward) {
    const auto& p = out.surface.points;
    if (dot(cross(sub(p[b], p[a]), sub(p[c], p[a])), outward) < 0) std::swap(b, c);
    out.surface.triangles.push_back({a, b, c});
    out.surface.refs.push_back(1);
  };
  static const int kuhn[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7},
                                 {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        long corner[8];
        for (int c = 0; c < 8; ++c) corner[c] = id(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
        for (const auto& tet : kuhn) {
          long v[4];
          std::vector<long> in, outside;
          for (int q = 0; q < 4; ++q) {
            v[q] = corner[tet[q]];
            (value[v[q]] < 0 ? in : outside).push_back(v[q]);
          }
          if (in.empty() || outside.empty()) continue;
          // The outward direction: from the inside vertices' mean to the outside ones'.
          Point3 ci{0, 0, 0}, co{0, 0, 0};
          for (long q : in) ci = add(ci, scale(point(q), 1.0 / in.size()));
          for (long q : outside) co = add(co, scale(point(q), 1.0 / outside.size()));
          const Point3 outward = sub(co, ci);
          if (in.size() == 1 || outside.size() == 1) {
            const long apex = in.size() == 1 ? in[0] : outside[0];
            const auto& rest = in.size() == 1 ? outside : in;
            emit(crossing(apex, rest[0]), crossing(apex, rest[1]), crossing(apex, rest[2]),
                 outward);
          } else {
            const int a = crossing(in[0], outside[0]), b = crossing(in[0], outside[1]),
                      c = crossing(in[1], outside[1]), d = crossing(in[1], outside[0]);
            emit(a, b, c, outward);
            emit(a, c, d, outward);
          }
        }
      }
  std::ostringstream grid;
  grid << n[0] << "×" << n[1] << "×" << n[2];
  COADAPT_CHECK(!out.surface.triangles.empty(), what, ": no zero in the box [", box[0], ", ",
                box[1], "] × [", box[2], ", ", box[3], "] × [", box[4], ", ", box[5],
                "] (sampled on a ", grid.str(), " grid)");
  // A zero set that crosses the box's sides gives crossings on them: the
  // surface would be cut open there.
  for (const auto& [e, v] : on_edge) {
    const Point3 a = point(e.first), b = point(e.second);
    for (int d = 0; d < 3; ++d)
      if ((a[d] == box[2 * d] && b[d] == box[2 * d]) ||
          (a[d] == box[2 * d + 1] && b[d] == box[2 * d + 1])) {
        const Point3& q = out.surface.points[v];
        COADAPT_CHECK(false, what, ": the surface leaves the box [", box[0], ", ", box[1], "] × [",
                      box[2], ", ", box[3], "] × [", box[4], ", ", box[5], "] near (", q[0], ", ",
                      q[1], ", ", q[2], "); enlarge --box");
      }
  }
  for (auto& p : out.surface.points) p = project(p);
  return out;
}

class ImplicitGeometry : public SurfaceGeometry {
 public:
  ImplicitGeometry(std::function<double(const Point3&)> f, const std::array<double, 6>& box,
                   std::string what)
      : f_(std::move(f)), box_(box), what_(std::move(what)), scale_(box_diagonal(box)) {}

  Point3 gradient(const Point3& p) const {
    const double d = 1e-7 * scale_;
    Point3 g{};
    for (int i = 0; i < 3; ++i) {
      Point3 a = p, b = p;
      a[i] += d, b[i] -= d;
      g[i] = (f_(a) - f_(b)) / (2 * d);
    }
    return g;
  }

  using SurfaceGeometry::project;
  Point3 project(const Point3& p) const override {
    Point3 x = p;
    for (int it = 0; it < 50; ++it) {
      const double v = f_(x);
      const Point3 g = gradient(x);
      const double gg = dot(g, g);
      if (!(gg > 0)) break;
      const Point3 step = scale(g, v / gg);
      x = sub(x, step);
      if (norm(step) <= 1e-15 * scale_) break;
    }
    return x;
  }

  Point3 normal(const Point3& p) const override { return unit(gradient(p)); }

  using SurfaceGeometry::curvature;
  Curvature curvature(const Point3& p) const override {
    const double d = 1e-4 * scale_;
    Eigen::Matrix3d h;
    const double f0 = f_(p);
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) {
        if (i == j) {
          Point3 a = p, b = p;
          a[i] += d, b[i] -= d;
          h(i, i) = (f_(a) - 2 * f0 + f_(b)) / (d * d);
        } else {
          Point3 pp = p, pm = p, mp = p, mm = p;
          pp[i] += d, pp[j] += d, pm[i] += d, pm[j] -= d, mp[i] -= d, mp[j] += d, mm[i] -= d,
              mm[j] -= d;
          h(i, j) = h(j, i) = (f_(pp) - f_(pm) - f_(mp) + f_(mm)) / (4 * d * d);
        }
      }
    return curvature_from(gradient(p), h);
  }

  FeaturedSurface initial(double h) const override {
    return marching_tetrahedra(f_, box_, h / 2, what_,
                               [this](const Point3& p) { return project(p); });
  }

  std::array<double, 6> box() const override { return box_; }
  std::string name() const override { return what_; }

 protected:
  std::function<double(const Point3&)> f_;
  std::array<double, 6> box_;
  std::string what_;
  double scale_;
};

/// Signed distances where they are known in closed form (torus, sphere):
/// Newton converges in one step and the distance is exact.
class DistanceGeometry : public ImplicitGeometry {
 public:
  using ImplicitGeometry::ImplicitGeometry;
  double distance(const Point3& p) const override { return std::abs(f_(p)); }
};

/// z = x² − y² over [−L, L]²: an open surface whose boundary curve (the
/// square's sides lifted onto it) is kept, its four corners fixed.
class SaddleGeometry : public ImplicitGeometry {
 public:
  explicit SaddleGeometry(double l)
      : ImplicitGeometry([](const Point3& p) { return p[0] * p[0] - p[1] * p[1] - p[2]; },
                         {-l, l, -l, l, -l * l, l * l}, "saddle"),
        l_(l) {
    std::ostringstream s;
    s << "saddle(" << l << ")";
    what_ = s.str();
  }
  bool has_features() const override { return true; }
  Point3 project_to_feature(const Point3& p) const override {
    double x = std::clamp(p[0], -l_, l_), y = std::clamp(p[1], -l_, l_);
    // The nearest side of the square in the plane.
    const double dx = l_ - std::abs(x), dy = l_ - std::abs(y);
    if (dx < dy)
      x = std::copysign(l_, x == 0 ? p[0] : x);
    else
      y = std::copysign(l_, y == 0 ? p[1] : y);
    return {x, y, x * x - y * y};
  }
  using SurfaceGeometry::project;
  Point3 project(const Point3& p) const override {
    // The graph's vertical foot point first keeps points over the square;
    // Newton along ∇f then lands on the surface.
    const Point3 q = ImplicitGeometry::project(p);
    return {q[0], q[1], q[0] * q[0] - q[1] * q[1]};
  }
  FeaturedSurface initial(double h) const override {
    const int n = std::max(4, static_cast<int>(std::ceil(2 * l_ / h)));
    FeaturedSurface out;
    const auto id = [n](int i, int j) { return j * (n + 1) + i; };
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const double x = -l_ + 2 * l_ * i / n, y = -l_ + 2 * l_ * j / n;
        out.surface.points.push_back({x, y, x * x - y * y});
      }
    // Normal ∇f = (2x, −2y, −1) points down: triangles oriented clockwise in
    // the plane seen from above.
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
        out.surface.triangles.push_back({a, c, b});
        out.surface.triangles.push_back({a, d, c});
        out.surface.refs.push_back(1);
        out.surface.refs.push_back(1);
      }
    for (int i = 0; i < n; ++i) {
      out.features.push_back({id(i, 0), id(i + 1, 0)});
      out.features.push_back({id(i, n), id(i + 1, n)});
      out.features.push_back({id(0, i), id(0, i + 1)});
      out.features.push_back({id(n, i), id(n, i + 1)});
    }
    out.corners = {id(0, 0), id(n, 0), id(0, n), id(n, n)};
    return out;
  }

 private:
  double l_;
};

std::vector<double> shape_arguments(const std::string& spec, const std::string& name, int n) {
  const auto open = spec.find('('), close = spec.rfind(')');
  COADAPT_CHECK(open != std::string::npos && close == spec.size() - 1, "--shape '", spec,
                "': expected ", name, " with ", n, " arguments in parentheses");
  std::vector<double> v;
  for (const auto& part : detail::split(spec.substr(open + 1, close - open - 1), ',')) {
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    COADAPT_CHECK(!part.empty() && *end == '\0' && std::isfinite(x) && x > 0, "--shape '", spec,
                  "': '", part, "' is not a positive number");
    v.push_back(x);
  }
  COADAPT_CHECK(static_cast<int>(v.size()) == n, "--shape '", spec, "': ", name, " takes ", n,
                " arguments, not ", v.size());
  return v;
}

// ---- triangulated surfaces ----------------------------------------------

/// Where on a triangle its closest point to p lies: a corner (0, 1, 2),
/// the edge after a corner (3 + k: corner k to corner k + 1), or inside (6).
enum ClosestFeature { kInside = 6 };

/// The point of triangle abc closest to p, by its Voronoi regions (Ericson,
/// Real-Time Collision Detection, 5.1.5), and the feature it lies on, which
/// steers the walk below. The kernel's construction tells no feature and
/// runs filtered orientation tests the walk does not need: this is a
/// construction, not a decision, and no predicate rests on it.
Point3 closest_on_triangle(const Point3& p, const Point3& a, const Point3& b, const Point3& c,
                           int* feature) {
  const Point3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return *feature = 0, a;
  const Point3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return *feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return *feature = 3, add(a, scale(ab, d1 / (d1 - d3)));
  const Point3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return *feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return *feature = 5, add(a, scale(ac, d2 / (d2 - d6)));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return *feature = 4, add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const double denom = 1 / (va + vb + vc);
  *feature = kInside;
  return add(a, add(scale(ab, vb * denom), scale(ac, vc * denom)));
}

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using TriIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, TriIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

class TriangulatedGeometry : public SurfaceGeometry {
 public:
  TriangulatedGeometry(FeaturedSurface s, std::string what)
      : s_(std::move(s)), what_(std::move(what)) {
    const auto& p = s_.surface.points;
    box_ = {p[0][0], p[0][0], p[0][1], p[0][1], p[0][2], p[0][2]};
    for (const auto& q : p)
      for (int d = 0; d < 3; ++d) {
        box_[2 * d] = std::min(box_[2 * d], q[d]);
        box_[2 * d + 1] = std::max(box_[2 * d + 1], q[d]);
      }
    triangles_.reserve(s_.surface.triangles.size());
    for (const auto& t : s_.surface.triangles)
      triangles_.emplace_back(K::Point_3(p[t[0]][0], p[t[0]][1], p[t[0]][2]),
                              K::Point_3(p[t[1]][0], p[t[1]][1], p[t[1]][2]),
                              K::Point_3(p[t[2]][0], p[t[2]][1], p[t[2]][2]));
    tree_.insert(triangles_.begin(), triangles_.end());
    tree_.accelerate_distance_queries();
    // A tree of the feature segments too: a scanned or cut input has
    // thousands of boundary edges, and every feature vertex's move asks.
    if (!s_.features.empty()) {
      const auto point = [&](int v) { return K::Point_3(p[v][0], p[v][1], p[v][2]); };
      for (const auto& e : s_.features) segments_.emplace_back(point(e[0]), point(e[1]));
      feature_tree_ = std::make_unique<SegmentTree>(segments_.begin(), segments_.end());
      feature_tree_->accelerate_distance_queries();
    }
    for (const auto& t : s_.surface.triangles)
      normals_.push_back(unit(cross(sub(p[t[1]], p[t[0]]), sub(p[t[2]], p[t[0]]))));
    // Each vertex's triangles, in one array: a list per vertex is one
    // allocation per vertex of inputs of hundreds of thousands.
    fan_start_.assign(p.size() + 1, 0);
    for (const auto& t : s_.surface.triangles)
      for (int v : t) ++fan_start_[v + 1];
    for (std::size_t v = 0; v < p.size(); ++v) fan_start_[v + 1] += fan_start_[v];
    fan_.resize(fan_start_.back());
    {
      std::vector<int> at(fan_start_.begin(), fan_start_.end() - 1);
      for (int t = 0; t < static_cast<int>(s_.surface.triangles.size()); ++t)
        for (int v : s_.surface.triangles[t]) fan_[at[v]++] = t;
    }
    // The triangle across each edge (−1 on the boundary): the input is
    // manifold, so the half-edges sorted by edge come in pairs at most.
    struct Half {
      int a, b, slot;  ///< a < b; 3 t + k for edge k of triangle t
    };
    std::vector<Half> half;
    half.reserve(3 * s_.surface.triangles.size());
    for (int t = 0; t < static_cast<int>(s_.surface.triangles.size()); ++t)
      for (int k = 0; k < 3; ++k) {
        const int a = s_.surface.triangles[t][k], b = s_.surface.triangles[t][(k + 1) % 3];
        half.push_back({std::min(a, b), std::max(a, b), 3 * t + k});
      }
    detail::bucket_sort(
        half, p.size(), [](const Half& h) { return static_cast<std::size_t>(h.a); },
        [](const Half& x, const Half& y) { return x.b < y.b; });
    across_.assign(3 * s_.surface.triangles.size(), -1);
    for (std::size_t i = 0; i + 1 < half.size(); ++i)
      if (half[i].a == half[i + 1].a && half[i].b == half[i + 1].b) {
        across_[half[i].slot] = half[i + 1].slot / 3;
        across_[half[i + 1].slot] = half[i].slot / 3;
      }
  }

  Point3 project(const Point3& p) const override {
    const auto q = tree_.closest_point(K::Point_3(p[0], p[1], p[2]));
    return {q.x(), q.y(), q.z()};
  }
  Point3 project(const Point3& p, Point3* n) const override {
    int none = -1;
    return project(p, n, &none);
  }
  Point3 project(const Point3& p, Point3* n, int* hint) const override {
    const K::Point_3 q(p[0], p[1], p[2]);
    if (*hint >= 0) {
      // A walk toward p's closest point: from a triangle whose closest
      // point is inside it, none; from one whose closest point is on an
      // edge, across it; on a corner, to the nearest of the corner's
      // triangles. A vertex moved a little finds its place in a step or two.
      // A long walk, or a point farther off than a triangle's size, goes to
      // the tree, which finds the closest point wherever it is.
      int cur = *hint, feature = kInside;
      Point3 best = closest_on(cur, p, &feature);
      double d = dot(sub(best, p), sub(best, p));
      int next = cur, next_feature = feature;
      const auto& x = s_.surface.points;
      const auto consider = [&](int t) {
        if (t < 0 || t == cur) return;
        // No point of t is nearer than its plane: around a fan's apex (a CAD
        // disc, a cone: thousands of needles) most are ruled out by one dot
        // product, where the tree would open every needle's box, since each
        // holds the apex's neighbourhood.
        const double h = dot(normals_[t], sub(p, x[s_.surface.triangles[t][0]]));
        if (h * h >= d) return;
        int f = kInside;
        const Point3 c = closest_on(t, p, &f);
        const double dt = dot(sub(c, p), sub(c, p));
        if (dt < d) d = dt, best = c, next = t, next_feature = f;
      };
      const auto fan = [&](int v) { return vertex_triangles(s_.surface.triangles[cur][v]); };
      double longest = 0;
      int steps = 0;
      for (bool checked = false; steps < kMaxSteps; ++steps) {
        if (feature == kInside) {  // across the edges: a point inside a convex part
          for (int k = 0; k < 3; ++k) consider(across_[3 * cur + k]);
        } else if (feature >= 3) {
          consider(across_[3 * cur + feature - 3]);
        } else {
          for (int t : fan(feature)) consider(t);
        }
        if (next == cur) {
          // A local minimum of the edge walk; once, the triangles around
          // the corners too, where a point inside a convex corner can
          // have a closer face that shares only a vertex. A point on its
          // triangle up to rounding has none (a needle's barycentric
          // closest point is off by some 1e-12 of its length).
          if (checked) break;
          checked = true;
          longest = longest_edge(cur);
          if (d <= 1e-20 * longest * longest) break;
          const int* across = &across_[3 * cur];
          for (int k = 0; k < 3; ++k)
            for (int t : fan(k))
              // (each triangle across an edge is around two corners, and
              // was just considered when the closest point is inside)
              if (feature != kInside || (t != across[0] && t != across[1] && t != across[2]))
                consider(t);
          if (next == cur) break;
          longest = 0;
        }
        cur = next, feature = next_feature;
      }
      if (longest == 0) longest = longest_edge(cur);
      if (steps < kMaxSteps && d <= longest * longest) {
        *hint = last_piece_ = cur;
        *n = normals_[cur];
        return best;
      }
    }
    // The tree starts from the nearest of its sample points (its k-d tree):
    // a hint the walk could not follow is a far worse first bound.
    const auto r = tree_.closest_point_and_primitive(q);
    *hint = last_piece_ = static_cast<int>(r.second - triangles_.begin());
    *n = normals_[*hint];
    return {r.first.x(), r.first.y(), r.first.z()};
  }
  Point3 normal(const Point3& p) const override {
    const auto r = tree_.closest_point_and_primitive(K::Point_3(p[0], p[1], p[2]));
    return normals_[static_cast<int>(r.second - triangles_.begin())];
  }
  Curvature curvature(const Point3& p) const override {
    Point3 n;
    return curvature(p, &n);
  }
  Curvature curvature(const Point3& p, Point3* n) const override {
    // A metric is evaluated where the mesher just worked, most often at the
    // point it just projected: the walk from the last query's triangle
    // finds p's at once, where a tree search starts from the root.
    project(p, n, &last_piece_);
    const auto& t = s_.surface.triangles[last_piece_];
    // The fit at the triangle's nearest corner.
    int best = t[0];
    for (int v : t)
      if (norm(sub(s_.surface.points[v], p)) < norm(sub(s_.surface.points[best], p))) best = v;
    return vertex_curvature(best);
  }
  bool has_features() const override { return !s_.features.empty(); }
  Point3 project_to_feature(const Point3& p) const override {
    if (!feature_tree_) return p;
    const auto q = feature_tree_->closest_point(K::Point_3(p[0], p[1], p[2]));
    return {q.x(), q.y(), q.z()};
  }
  FeaturedSurface initial(double) const override {
    FeaturedSurface f = s_;
    f.pieces.assign(f.surface.points.size(), -1);
    for (int t = static_cast<int>(f.surface.triangles.size()) - 1; t >= 0; --t)
      for (int v : f.surface.triangles[t]) f.pieces[v] = t;
    return f;
  }
  std::array<double, 6> box() const override { return box_; }
  std::string name() const override { return what_; }

 private:
  Point3 closest_on(int t, const Point3& q, int* feature) const {
    const auto& tri = s_.surface.triangles[t];
    const auto& x = s_.surface.points;
    return closest_on_triangle(q, x[tri[0]], x[tri[1]], x[tri[2]], feature);
  }
  double longest_edge(int t) const {
    const auto& tri = s_.surface.triangles[t];
    const auto& x = s_.surface.points;
    double l = 0;
    for (int k = 0; k < 3; ++k) l = std::max(l, norm(sub(x[tri[k]], x[tri[(k + 1) % 3]])));
    return l;
  }
  /// A quadric height fit over the two rings of v in the frame of its
  /// area-weighted normal.
  Curvature vertex_curvature(int v) const {
    if (curvature_known_.empty())
      curvature_known_.assign(s_.surface.points.size(), 0),
          curvature_.resize(s_.surface.points.size());
    if (!curvature_known_[v]) curvature_[v] = fit_curvature(v), curvature_known_[v] = 1;
    return curvature_[v];
  }
  Curvature fit_curvature(int v) const {
    const auto& p = s_.surface.points;
    Point3 n{0, 0, 0};
    for (int t : vertex_triangles(v)) {
      const auto& tri = s_.surface.triangles[t];
      n = add(n, cross(sub(p[tri[1]], p[tri[0]]), sub(p[tri[2]], p[tri[0]])));
    }
    n = unit(n);
    std::vector<int> ring{v};
    for (int pass = 0; pass < 2; ++pass) {
      const std::size_t end = ring.size();
      for (std::size_t i = 0; i < end; ++i)
        for (int t : vertex_triangles(ring[i]))
          for (int w : s_.surface.triangles[t])
            if (std::find(ring.begin(), ring.end(), w) == ring.end()) ring.push_back(w);
    }
    const Point3 u = unit(perpendicular(n)), w = cross(n, u);
    Curvature c;
    c.directions = {u, w};
    if (ring.size() < 6) return c;
    // Least squares by the 5×5 normal equations in coordinates scaled by the
    // ring's size, solved by elimination here: a dynamic-size Eigen QR would
    // be the instantiation libgmsh exports, of another Eigen build (the
    // sanitizer caught it reading out of bounds).
    double scale_l = 0;
    for (std::size_t i = 1; i < ring.size(); ++i) scale_l += norm(sub(p[ring[i]], p[v]));
    scale_l /= static_cast<double>(ring.size() - 1);
    double ata[5][6] = {};
    for (std::size_t i = 1; i < ring.size(); ++i) {
      const Point3 d = scale(sub(p[ring[i]], p[v]), 1 / scale_l);
      const double x = dot(d, u), y = dot(d, w);
      const double row[5] = {x * x, x * y, y * y, x, y}, rhs = dot(d, n);
      for (int r = 0; r < 5; ++r) {
        for (int k = 0; k < 5; ++k) ata[r][k] += row[r] * row[k];
        ata[r][5] += row[r] * rhs;
      }
    }
    for (int col = 0; col < 5; ++col) {
      int piv = col;
      for (int r = col + 1; r < 5; ++r)
        if (std::abs(ata[r][col]) > std::abs(ata[piv][col])) piv = r;
      if (std::abs(ata[piv][col]) < 1e-14) return c;  // a degenerate ring: no fit
      for (int k = 0; k < 6; ++k) std::swap(ata[col][k], ata[piv][k]);
      for (int r = 0; r < 5; ++r) {
        if (r == col) continue;
        const double f = ata[r][col] / ata[col][col];
        for (int k = col; k < 6; ++k) ata[r][k] -= f * ata[col][k];
      }
    }
    // Back to unscaled coordinates: the quadratic coefficients carry 1/L.
    double q[3];
    for (int k = 0; k < 3; ++k) q[k] = ata[k][5] / ata[k][k] / scale_l;
    Eigen::Matrix2d s;
    s << 2 * q[0], q[1], q[1], 2 * q[2];
    // Sign: a surface bending away from the outward normal (a sphere) has
    // positive curvature, as ∇·n for the implicit surfaces.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(-s);
    for (int i = 0; i < 2; ++i) {
      c.k[i] = es.eigenvalues()[i];
      const auto e = es.eigenvectors().col(i);
      c.directions[i] = add(scale(u, e[0]), scale(w, e[1]));
    }
    return c;
  }

  FeaturedSurface s_;
  std::string what_;
  std::array<double, 6> box_{};
  std::vector<Triangle> triangles_;
  Tree tree_;
  /// The triangles around a vertex: a range of `fan_`.
  struct Fan {
    const int *first, *last;
    const int* begin() const { return first; }
    const int* end() const { return last; }
  };
  Fan vertex_triangles(int v) const {
    return {fan_.data() + fan_start_[v], fan_.data() + fan_start_[v + 1]};
  }
  std::vector<int> fan_start_, fan_;  ///< vertex v's triangles: fan_[fan_start_[v] .. [v + 1])
  std::vector<Point3> normals_;       ///< unit, per triangle
  std::vector<int> across_;
  /// A walk longer than this hands over to the tree: a step costs about
  /// three closest points, a tree query some hundred, and a needle fan's
  /// walk crosses a needle a step.
  static constexpr int kMaxSteps = 64;
  using Segment = K::Segment_3;
  using SegmentTree = CGAL::AABB_tree<
      CGAL::AABB_traits<K, CGAL::AABB_segment_primitive<K, std::vector<Segment>::const_iterator>>>;
  std::vector<Segment> segments_;
  std::unique_ptr<SegmentTree> feature_tree_;  ///< none without features
  mutable int last_piece_ = -1;                ///< the last projection's triangle (one thread)
  // Fitted on first use (evaluation is not thread-safe, as for expressions).
  mutable std::vector<char> curvature_known_;
  mutable std::vector<Curvature> curvature_;
};

}  // namespace

std::unique_ptr<SurfaceGeometry> implicit_geometry(std::function<double(const Point3&)> f,
                                                   const std::array<double, 6>& box,
                                                   const std::string& what) {
  for (int d = 0; d < 3; ++d)
    COADAPT_CHECK(box[2 * d] < box[2 * d + 1], what, ": the box's side ", "xyz"[d], " [",
                  box[2 * d], ", ", box[2 * d + 1], "] is empty");
  return std::make_unique<ImplicitGeometry>(std::move(f), box, what);
}

std::unique_ptr<SurfaceGeometry> shape_geometry(const std::string& spec) {
  const std::string name = detail::trim(spec.substr(0, spec.find('(')));
  if (name == "torus") {
    const auto v = shape_arguments(spec, name, 2);
    const double big = v[0], r = v[1];
    COADAPT_CHECK(r < big, "--shape '", spec, "': the tube radius r = ", r,
                  " must be smaller than R = ", big);
    const double e = 1.1 * (big + r), ez = 1.3 * r;
    return std::make_unique<DistanceGeometry>(
        [big, r](const Point3& p) { return std::hypot(std::hypot(p[0], p[1]) - big, p[2]) - r; },
        std::array<double, 6>{-e, e, -e, e, -ez, ez}, spec);
  }
  if (name == "sphere") {
    const double r = shape_arguments(spec, name, 1)[0], e = 1.2 * r;
    return std::make_unique<DistanceGeometry>([r](const Point3& p) { return norm(p) - r; },
                                              std::array<double, 6>{-e, e, -e, e, -e, e}, spec);
  }
  if (name == "ellipsoid") {
    const auto v = shape_arguments(spec, name, 3);
    const double a = v[0], b = v[1], c = v[2];
    // f scaled by the smallest axis: |∇f| ≈ 1 near the surface's flat sides.
    return std::make_unique<ImplicitGeometry>(
        [a, b, c](const Point3& p) {
          const double m = std::min({a, b, c});
          return 0.5 * m *
                 ((p[0] * p[0]) / (a * a) + (p[1] * p[1]) / (b * b) + (p[2] * p[2]) / (c * c) - 1);
        },
        std::array<double, 6>{-1.2 * a, 1.2 * a, -1.2 * b, 1.2 * b, -1.2 * c, 1.2 * c}, spec);
  }
  if (name == "saddle") return std::make_unique<SaddleGeometry>(shape_arguments(spec, name, 1)[0]);
  throw InputError("--shape '" + spec +
                   "': unknown shape (torus(R, r), sphere(r), ellipsoid(a, b, c), saddle(L))");
}

std::unique_ptr<SurfaceGeometry> triangulated_geometry(const Surface& s, const std::string& what,
                                                       double ridge_angle, bool require_closed) {
  COADAPT_CHECK(!s.triangles.empty(), what, ": no triangles");
  const auto& p = s.points;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& tri = s.triangles[t];
    COADAPT_CHECK(!collinear3d(p[tri[0]], p[tri[1]], p[tri[2]]), what, ": triangle ", t + 1,
                  " (vertices ", tri[0] + 1, ", ", tri[1] + 1, ", ", tri[2] + 1, ") is degenerate");
  }
  {
    // A sorted index, not a map: no allocation per vertex on inputs of
    // hundreds of thousands.
    std::vector<int> order(p.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return p[a] < p[b] || (p[a] == p[b] && a < b); });
    for (std::size_t i = 1; i < order.size(); ++i) {
      const int u = order[i - 1], v = order[i];
      COADAPT_CHECK(p[u] != p[v], what, ": vertices ", u + 1, " and ", v + 1,
                    " are at the same point (", p[v][0], ", ", p[v][1], ", ", p[v][2], ")");
    }
  }
  // Directed edges: each undirected edge in at most two triangles, in
  // opposite directions (manifold and consistently oriented). Sorted by
  // (edge, triangle), so that each edge's triangles are adjacent and in
  // the order a map of lists would give.
  struct Half {
    int a, b, t;  ///< a < b; t + 1, negated when the triangle runs b → a
  };
  std::vector<Half> half;
  half.reserve(3 * s.triangles.size());
  for (int t = 0; t < static_cast<int>(s.triangles.size()); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      half.push_back({std::min(a, b), std::max(a, b), a < b ? t + 1 : -(t + 1)});
    }
  // Stable on triangle order within an edge, so that ties need no key.
  detail::bucket_sort(
      half, p.size(), [](const Half& h) { return static_cast<std::size_t>(h.a); },
      [](const Half& x, const Half& y) { return x.b < y.b; });
  FeaturedSurface fs;
  fs.surface = s;
  std::vector<int> feature_degree(p.size(), 0);
  const double cos_ridge = std::cos(ridge_angle * M_PI / 180);
  const auto face_normal = [&](int t) {
    const auto& tri = s.triangles[t];
    return unit(cross(sub(p[tri[1]], p[tri[0]]), sub(p[tri[2]], p[tri[0]])));
  };
  for (std::size_t i = 0, j = 0; i < half.size(); i = j) {
    while (j < half.size() && half[j].a == half[i].a && half[j].b == half[i].b) ++j;
    const std::pair e{half[i].a, half[i].b};
    const std::array<int, 2> ts{half[i].t, j - i > 1 ? half[i + 1].t : 0};
    COADAPT_CHECK(j - i <= 2, what, ": edge (", e.first + 1, ", ", e.second + 1, ") has ", j - i,
                  " triangles (non-manifold)");
    if (j - i == 1) {
      COADAPT_CHECK(!require_closed, what, ": edge (", e.first + 1, ", ", e.second + 1,
                    ") has only triangle ", std::abs(ts[0]),
                    " (the surface is open; a closed one is required)");
    } else {
      COADAPT_CHECK((ts[0] > 0) != (ts[1] > 0), what, ": triangles ", std::abs(ts[0]), " and ",
                    std::abs(ts[1]), " are oriented inconsistently across edge (", e.first + 1,
                    ", ", e.second + 1, ")");
      if (dot(face_normal(std::abs(ts[0]) - 1), face_normal(std::abs(ts[1]) - 1)) >= cos_ridge)
        continue;
    }
    fs.features.push_back({e.first, e.second});
    ++feature_degree[e.first], ++feature_degree[e.second];
  }
  // Corners: where feature curves end or branch, or turn by more than the
  // ridge angle. The turn is between the chords to the vertices up to
  // kStencil steps back and ahead along the curve, and a vertex is a corner
  // only where no vertex within those steps turns more. A cut or scanned
  // boundary zigzags by more than the ridge angle at almost every vertex;
  // measured edge by edge, all of them would be corners and the boundary
  // could not be resampled. Short loops shorten the stencil (a square hole
  // keeps its four corners).
  constexpr int kStencil = 3;
  std::vector<std::vector<int>> along(p.size());
  for (const auto& e : fs.features) along[e[0]].push_back(e[1]), along[e[1]].push_back(e[0]);
  const auto step = [&](int from, int at) {  // along the curve, away from `from`
    return along[at][0] == from ? along[at][1] : along[at][0];
  };
  std::vector<double> turn(p.size(), 1);  // cosine of the turn: −1 folds back
  std::vector<std::vector<int>> window(p.size());
  for (int v = 0; v < static_cast<int>(p.size()); ++v) {
    if (feature_degree[v] != 2) continue;
    int back_prev = v, back = along[v][0], ahead_prev = v, ahead = along[v][1];
    window[v] = {back, ahead};
    for (int k = 1; k < kStencil; ++k) {
      if (feature_degree[back] != 2 || feature_degree[ahead] != 2) break;
      const int nb = step(back_prev, back), na = step(ahead_prev, ahead);
      if (nb == na || nb == ahead || na == back || nb == v || na == v) break;  // a short loop
      back_prev = back, back = nb, ahead_prev = ahead, ahead = na;
      window[v].push_back(back), window[v].push_back(ahead);
    }
    turn[v] = dot(unit(sub(p[v], p[back])), unit(sub(p[ahead], p[v])));
  }
  for (int v = 0; v < static_cast<int>(p.size()); ++v) {
    if (feature_degree[v] == 0) continue;
    bool corner = feature_degree[v] != 2;
    if (!corner && turn[v] < cos_ridge) {
      corner = true;
      for (int w : window[v])
        if (turn[w] < turn[v]) corner = false;  // a sharper turn nearby is the corner
    }
    if (corner) fs.corners.push_back(v);
  }
  // Singular points off the features: a cone's apex has no ridge (its
  // needles meet at small dihedral angles), yet faces around it face ways
  // further apart than the ridge angle. No normal fits such a vertex, and
  // moving it would round the tip off: it is a corner. The spread is the
  // angle between the fan's normal farthest from its mean and the normal
  // farthest from that one (the fan's diameter on the sphere, to within a
  // factor the ridge test does not need).
  {
    std::vector<Point3> normals(s.triangles.size()), mean(p.size(), Point3{0, 0, 0});
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      normals[t] = face_normal(static_cast<int>(t));
      for (int v : s.triangles[t]) mean[v] = add(mean[v], normals[t]);
    }
    const auto farthest_from = [&](const std::vector<Point3>& from) {
      std::vector<double> low(p.size(), INFINITY);
      std::vector<Point3> at(p.size(), Point3{0, 0, 0});
      for (std::size_t t = 0; t < s.triangles.size(); ++t)
        for (int v : s.triangles[t])
          if (const double c = dot(normals[t], from[v]); c < low[v]) low[v] = c, at[v] = normals[t];
      return std::pair{low, at};
    };
    const auto [unused, first] = farthest_from(mean);
    const auto [spread, second] = farthest_from(first);
    for (int v = 0; v < static_cast<int>(p.size()); ++v)
      if (feature_degree[v] == 0 && spread[v] < cos_ridge) fs.corners.push_back(v);
  }
  return std::make_unique<TriangulatedGeometry>(std::move(fs), what);
}

// √(8ε/κ) bounds the sagitta of an edge of unit length only. Unit meshes
// have edges up to √2 and triangles whose interior deviates by about
// L²κ/6 for a side L, so that the deviation stays below ε for
// h = √(3ε/κ): 2h²κ/6 = ε.
Tensor3 chordal_metric(const SurfaceGeometry::Curvature& c, const Point3& normal, double epsilon,
                       double h_min, double h_max, double max_anisotropy) {
  std::array<double, 3> h{};
  for (int i = 0; i < 2; ++i) {
    const double k = std::abs(c.k[i]);
    h[i] = k > 0 ? std::clamp(std::sqrt(3 * epsilon / k), h_min, h_max) : h_max;
  }
  const double small = std::min(h[0], h[1]);
  for (int i = 0; i < 2; ++i) h[i] = std::min(h[i], max_anisotropy * small);
  h[2] = std::max(h[0], h[1]);
  return from_sizes3(h, {c.directions[0], c.directions[1], normal});
}

}  // namespace coadapt
