// Mesh invariants: validate() catches every kind of broken mesh, and uniform
// refinement keeps a valid mesh valid.
#include <gmp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/mesh.hpp"
#include "coadapt/mesh/quality.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

/// Unit square split into two triangles, markers 1..4 on the sides.
Mesh two_triangles() {
  Mesh m;
  m.points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  m.edge_markers = {1, 2, 3, 4};
  m.classify_vertices();
  m.ensure_regions();
  return m;
}

}  // namespace

TEST(Mesh, ValidMeshPasses) {
  const Mesh m = two_triangles();
  EXPECT_TRUE(m.check().ok) << m.check().message;
  EXPECT_DOUBLE_EQ(m.area(), 1.0);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(m.vertex_kinds[v], VertexKind::Corner);
}

TEST(Mesh, DetectsInvertedTriangle) {
  Mesh m = two_triangles();
  std::swap(m.triangles[1][1], m.triangles[1][2]);
  const auto c = m.check();
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("triangle 1"), std::string::npos) << c.message;
}

TEST(Mesh, DetectsDegenerateTriangle) {
  Mesh m = two_triangles();
  m.points.push_back({0.5, 0});
  m.vertex_kinds.push_back(VertexKind::Boundary);
  m.vertex_markers.push_back(1);
  m.triangles.push_back({0, 4, 1});  // collinear
  m.triangle_regions.push_back(0);
  const auto c = m.check();
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("degenerate"), std::string::npos) << c.message;
}

TEST(Mesh, DetectsDuplicatedAndNonManifold) {
  Mesh m = two_triangles();
  m.triangles.push_back({1, 2, 0});
  m.triangle_regions.push_back(0);
  EXPECT_NE(m.check().message.find("duplicates"), std::string::npos) << m.check().message;

  // Three triangles on edge (0, 1).
  Mesh n = two_triangles();
  for (const Point2 p : {Point2{0.5, -1}, Point2{0.5, -2}}) {
    n.points.push_back(p);
    n.vertex_kinds.push_back(VertexKind::Boundary);
    n.vertex_markers.push_back(1);
    n.triangles.push_back({1, 0, n.n_vertices() - 1});
    n.triangle_regions.push_back(0);
  }
  EXPECT_NE(n.check().message.find("non-manifold"), std::string::npos) << n.check().message;

  // Two triangles traversing an edge in the same direction.
  Mesh o = two_triangles();
  o.triangles[1] = {0, 3, 2};
  EXPECT_FALSE(o.check().ok);
}

TEST(Mesh, DetectsUnmarkedBoundaryAndInteriorClassification) {
  Mesh m = two_triangles();
  m.edges.pop_back();
  m.edge_markers.pop_back();
  EXPECT_NE(m.check().message.find("has no marker"), std::string::npos) << m.check().message;

  Mesh n = two_triangles();
  n.vertex_kinds[2] = VertexKind::Interior;
  EXPECT_NE(n.check().message.find("classified interior"), std::string::npos);

  Mesh u = two_triangles();
  u.points.push_back({5, 5});
  u.vertex_kinds.push_back(VertexKind::Interior);
  u.vertex_markers.push_back(0);
  EXPECT_NE(u.check().message.find("not used"), std::string::npos);
  EXPECT_INPUT_ERROR(u.validate("my.mesh"), "my.mesh: invalid mesh: vertex 4");
}

TEST(Mesh, RefineUniformKeepsValidityAreaAndMarkers) {
  Mesh m = triangulate(Domain::lshape(), {0.3});
  const double area = m.area();
  const std::set<int> markers(m.edge_markers.begin(), m.edge_markers.end());
  for (int level = 0; level < 3; ++level) {
    const Mesh r = refine_uniform(m);
    ASSERT_TRUE(r.check().ok) << r.check().message;
    EXPECT_EQ(r.n_triangles(), 4 * m.n_triangles());
    EXPECT_EQ(r.n_edges(), 2 * m.n_edges());
    EXPECT_EQ(r.n_vertices(), m.n_vertices() + static_cast<int>(unique_edges(m).size()));
    EXPECT_NEAR(r.area(), area, 1e-12 * area);
    EXPECT_EQ(std::set<int>(r.edge_markers.begin(), r.edge_markers.end()), markers);
    // Similar triangles: quality is preserved exactly by red refinement.
    EXPECT_NEAR(euclidean_quality(r).quality_min, euclidean_quality(m).quality_min, 1e-9);
    // Midpoints of marked edges are boundary vertices of that marker.
    for (int e = 0; e < r.n_edges(); ++e)
      for (const int v : r.edges[e]) {
        EXPECT_NE(r.vertex_kinds[v], VertexKind::Interior);
        if (r.vertex_kinds[v] == VertexKind::Boundary) {
          EXPECT_EQ(r.vertex_markers[v], r.edge_markers[e]);
        }
      }
    m = r;
  }
}

TEST(Mesh, EulerCharacteristic) {
  // V - E + T = 1 for a simply connected domain, 0 with one hole.
  const Mesh a = triangulate(Domain::rectangle(0, 1, 0, 1), {0.1});
  EXPECT_EQ(a.n_vertices() - static_cast<int>(unique_edges(a).size()) + a.n_triangles(), 1);
  const Mesh b = triangulate(Domain::rectangle_with_hole(0, 1, 0, 1, 0.4, 0.6, 0.4, 0.6), {0.1});
  EXPECT_EQ(b.n_vertices() - static_cast<int>(unique_edges(b).size()) + b.n_triangles(), 0);
}

TEST(Quality, EquilateralAndDegenerate) {
  const double s = std::sqrt(3.0) / 2;
  EXPECT_NEAR(triangle_quality({0, 0}, {1, 0}, {0.5, s}), 1.0, 1e-14);
  EXPECT_NEAR(triangle_anisotropy({0, 0}, {1, 0}, {0.5, s}), 1.0, 1e-12);
  EXPECT_NEAR(triangle_max_angle_deg({0, 0}, {1, 0}, {0.5, s}), 60.0, 1e-9);
  EXPECT_NEAR(triangle_max_angle_deg({0, 0}, {1, 0}, {0, 1}), 90.0, 1e-9);
  // Stretched by 10 along x: anisotropy 10.
  EXPECT_NEAR(triangle_anisotropy({0, 0}, {10, 0}, {5, s}), 10.0, 1e-9);
  EXPECT_LE(triangle_quality({0, 0}, {0, 1}, {1, 0}), 0.0);  // clockwise
}

// orient2d against exact rational arithmetic (GMP; a double converts to a
// rational exactly). The points span three orders of magnitude, so the
// differences round and the naive floating-point determinant has the wrong
// sign in about 1.5 % of the cases: a predicate that trusted it would fail.
TEST(Predicates, OrientationAgreesWithExactArithmetic) {
  auto exact = [](const Point2& a, const Point2& b, const Point2& c) {
    mpq_t x[6], l, r;
    for (auto& v : x) mpq_init(v);
    mpq_init(l);
    mpq_init(r);
    const double in[6] = {a[0], a[1], b[0], b[1], c[0], c[1]};
    for (int i = 0; i < 6; ++i) mpq_set_d(x[i], in[i]);
    mpq_sub(x[0], x[0], x[4]);  // a0 - c0
    mpq_sub(x[3], x[3], x[5]);  // b1 - c1
    mpq_sub(x[1], x[1], x[5]);  // a1 - c1
    mpq_sub(x[2], x[2], x[4]);  // b0 - c0
    mpq_mul(l, x[0], x[3]);
    mpq_mul(r, x[1], x[2]);
    const int s = mpq_cmp(l, r);
    for (auto& v : x) mpq_clear(v);
    mpq_clear(l);
    mpq_clear(r);
    return s > 0 ? 1 : s < 0 ? -1 : 0;
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int naive_flips = 0;
  for (int k = 0; k < 100000; ++k) {
    const double scale = std::pow(10.0, -3 * u(rng));
    const Point2 p{scale * u(rng), scale * u(rng)}, q{3 * u(rng), 3 * u(rng)};
    // A point on the segment pq, rounded, then moved by up to two ulps.
    const double t = u(rng);
    Point2 r{p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])};
    for (int c = 0; c < 2; ++c)
      for (int s = static_cast<int>(rng() % 3); s > 0; --s)
        r[c] = std::nextafter(r[c], (rng() & 1) ? 9.0 : -1.0);
    const int e = exact(p, q, r);
    const double naive = (p[0] - r[0]) * (q[1] - r[1]) - (p[1] - r[1]) * (q[0] - r[0]);
    naive_flips += e != 0 && (naive > 0 ? 1 : naive < 0 ? -1 : 0) == -e;
    ASSERT_EQ(orient2d(p, q, r), e) << k;
    ASSERT_EQ(orient2d(q, r, p), e) << k;
    ASSERT_EQ(orient2d(q, p, r), -e) << k;
  }
  EXPECT_GT(naive_flips, 500);  // the cases floating point gets wrong
  // Exactly collinear: grid points (multiples of 2^-10) and a point at a
  // quarter of their distance, all exact.
  for (int k = 0; k < 20000; ++k) {
    auto grid = [&] { return 1 + static_cast<double>(rng() % 1024) / 1024; };
    const Point2 p{grid(), grid()}, q{grid(), grid()};
    const double t = static_cast<double>(1 + rng() % 3) / 4;
    const Point2 r{p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])};
    ASSERT_EQ(exact(p, q, r), 0);
    ASSERT_EQ(orient2d(p, q, r), 0) << k;
    ASSERT_EQ(orient2d(r, p, q), 0) << k;
  }
  // Products that underflow or overflow.
  EXPECT_EQ(orient2d({1e-200, 1e-200}, {2e-200, 2e-200}, {3e-200, 3e-200}), 0);
  EXPECT_EQ(orient2d({1e-200, 0}, {0, 1e-200}, {1e-200, 1e-200}),
            -1);                                                    // clockwise, products underflow
  EXPECT_EQ(orient2d({1e200, 0}, {0, 1e200}, {-1e200, 1e200}), 1);  // products overflow
}

TEST(Predicates, ExactOrientationOfNearlyCollinearPoints) {
  // Points on the line y = x, the middle one perturbed by one ulp: the sign
  // must follow exactly, where the naive determinant rounds to zero or flips.
  const double a = 0.1, b = 0.3;
  const Point2 p{a, a}, q{b, b};
  const Point2 m{0.2, std::nextafter(0.2, 1.0)};
  EXPECT_EQ(orient2d(p, q, m), 1);
  EXPECT_EQ(orient2d(q, p, m), -1);
  EXPECT_EQ(orient2d({0, 0}, {1, 1}, {3, 3}), 0);
  EXPECT_EQ(incircle({0, 0}, {1, 0}, {0, 1}, {1, 1}), 0);  // cocircular
  EXPECT_EQ(incircle({0, 0}, {1, 0}, {0, 1}, {0.5, 0.5}), 1);
  EXPECT_EQ(incircle({0, 0}, {1, 0}, {0, 1}, {2, 2}), -1);
}

// Point location across holes and re-entrant corners: every query point of
// the domain is found in a triangle that holds it (exact orientation), from
// any hint, and points on the boundary or a rounding error outside it are
// projected onto the nearest triangle (a linear function is interpolated
// exactly either way).
TEST(PointLocator, FindsEveryPointAcrossHolesAndCorners) {
  for (const Domain& d :
       {Domain::rectangle_with_hole(0, 1, 0, 1, 4.0 / 9, 5.0 / 9, 4.0 / 9, 5.0 / 9),
        Domain::lshape()}) {
    const Mesh m = triangulate(d, {0.03});
    ASSERT_TRUE(m.check().ok);
    const PointLocator loc(m);
    std::vector<double> f(m.n_vertices());
    for (int v = 0; v < m.n_vertices(); ++v) f[v] = 1 + 2 * m.points[v][0] - 3 * m.points[v][1];
    auto holds = [&](int t, const Point2& p) {
      const auto& tri = m.triangles[t];
      for (int i = 0; i < 3; ++i)
        if (orient2d(m.points[tri[(i + 1) % 3]], m.points[tri[(i + 2) % 3]], p) < 0) return false;
      return true;
    };
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> pick(0, m.n_triangles() - 1);
    std::uniform_real_distribution<double> u(0, 1);
    int hint = 0;
    for (int k = 0; k < 4000; ++k) {
      // A point inside a random triangle, located from the previous point's
      // triangle (usually across the hole or the corner).
      const auto& tri = m.triangles[pick(rng)];
      double a = u(rng), b = u(rng);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const Point2 p{m.points[tri[0]][0] + a * (m.points[tri[1]][0] - m.points[tri[0]][0]) +
                         b * (m.points[tri[2]][0] - m.points[tri[0]][0]),
                     m.points[tri[0]][1] + a * (m.points[tri[1]][1] - m.points[tri[0]][1]) +
                         b * (m.points[tri[2]][1] - m.points[tri[0]][1])};
      const PointLocation l = loc.locate(p, hint);
      ASSERT_TRUE(holds(l.triangle, p)) << k;
      hint = l.triangle;
    }
    // Boundary vertices, moved outwards by about a rounding error, from a far hint.
    for (int v = 0; v < m.n_vertices(); ++v) {
      if (m.vertex_kinds[v] == VertexKind::Interior) continue;
      const Point2 p{m.points[v][0] * (1 + 1e-15) + 1e-17, m.points[v][1] * (1 + 1e-15) + 1e-17};
      int h = pick(rng);
      const double value = loc.interpolate(f, p, h);
      EXPECT_NEAR(value, 1 + 2 * p[0] - 3 * p[1], 1e-12) << v;
    }
    // Far outside: the nearest triangle, weights still a convex combination.
    const PointLocation far = loc.locate({5, 5}, 0);
    double sum = 0;
    for (const double w : far.weights) {
      EXPECT_GE(w, 0);
      sum += w;
    }
    EXPECT_NEAR(sum, 1, 1e-14);
  }
}
