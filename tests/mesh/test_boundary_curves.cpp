// Boundaries that are not axis-aligned: slanted lines, circles, an airfoil.
// Their vertices must stay on their curve through every operation and every
// file round trip, and corners must be what the geometry says, not what
// rounding made of collinearity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "test_util.hpp"

namespace coadapt {
namespace {

int count_corners(const Mesh& m) {
  int n = 0;
  for (const auto k : m.vertex_kinds) n += k == VertexKind::Corner;
  return n;
}

/// The largest distance of a vertex on a marked edge from its curve, as
/// `distance(point, marker)`.
double boundary_deviation(const Mesh& m,
                          const std::function<double(const Point2&, int)>& distance) {
  double worst = 0;
  for (int e = 0; e < m.n_edges(); ++e)
    for (const int v : m.edges[e])
      worst = std::max(worst, distance(m.points[v], m.edge_markers[e]));
  return worst;
}

double metric_quality_min(const Mesh& m, const MetricField& field) {
  const auto q = metric_qualities(m, sample(field, m));
  return *std::min_element(q.begin(), q.end());
}

TEST(BoundaryArc, CirclesAndLinesAreReproduced) {
  // Four points of the circle of centre (0.3, -0.2) and radius 2.
  const auto on = [](double t) { return Point2{0.3 + 2 * std::cos(t), -0.2 + 2 * std::sin(t)}; };
  const Point2 p = on(0.1), a = on(0.35), b = on(0.5), n = on(0.9);
  EXPECT_NEAR(circle_curvature(p, a, b), 0.5, 1e-12);  // counter-clockwise: turns left
  EXPECT_NEAR(circle_curvature(b, a, p), -0.5, 1e-12);
  for (const double s : {0.0, 0.1, 0.5, 0.77, 1.0}) {
    for (const auto& x :
         {boundary_arc_point(&p, a, b, &n, s), boundary_arc_point(nullptr, a, b, &n, s),
          boundary_arc_point(&p, a, b, nullptr, s)}) {
      EXPECT_NEAR(std::hypot(x[0] - 0.3, x[1] + 0.2), 2, 1e-14) << s;
    }
  }
  // The arc's midpoint is its sagitta away from the chord's, outward.
  const Point2 m = boundary_arc_point(&p, a, b, &n, 0.5);
  const Point2 exact = on(0.425);
  EXPECT_NEAR(m[0], exact[0], 1e-14);
  EXPECT_NEAR(m[1], exact[1], 1e-14);
  // Collinear points: the chord, exactly.
  const Point2 l0{0, 0}, l1{1, 3}, l2{2, 6}, l3{3, 9};
  const Point2 y = boundary_arc_point(&l0, l1, l2, &l3, 0.25);
  EXPECT_EQ(y[0], 1.25);
  EXPECT_EQ(y[1], 3.75);
  // A straight chord between two corners.
  const Point2 z = boundary_arc_point(nullptr, a, b, nullptr, 0.5);
  EXPECT_DOUBLE_EQ(z[0], 0.5 * (a[0] + b[0]));
  EXPECT_NEAR(turning_angle({0, 0}, {1, 0}, {1, 1}), 90, 1e-12);
  EXPECT_NEAR(turning_angle({0, 0}, {1, 0}, {2, 1e-9}), 0, 1e-6);
}

TEST(BoundaryCurves, RidgeAngleDecidesCorners) {
  // A slanted quadrilateral whose side (0,0)-(2,1) has a vertex off it by a
  // rounding error (not exactly collinear), and a 30° kink on the top side.
  Mesh m;
  m.points = {{0, 0}, {1, 0.5 + 1e-16}, {2, 1}, {1.5, 2}, {0.75, 2.2}, {0, 2}, {1, 1.2}};
  m.triangles = {{0, 1, 6}, {1, 2, 6}, {2, 3, 6}, {3, 4, 6}, {4, 5, 6}, {5, 0, 6}};
  for (int i = 0; i < 6; ++i) {
    m.edges.push_back({i, (i + 1) % 6});
    m.edge_markers.push_back(1);
  }
  m.classify_vertices();
  EXPECT_EQ(m.vertex_kinds[1], VertexKind::Boundary);  // a rounding error is no corner
  EXPECT_EQ(m.vertex_kinds[4], VertexKind::Boundary);  // turns by < 45°
  EXPECT_EQ(m.vertex_kinds[2], VertexKind::Corner);
  EXPECT_EQ(count_corners(m), 4);
  m.classify_vertices({}, 10);  // a sharper eye: the kink is a corner too
  EXPECT_EQ(m.vertex_kinds[4], VertexKind::Corner);
  EXPECT_EQ(m.vertex_kinds[1], VertexKind::Boundary);
  m.classify_vertices({1});  // declared corners stay
  EXPECT_EQ(m.vertex_kinds[1], VertexKind::Corner);
}

/// Remeshes `start` through medit files `rounds` times and checks each
/// result: valid, corners unchanged, metric quality ≥ 0.4, and every
/// boundary vertex within `tolerance` of its curve. With `geometry`, every
/// remesh follows its boundary (`RemeshOptions::geometry`).
void round_trips(const Mesh& start, const MetricField& field,
                 const std::function<double(const Point2&, int)>& distance, double tolerance,
                 const std::string& name, int rounds = 5, const Mesh* geometry = nullptr) {
  const auto dir = test::temp_dir();
  const int corners = count_corners(start);
  ASSERT_LE(boundary_deviation(start, distance), tolerance) << name << ": initial mesh";
  std::string path = (dir / (name + "-0.mesh")).string();
  write_medit_mesh(start, path);
  for (int k = 1; k <= rounds; ++k) {
    const Mesh in = read_mesh(path);
    ASSERT_EQ(count_corners(in), corners) << name << ": read back, round " << k;
    RemeshReport rep;
    RemeshOptions o;
    o.geometry = geometry;
    const Mesh out = remesh(in, field, o, &rep);
    ASSERT_TRUE(out.check().ok) << out.check().message;
    EXPECT_EQ(rep.status, RemeshStatus::Converged) << name << " round " << k << ": " << rep.message;
    EXPECT_EQ(count_corners(out), corners) << name << " round " << k;
    EXPECT_GE(metric_quality_min(out, field), 0.4) << name << " round " << k;
    EXPECT_LE(boundary_deviation(out, distance), tolerance) << name << " round " << k;
    path = (dir / (name + "-" + std::to_string(k) + ".mesh")).string();
    write_medit_mesh(out, path);
  }
}

/// Distance from p to the line through a and b.
double line_distance(const Point2& p, const Point2& a, const Point2& b) {
  return std::abs((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) /
         std::hypot(b[0] - a[0], b[1] - a[1]);
}

TEST(BoundaryCurves, SlantedTriangleSurvivesFiveFileRoundTrips) {
  // Interpolated points are off the slanted sides by rounding errors: they
  // must neither become corners nor leave their line.
  Domain d;
  d.vertices = {{0, 0}, {1, 0.3}, {0.2, 1}};
  d.segments = {{0, 1, 1}, {1, 2, 2}, {2, 0, 3}};
  const Mesh start = triangulate(d, {0.1});
  ASSERT_EQ(count_corners(start), 3);
  const auto distance = [&](const Point2& p, int marker) {
    return line_distance(p, d.vertices[marker - 1], d.vertices[marker % 3]);
  };
  // Anisotropic, at 30° to the x axis.
  const AnalyticMetric field([](const Point2&) {
    const double c = std::cos(0.5), s = std::sin(0.5), l1 = 1 / (0.02 * 0.02),
                 l2 = 1 / (0.008 * 0.008);
    return Tensor2{c * c * l1 + s * s * l2, c * s * (l1 - l2), s * s * l1 + c * c * l2};
  });
  round_trips(start, field, distance, 1e-12, "slanted");
}

TEST(BoundaryCurves, AnnulusStaysOnItsCirclesThroughFiveFileRoundTrips) {
  const Point2 c{0.2, -0.1};
  const Domain d = Domain::annulus(c, 0.4, 1);
  const Mesh start = triangulate(d, {0.1});
  EXPECT_EQ(count_corners(start), 0);
  const auto distance = [&](const Point2& p, int marker) {
    return std::abs(std::hypot(p[0] - c[0], p[1] - c[1]) - (marker == 1 ? 1 : 0.4));
  };
  // Graded towards the inner circle and stretched along the circles.
  const AnalyticMetric field([c](const Point2& p) {
    const double r = std::hypot(p[0] - c[0], p[1] - c[1]);
    const double ht = 0.03, hr = 0.006 + 0.03 * (r - 0.4);
    const double cs = (p[0] - c[0]) / r, sn = (p[1] - c[1]) / r;  // radial direction
    const double lr = 1 / (hr * hr), lt = 1 / (ht * ht);
    return Tensor2{cs * cs * lr + sn * sn * lt, cs * sn * (lr - lt), sn * sn * lr + cs * cs * lt};
  });
  round_trips(start, field, distance, 1e-12, "annulus");
  // And the disc, isotropic and fine.
  const Mesh disc = triangulate(Domain::disc({0, 0}, 1), {0.2});
  const AnalyticMetric fine([](const Point2&) { return Tensor2{1e4, 0, 1e4}; });
  round_trips(
      disc, fine, [](const Point2& p, int) { return std::abs(std::hypot(p[0], p[1]) - 1); }, 1e-12,
      "disc", 2);
}

// A smooth polygon vertex makes its segments arcs; where an arc would cross
// a hole close to the chord (found by fuzzing: CGAL refused the crossing
// constraints), the polygon is meshed as given, its segments straight.
TEST(BoundaryCurves, ArcAcrossAHoleFallsBackToTheStraightPolygon) {
  Domain d;
  d.vertices = {{0, 0},     {2, 0.5},   {4, 0},      {4, 4},     {0, 4},
                {0.9, 0.3}, {1.1, 0.3}, {1.1, 0.45}, {0.9, 0.45}};
  for (int i = 0; i < 5; ++i) d.segments.push_back({i, (i + 1) % 5, 1});
  for (int i = 0; i < 4; ++i) d.segments.push_back({5 + i, 5 + (i + 1) % 4, 2});
  d.holes.push_back({1, 0.4});
  const Mesh m = triangulate(d, {0.05});
  ASSERT_TRUE(m.check().ok) << m.check().message;
  // The pentagon (16 − 1, the triangle under the vertex (2, 0.5)) minus the hole.
  EXPECT_NEAR(m.area(), 16 - 1 - 0.2 * 0.15, 1e-12);
  EXPECT_NE(std::find(m.points.begin(), m.points.end(), Point2{2, 0.5}), m.points.end());
}

TEST(BoundaryCurves, AirfoilKeepsItsTrailingEdgeAndFollowsItsShape) {
  const Domain d =
      read_poly(std::string(COADAPT_TESTS_DIR) + "/../examples/problems/naca0012.poly");
  const Mesh start = triangulate(d, {0.2});
  // The box's four corners and the trailing edge; the leading edge is smooth.
  EXPECT_EQ(count_corners(start), 5);
  // The true surface, as a polyline fine enough (4000 stations a side,
  // cosine-spaced) to measure distances to it to 1e-8.
  std::vector<Point2> surface;
  for (int i = 0; i <= 4000; ++i) {
    const double x = 0.5 * (1 - std::cos(M_PI * i / 4000));
    const double t = 0.6 * (0.2969 * std::sqrt(x) - 0.1260 * x - 0.3516 * x * x +
                            0.2843 * x * x * x - 0.1036 * x * x * x * x);
    surface.push_back({x, t});
  }
  const auto segment_distance = [](const Point2& p, const Point2& a, const Point2& b) {
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    const double t =
        std::clamp(((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    return std::hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey);
  };
  // Off the true surface by at most 2e-5 (chord 1) when every remesh
  // follows the initial mesh's boundary (new points on the arcs through the
  // stations), as the adaptation loop does: a coarsened mesh's own arcs do
  // not resolve the nose.
  const auto distance = [&](const Point2& p, int marker) {
    if (marker != 2) return 0.0;
    const Point2 q{p[0], std::abs(p[1])};  // the airfoil is symmetric
    double best = INFINITY;
    for (std::size_t i = 0; i + 1 < surface.size(); ++i)
      best = std::min(best, segment_distance(q, surface[i], surface[i + 1]));
    return best;
  };
  const AnalyticMetric field([](const Point2& p) {
    const double h = 0.004 + 0.1 * std::hypot(p[0] - 0.5, p[1]) * std::hypot(p[0] - 0.5, p[1]);
    return Tensor2{1 / (h * h), 0, 1 / (h * h)};
  });
  round_trips(start, field, distance, 2e-5, "naca", 3, &start);
}

}  // namespace
}  // namespace coadapt
