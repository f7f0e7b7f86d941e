// Domains: the built-ins, Triangle .poly input, PSLG validation, and the
// CGAL quality mesh with its markers and regions.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/quality.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

std::set<int> markers(const Mesh& m) { return {m.edge_markers.begin(), m.edge_markers.end()}; }

double min_angle_deg(const Mesh& m) {
  double amin = 180;
  for (const auto& t : m.triangles)
    for (int i = 0; i < 3; ++i) {
      const auto& a = m.points[t[i]];
      const auto& b = m.points[t[(i + 1) % 3]];
      const auto& c = m.points[t[(i + 2) % 3]];
      const double ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - a[0], vy = c[1] - a[1];
      const double ang = std::atan2(std::abs(ux * vy - uy * vx), ux * vx + uy * vy);
      amin = std::min(amin, ang * 180 / M_PI);
    }
  return amin;
}

double max_edge(const Mesh& m) {
  double h = 0;
  for (const auto& e : unique_edges(m))
    h = std::max(h, std::hypot(m.points[e[0]][0] - m.points[e[1]][0],
                               m.points[e[0]][1] - m.points[e[1]][1]));
  return h;
}

}  // namespace

TEST(Triangulate, SquareMeetsSizeAndAngleBounds) {
  const Mesh m = triangulate(Domain::rectangle(0, 1, 0, 1), {0.05});
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_NEAR(m.area(), 1.0, 1e-12);
  EXPECT_LE(max_edge(m), 0.05 * (1 + 1e-9));
  EXPECT_GE(min_angle_deg(m), 20.0);  // B = 0.125 bounds angles below by 20.7°
  EXPECT_EQ(markers(m), (std::set<int>{1, 2, 3, 4}));
  // Counts as ranges (CGAL style): about 2/(0.433 h²) · (1/2)… ~ 1000 vertices.
  EXPECT_GE(m.n_vertices(), 400);
  EXPECT_LE(m.n_vertices(), 1600);
  int corners = 0;
  for (const auto k : m.vertex_kinds) corners += k == VertexKind::Corner;
  EXPECT_EQ(corners, 4);
  // Boundary vertices lie on their segment: marker 1 is y = 0, 2 is x = 1, ...
  for (int v = 0; v < m.n_vertices(); ++v) {
    if (m.vertex_kinds[v] != VertexKind::Boundary) continue;
    const auto& p = m.points[v];
    switch (m.vertex_markers[v]) {
      case 1:
        EXPECT_EQ(p[1], 0.0);
        break;
      case 2:
        EXPECT_EQ(p[0], 1.0);
        break;
      case 3:
        EXPECT_EQ(p[1], 1.0);
        break;
      case 4:
        EXPECT_EQ(p[0], 0.0);
        break;
      default:
        ADD_FAILURE() << "marker " << m.vertex_markers[v];
    }
  }
}

TEST(Triangulate, LshapeAndHole) {
  const Mesh l = triangulate(Domain::lshape(), {0.1});
  ASSERT_TRUE(l.check().ok) << l.check().message;
  EXPECT_NEAR(l.area(), 3.0, 1e-12);
  EXPECT_EQ(markers(l), (std::set<int>{1, 2, 3, 4, 5, 6}));

  const Mesh h = triangulate(
      Domain::rectangle_with_hole(0, 1, 0, 1, 4.0 / 9, 5.0 / 9, 4.0 / 9, 5.0 / 9), {0.05});
  ASSERT_TRUE(h.check().ok) << h.check().message;
  EXPECT_NEAR(h.area(), 1.0 - 1.0 / 81, 1e-12);
  EXPECT_EQ(markers(h), (std::set<int>{1, 2, 3, 4, 5}));
  // No triangle inside the hole.
  for (const auto& t : h.triangles) {
    const double cx = (h.points[t[0]][0] + h.points[t[1]][0] + h.points[t[2]][0]) / 3;
    const double cy = (h.points[t[0]][1] + h.points[t[1]][1] + h.points[t[2]][1]) / 3;
    EXPECT_FALSE(cx > 4.0 / 9 && cx < 5.0 / 9 && cy > 4.0 / 9 && cy < 5.0 / 9);
  }
}

TEST(Triangulate, DeterministicOutput) {
  const Mesh a = triangulate(Domain::lshape(), {0.07});
  const Mesh b = triangulate(Domain::lshape(), {0.07});
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.edges, b.edges);
}

TEST(Triangulate, InterfaceSegmentsAndRegions) {
  // Unit square cut by the interface x = 0.5 (marker 7) into regions 1 and 2.
  Domain d;
  d.vertices = {{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0.5, 1}, {0, 1}};
  d.segments = {{0, 1, 1}, {1, 2, 1}, {2, 3, 2}, {3, 4, 3}, {4, 5, 3}, {5, 0, 4}, {1, 4, 7}};
  d.regions = {{{0.25, 0.5}, 1, -1}, {{0.75, 0.5}, 2, -1}};
  const Mesh m = triangulate(d, {0.1});
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_TRUE(markers(m).count(7));
  double area1 = 0, area2 = 0;
  for (int t = 0; t < m.n_triangles(); ++t) {
    const auto& tri = m.triangles[t];
    const double a = signed_area(m.points[tri[0]], m.points[tri[1]], m.points[tri[2]]);
    const double cx = (m.points[tri[0]][0] + m.points[tri[1]][0] + m.points[tri[2]][0]) / 3;
    ASSERT_TRUE(m.triangle_regions[t] == 1 || m.triangle_regions[t] == 2);
    EXPECT_EQ(m.triangle_regions[t], cx < 0.5 ? 1 : 2);
    (m.triangle_regions[t] == 1 ? area1 : area2) += a;
  }
  EXPECT_NEAR(area1, 0.5, 1e-12);
  EXPECT_NEAR(area2, 0.5, 1e-12);
  // Interface edges lie on x = 0.5.
  for (int e = 0; e < m.n_edges(); ++e) {
    if (m.edge_markers[e] != 7) continue;
    for (const int v : m.edges[e]) EXPECT_EQ(m.points[v][0], 0.5);
  }
}

TEST(Domain, RejectsBrokenGraphs) {
  Domain cross = Domain::rectangle(0, 1, 0, 1);
  cross.vertices.push_back({0.5, 0.5});
  cross.vertices.push_back({1.5, 0.5});
  cross.vertices.push_back({0.5, 0.8});
  cross.segments.push_back({4, 5, 9});
  cross.segments.push_back({5, 6, 9});
  cross.segments.push_back({6, 4, 9});
  EXPECT_INPUT_ERROR(cross.validate("x.poly"), "x.poly: segments");

  Domain dup = Domain::rectangle(0, 1, 0, 1);
  dup.vertices.push_back({1, 1});
  EXPECT_INPUT_ERROR(dup.validate(), "vertices 2 and 4 coincide");

  Domain dangling = Domain::rectangle(0, 1, 0, 1);
  dangling.vertices.push_back({0.5, 0.5});
  dangling.segments.push_back({0, 4, 1});
  EXPECT_INPUT_ERROR(dangling.validate(), "dangling");

  Domain open;
  open.vertices = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  open.segments = {{0, 1, 1}, {1, 2, 1}, {2, 3, 1}};
  EXPECT_INPUT_ERROR(open.validate(), "not closed");

  Domain overlap = Domain::rectangle(0, 1, 0, 1);
  overlap.vertices.push_back({0.5, 0});
  overlap.vertices.push_back({0.5, 0.5});
  overlap.segments.push_back({0, 4, 1});
  overlap.segments.push_back({4, 5, 1});
  overlap.segments.push_back({5, 0, 1});
  EXPECT_INPUT_ERROR(overlap.validate(), "segments");

  // A free vertex (on no segment) on a segment's interior: triangulating would
  // split the segment there (fuzzing found the boundary walk failing on it).
  Domain on_segment = Domain::rectangle(0, 1, 0, 1);
  on_segment.vertices.push_back({1, 0.25});
  EXPECT_INPUT_ERROR(on_segment.validate(), "vertex 4 (1, 0.25) lies on segment 1");
  on_segment.first_number = 1;
  EXPECT_INPUT_ERROR(on_segment.validate(), "vertex 5 (1, 0.25) lies on segment 2");
  // Free vertices elsewhere (inside, on a segment's line beyond its end) are fine.
  Domain free_ok = Domain::rectangle(0, 1, 0, 1);
  free_ok.vertices.push_back({0.5, 0.5});
  free_ok.vertices.push_back({1, 1.5});
  free_ok.validate();
  const Mesh free_mesh = triangulate(free_ok, {0.3});
  EXPECT_TRUE(free_mesh.check().ok) << free_mesh.check().message;

  Domain zero = Domain::rectangle(0, 1, 0, 1);
  zero.segments.push_back({1, 1, 1});
  EXPECT_INPUT_ERROR(zero.validate(), "zero length");

  Domain hole = Domain::rectangle(0, 1, 0, 1);
  hole.holes.push_back({2, 2});
  EXPECT_INPUT_ERROR(triangulate(hole, {0.2}), "hole 0 seed (2, 2) lies outside the domain");

  EXPECT_INPUT_ERROR(triangulate(Domain::rectangle(0, 1, 0, 1), {0}), "must be positive");
  EXPECT_INPUT_ERROR(triangulate(Domain::rectangle(0, 1, 0, 1), {1e-7}), "would give about");
}

TEST(Domain, ParseSpecifications) {
  EXPECT_NEAR(triangulate(parse_domain("square(0,2,0,1)"), {0.2}).area(), 2.0, 1e-12);
  EXPECT_EQ(parse_domain("lshape").vertices.size(), 6u);
  EXPECT_EQ(parse_domain(" square_with_hole(0,1,0,1,0.25,0.75,0.25,0.75) ").holes.size(), 1u);
  EXPECT_INPUT_ERROR(parse_domain("circle(1)"), "unknown domain 'circle(1)'");
  EXPECT_INPUT_ERROR(parse_domain("square(0,1,0)"), "expected 4 numbers");
  EXPECT_INPUT_ERROR(parse_domain("square(0,1,0,abc)"), "'abc' is not a number");
  EXPECT_INPUT_ERROR(parse_domain("square(1,0,0,1)"), "x0 < x1");
  EXPECT_INPUT_ERROR(parse_domain("square_with_hole(0,1,0,1,0.5,1.5,0.2,0.3)"), "strictly inside");
  EXPECT_INPUT_ERROR(parse_domain("missing.poly", "/nonexistent"), "cannot open");
}

TEST(Poly, ReadsHolesMarkersRegions) {
  const auto dir = test::temp_dir();
  // Square with a square hole, 1-based, markers, one region with attribute 5.
  const auto path = test::write_text(dir / "a.poly", R"(# a test domain
8 2 0 1
1 0 0 1
2 1 0 1
3 1 1 2
4 0 1 2
5 0.4 0.4 3
6 0.6 0.4 3
7 0.6 0.6 3
8 0.4 0.6 3
8 1
1 1 2 1
2 2 3 2
3 3 4 2
4 4 1 1
5 5 6 3
6 6 7 3
7 7 8 3
8 8 5 3
1
1 0.5 0.5
1
1 0.1 0.1 5 0.01
)");
  const Domain d = read_poly(path);
  EXPECT_EQ(d.vertices.size(), 8u);
  EXPECT_EQ(d.segments.size(), 8u);
  EXPECT_EQ(d.segments[4].a, 4);
  EXPECT_EQ(d.segments[4].marker, 3);
  ASSERT_EQ(d.holes.size(), 1u);
  ASSERT_EQ(d.regions.size(), 1u);
  EXPECT_EQ(d.regions[0].attribute, 5);
  const Mesh m = triangulate(d, {0.1});
  ASSERT_TRUE(m.check().ok);
  EXPECT_NEAR(m.area(), 1 - 0.04, 1e-12);
  EXPECT_EQ(markers(m), (std::set<int>{1, 2, 3}));
  for (const int r : m.triangle_regions) EXPECT_EQ(r, 5);
}

TEST(Poly, NodeFileAndErrorsWithLines) {
  const auto dir = test::temp_dir();
  test::write_text(dir / "b.node", "4 2 0 0\n0 0 0\n1 1 0\n2 1 1\n3 0 1\n");
  const auto path =
      test::write_text(dir / "b.poly", "0 2 0 0\n4 0\n0 0 1\n1 1 2\n2 2 3\n3 3 0\n0\n");
  EXPECT_NEAR(triangulate(read_poly(path), {0.3}).area(), 1.0, 1e-12);

  const auto bad = test::write_text(dir / "c.poly", "3 2 0 0\n0 0 0\n1 1 0\n2 x 1\n");
  EXPECT_INPUT_ERROR(read_poly(bad), "c.poly:4: expected a number (x)");
  const auto range = test::write_text(
      dir / "d.poly", "3 2 0 0\n0 0 0\n1 1 0\n2 0 1\n3 0\n0 0 1\n1 1 7\n2 2 0\n0\n");
  EXPECT_INPUT_ERROR(read_poly(range), "d.poly:7: segment endpoint = 7 outside [0, 2]");
  const auto truncated = test::write_text(dir / "e.poly", "3 2 0 0\n0 0 0\n1 1 0\n");
  EXPECT_INPUT_ERROR(read_poly(truncated),
                     "e.poly:1: 3 vertices announced, but the file ends before them");
  // Counts beyond the data left fail before anything is allocated (fuzzing:
  // 99999998 vertices announced with 8 given took 1.6 GB first).
  const std::string square = "4 2 0 0\n0 0 0\n1 1 0\n2 1 1\n3 0 1\n";
  const auto many = test::write_text(dir / "f.poly", "99999998 2 0 1\n0 0 0 1\n1 1 0 1\n");
  EXPECT_INPUT_ERROR(read_poly(many),
                     "f.poly:1: 99999998 vertices announced, but the file ends before them");
  const auto segments = test::write_text(dir / "g.poly", square + "90000000 0\n0 0 1\n");
  EXPECT_INPUT_ERROR(read_poly(segments),
                     "g.poly:6: 90000000 segments announced, but the file ends before them");
  const auto ring = square + "4 0\n0 0 1\n1 1 2\n2 2 3\n3 3 0\n";
  const auto holes = test::write_text(dir / "h.poly", ring + "5000000\n0 0.5 0.5\n");
  EXPECT_INPUT_ERROR(read_poly(holes),
                     "h.poly:11: 5000000 holes announced, but the file ends before them");
  const auto regions = test::write_text(dir / "i.poly", ring + "0\n7000000\n0 0.5 0.5 1 -1\n");
  EXPECT_INPUT_ERROR(read_poly(regions),
                     "i.poly:12: 7000000 regions announced, but the file ends before them");
  EXPECT_NEAR(
      triangulate(read_poly(test::write_text(dir / "j.poly", ring + "0\n1\n0 0.5 0.5 1 -1\n")),
                  {0.3})
          .area(),
      1.0, 1e-12);
}

TEST(Poly, OutOfRangeNumbersAreRejected) {
  // Found by fuzz_poly (UBSan: a double outside int's range cast to int).
  const auto dir = coadapt::test::temp_dir();
  const std::string head =
      "4 2 0 1\n1 0 0 1\n2 1 0 1\n3 1 1 1\n4 0 1 1\n4 1\n1 1 2 1\n2 2 3 1\n3 3 4 1\n4 4 1 1\n0\n";
  EXPECT_INPUT_ERROR(
      coadapt::read_poly(
          coadapt::test::write_text(dir / "a.poly", head + "1\n1 0.5 0.5 2e34 -1\n")),
      "a.poly:13: regional attribute 2e+34 is not an integer of at most 2^31 - 1 in size");
  EXPECT_INPUT_ERROR(coadapt::read_poly(coadapt::test::write_text(
                         dir / "b.poly",
                         "4 2 0 1\n1 0 0 1\n2 1 0 1\n3 1 1 1\n4 0 1 1\n"
                         "4 1\n1 1 2 99999999999\n2 2 3 1\n3 3 4 1\n4 4 1 1\n0\n")),
                     "b.poly:7: segment marker = 99999999999 outside");
}
