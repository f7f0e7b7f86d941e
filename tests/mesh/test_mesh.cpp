// Mesh invariants: validate() catches every kind of broken mesh, and uniform
// refinement keeps a valid mesh valid.
#include <gtest/gtest.h>

#include <cmath>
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
