// The surface mesher: projection onto each kind of geometry, the restricted
// anisotropic Voronoi assignment against brute force, the ACVT energy under
// Lloyd and L-BFGS, the validity and topology of the meshes, the count asked
// for, and the command's bad inputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "coadapt/mesh/surfmesh.hpp"
#include "mesh/tet_surfaces.hpp"

namespace coadapt {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "coadapt_test_surfmesh";
  fs::create_directories(d);
  return d / name;
}

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 add(const Point3& a, const Point3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Point3 scale(const Point3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double norm(const Point3& a) { return std::sqrt(dot(a, a)); }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

MetricFunction3 size(double h) {
  return [h](const Point3&) { return isotropic3(h); };
}

TEST(SurfaceGeometry, ImplicitProjectionLandsOnTheZeroSet) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const auto torus = shape_geometry("torus(1, 0.3)");
  const auto ellipsoid = shape_geometry("ellipsoid(1, 0.5, 0.1)");
  const auto blob = implicit_geometry(
      [](const Point3& p) {
        return p[0] * p[0] + 2 * p[1] * p[1] + 3 * p[2] * p[2] - 1 + 0.2 * p[0] * p[1];
      },
      {-2, 2, -2, 2, -2, 2}, "blob");
  for (int i = 0; i < 200; ++i) {
    const Point3 p{u(rng), u(rng), 0.3 * u(rng)};
    const Point3 q = torus->project(p);
    EXPECT_LE(torus->distance(q), 1e-12) << p[0] << " " << p[1] << " " << p[2];
    const Point3 e = ellipsoid->project(p);
    EXPECT_LE(std::abs(e[0] * e[0] + 4 * e[1] * e[1] + 100 * e[2] * e[2] - 1), 1e-12);
    const Point3 b = blob->project(p);
    EXPECT_LE(std::abs(b[0] * b[0] + 2 * b[1] * b[1] + 3 * b[2] * b[2] - 1 + 0.2 * b[0] * b[1]),
              1e-12);
  }
  // The curvature of the torus' outer equator: 1/r across the tube, 1/(R + r) along it.
  const auto c = torus->curvature({1.3, 0, 0});
  const double k1 = std::max(std::abs(c.k[0]), std::abs(c.k[1]));
  const double k2 = std::min(std::abs(c.k[0]), std::abs(c.k[1]));
  EXPECT_NEAR(k1, 1 / 0.3, 1e-4);
  EXPECT_NEAR(k2, 1 / 1.3, 1e-4);
}

TEST(SurfaceGeometry, TriangulatedProjectionLandsInTheNearestTrianglesPlane) {
  const Surface s = test::sphere_surface({0, 0, 0}, 1, 2);
  const auto g = triangulated_geometry(s, "sphere");
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  for (int i = 0; i < 300; ++i) {
    const Point3 p{u(rng), u(rng), u(rng)};
    Point3 n;
    const Point3 q = g->project(p, &n);
    // q lies in the plane of some input triangle, the one whose normal is n.
    double best = INFINITY;
    for (const auto& t : s.triangles) {
      const Point3 a = s.points[t[0]];
      Point3 tn = cross(sub(s.points[t[1]], a), sub(s.points[t[2]], a));
      const double l = std::sqrt(dot(tn, tn));
      for (double& x : tn) x /= l;
      if (dot(tn, n) > 1 - 1e-12) best = std::min(best, std::abs(dot(sub(q, a), tn)));
    }
    EXPECT_LE(best, 1e-12);
  }
}

TEST(SurfaceGeometry, TriangulatedWalkFromAHintFindsTheTreesClosestPoint) {
  // Points near a sphere, each walked to from the triangle under another
  // point a few triangles away (the hint a moved vertex carries): the
  // walk's closest point is the tree's.
  const Surface s = test::sphere_surface({0, 0, 0}, 1, 4);
  const auto g = triangulated_geometry(s, "sphere");
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> radius(0.97, 1.03), shift(-0.15, 0.15);
  int walked = 0;
  for (int i = 0; i < 500; ++i) {
    Point3 p{gauss(rng), gauss(rng), gauss(rng)};
    p = scale(p, radius(rng) / norm(p));
    const Point3 start = add(p, {shift(rng), shift(rng), shift(rng)});
    Point3 n;
    int hint = -1;
    g->project(start, &n, &hint);  // the tree, which sets the hint
    const int from = hint;
    const Point3 q = g->project(p, &n, &hint);
    int none = -1;
    const Point3 r = g->project(p, &n, &none);
    EXPECT_NEAR(norm(sub(q, p)), norm(sub(r, p)), 1e-12) << "point " << i;
    EXPECT_LE(norm(sub(q, r)), 1e-9) << "point " << i;
    walked += hint != from;
  }
  EXPECT_GT(walked, 400);  // most hints were a walk away, not the answer
}

TEST(SurfaceGeometry, ProjectionNearTheApexOfALargeFanIsTheTreesClosestPoint) {
  // A disc as a fan of 1,000 triangles from its centre (as CAD exports
  // write flat round faces): from a far needle, the walk reaches the apex
  // and goes around its fan, ruling needles out by their planes.
  const int n = 1000;
  Surface fan;
  fan.points.push_back({0, 0, 0});
  for (int i = 0; i < n; ++i)
    fan.points.push_back({std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0});
  for (int i = 0; i < n; ++i) fan.triangles.push_back({0, 1 + i, 1 + (i + 1) % n});
  fan.refs.assign(n, 1);
  const auto g = triangulated_geometry(fan, "fan");
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int i = 0; i < 200; ++i) {
    const Point3 p{u(rng), u(rng), u(rng)};
    Point3 n1, n2;
    int hint = static_cast<int>(rng() % n), none = -1;
    const Point3 q = g->project(p, &n1, &hint);
    const Point3 r = g->project(p, &n2, &none);
    EXPECT_NEAR(norm(sub(q, p)), norm(sub(r, p)), 1e-12) << "point " << i;
    EXPECT_NEAR(q[2], 0, 1e-15);
  }
}

TEST(SurfaceGeometry, QuadricFitCurvatureOfATriangulatedSphere) {
  const auto g = triangulated_geometry(test::sphere_surface({0, 0, 0}, 2, 4), "sphere");
  for (const Point3& p : {Point3{2, 0, 0}, Point3{0, 0, -2}, Point3{1.2, 1.2, 0.8}}) {
    const auto c = g->curvature(g->project(p));
    EXPECT_NEAR(c.k[0], 0.5, 0.02);
    EXPECT_NEAR(c.k[1], 0.5, 0.02);
  }
}

TEST(SurfaceAcvt, GreedyAssignmentEqualsBruteForceForAnAnisotropicMetric) {
  // A sphere meshed for a constant anisotropic metric: the walk over its
  // (metric-Delaunay) vertex graph, started from vertex 0 for every sample,
  // ends at the nearest generator in the metric.
  const Tensor3 m = from_sizes3({0.15, 0.4, 0.4}, {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  const auto g = shape_geometry("sphere(1)");
  SurfMeshOptions o;
  o.acvt_iterations = 4;
  const Surface s = surfmesh(
      *g, [&](const Point3&) { return m; }, o);
  std::vector<std::vector<int>> nb(s.points.size());
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k)
      nb[t[k]].push_back(t[(k + 1) % 3]), nb[t[(k + 1) % 3]].push_back(t[k]);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<Point3> samples;
  for (int i = 0; i < 5000; ++i) samples.push_back(g->project({n(rng), n(rng), n(rng)}));
  const std::vector<Tensor3> metrics(samples.size(), m);
  const auto owner =
      detail::assign_samples(samples, metrics, s.points, nb, std::vector<int>(samples.size(), 0));
  int wrong = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    double best = INFINITY;
    for (const auto& p : s.points) best = std::min(best, m.quad(sub(samples[i], p)));
    wrong += m.quad(sub(samples[i], s.points[owner[i]])) > best * (1 + 1e-12);
  }
  EXPECT_EQ(wrong, 0) << "of " << samples.size();
}

TEST(SurfaceAcvt, LloydDecreasesTheEnergyAndLbfgsReachesItSooner) {
  const auto g = shape_geometry("torus(1, 0.3)");
  SurfMeshOptions o;
  o.acvt_iterations = 12;
  o.method = SurfMeshOptions::Method::Lloyd;
  SurfMeshReport lloyd, lbfgs;
  surfmesh(*g, size(0.08), o, &lloyd);
  o.method = SurfMeshOptions::Method::Lbfgs;
  surfmesh(*g, size(0.08), o, &lbfgs);
  ASSERT_GE(lloyd.energy.size(), 13u);
  for (int i = 1; i <= 12; ++i) EXPECT_LE(lloyd.energy[i], lloyd.energy[i - 1] * (1 + 1e-9)) << i;
  EXPECT_LT(lloyd.energy[12], lloyd.energy[0]);
  int reached = -1;
  for (int i = 0; i <= 12 && reached < 0; ++i)
    if (lbfgs.energy[i] <= lloyd.energy[12]) reached = i;
  EXPECT_GT(reached, 0);
  EXPECT_LT(reached, 12) << "L-BFGS " << lbfgs.energy[12] << " vs Lloyd " << lloyd.energy[12];
}

/// Every triangle's orientation agrees with the geometry's normal.
int misoriented(const Surface& s, const SurfaceGeometry& g) {
  int bad = 0;
  for (const auto& t : s.triangles) {
    const Point3& a = s.points[t[0]];
    const Point3 c{(a[0] + s.points[t[1]][0] + s.points[t[2]][0]) / 3,
                   (a[1] + s.points[t[1]][1] + s.points[t[2]][1]) / 3,
                   (a[2] + s.points[t[1]][2] + s.points[t[2]][2]) / 3};
    bad += dot(cross(sub(s.points[t[1]], a), sub(s.points[t[2]], a)), g.normal(c)) <= 0;
  }
  return bad;
}

TEST(SurfMesh, ShapesKeepTheirTopologyAndMeetTheMetric) {
  struct Case {
    const char* shape;
    double h;
    int genus, loops;
  };
  for (const Case& c : {Case{"sphere(1)", 0.1, 0, 0}, Case{"torus(1,0.3)", 0.06, 1, 0},
                        Case{"ellipsoid(1,0.5,0.1)", 0.04, 0, 0}, Case{"saddle(1)", 0.08, 0, 1}}) {
    SCOPED_TRACE(c.shape);
    const auto g = shape_geometry(c.shape);
    SurfMeshReport r;
    const Surface s = surfmesh(*g, size(c.h), {}, &r);
    const auto& q = r.quality;
    EXPECT_TRUE(q.manifold);
    EXPECT_TRUE(q.oriented);
    EXPECT_EQ(q.closed, c.loops == 0);
    EXPECT_EQ(q.components, 1);
    EXPECT_EQ(q.genus, c.genus);
    EXPECT_EQ(q.boundary_loops, c.loops);
    EXPECT_EQ(misoriented(s, *g), 0);
    EXPECT_GE(q.unit_edge_share, 0.99);
    EXPECT_GE(q.quality_min, 0.5);
    EXPECT_GE(q.quality_mean, 0.94);
    EXPECT_NEAR(q.vertices / q.expected_vertices, 1, 0.05);
    EXPECT_LT(q.hausdorff, 0.02);
  }
}

TEST(SurfMesh, SaddleBoundaryStaysOnItsCurveAndCornersStay) {
  const auto g = shape_geometry("saddle(1)");
  const Surface s = surfmesh(*g, size(0.1), {});
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) ++count[std::minmax(t[k], t[(k + 1) % 3])];
  int corners = 0;
  for (const auto& [e, n] : count) {
    if (n != 1) continue;
    for (int v : {e.first, e.second}) {
      const Point3& p = s.points[v];
      EXPECT_NEAR(std::max(std::abs(p[0]), std::abs(p[1])), 1, 1e-12);
      EXPECT_NEAR(p[2], p[0] * p[0] - p[1] * p[1], 1e-12);
    }
  }
  for (const auto& p : s.points) corners += std::abs(p[0]) == 1 && std::abs(p[1]) == 1;
  EXPECT_EQ(corners, 4);
}

TEST(SurfMesh, ExactCountAndChordalDeviation) {
  const auto g = shape_geometry("torus(1,0.3)");
  SurfMeshOptions o;
  o.vertices = 3000;
  SurfMeshReport r;
  const Surface s = surfmesh(*g, size(0.1), o, &r);
  EXPECT_EQ(static_cast<int>(s.points.size()), 3000);
  EXPECT_EQ(r.quality.genus, 1);
  const double eps = 2e-3;
  const MetricFunction3 chordal = [&](const Point3& p) {
    return chordal_metric(g->curvature(p), g->normal(p), eps, 1e-3, 0.5, 10);
  };
  SurfMeshReport rc;
  surfmesh(*g, chordal, {}, &rc);
  const auto b = g->box();
  const double diagonal = std::hypot(b[1] - b[0], b[3] - b[2], b[5] - b[4]);
  EXPECT_LE(rc.quality.hausdorff * diagonal, 1.1 * eps);
  EXPECT_GE(rc.quality.unit_edge_share, 0.98);
  // Where κ₂ crosses zero (the tube's top and bottom circles) the metric
  // turns fast; the final polish keeps those triangles above the target.
  EXPECT_GE(rc.quality.quality_min, 0.65);
  EXPECT_GE(rc.quality.quality_mean, 0.96);
}

TEST(SurfMesh, TriangulatedInputIsRemeshedOnItself) {
  const Surface fine = test::sphere_surface({0, 0, 0}, 1, 4);
  const auto g = triangulated_geometry(fine, "sphere");
  SurfMeshReport r;
  const Surface s = surfmesh(*g, size(0.2), {}, &r);
  EXPECT_TRUE(r.quality.closed);
  EXPECT_EQ(r.quality.genus, 0);
  EXPECT_EQ(misoriented(s, *g), 0);
  EXPECT_GE(r.quality.unit_edge_share, 0.98);
  for (const auto& p : s.points) EXPECT_LE(g->distance(p), 1e-12);
}

TEST(SurfMesh, RidgesCornersAndOpenBoundariesOfATriangulatedInputStay) {
  // A cube: its twelve ridges and eight corners are features, so the mesh is
  // the cube exactly.
  const auto cube = triangulated_geometry(test::box_surface({0, 0, 0}, {1, 1, 1}, 8), "cube");
  SurfMeshReport r;
  const Surface s = surfmesh(*cube, size(0.12), {}, &r);
  EXPECT_TRUE(r.quality.closed);
  EXPECT_LE(r.quality.hausdorff, 1e-12);
  int corners = 0;
  for (const auto& p : s.points)
    corners += (p[0] == 0 || p[0] == 1) && (p[1] == 0 || p[1] == 1) && (p[2] == 0 || p[2] == 1);
  EXPECT_EQ(corners, 8);
  EXPECT_GE(r.quality.unit_edge_share, 0.98);
  // The sphere's upper half as a latitude-longitude grid, open along the
  // equator: one boundary loop, kept on the input's boundary polygon.
  Surface compact;
  const int nu = 64, nv = 16;
  compact.points.push_back({0, 0, 1});
  for (int j = 1; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI / 2 * j / nv, ph = 2 * M_PI * i / nu;
      compact.points.push_back(
          {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
    }
  const auto id = [&](int j, int i) { return 1 + (j - 1) * nu + (i % nu); };
  for (int i = 0; i < nu; ++i) compact.triangles.push_back({0, id(1, i), id(1, i + 1)});
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      compact.triangles.push_back({id(j, i), id(j + 1, i), id(j + 1, i + 1)});
      compact.triangles.push_back({id(j, i), id(j + 1, i + 1), id(j, i + 1)});
    }
  compact.refs.assign(compact.triangles.size(), 1);
  const auto g = triangulated_geometry(compact, "half sphere");
  SurfMeshReport rh;
  const Surface h = surfmesh(*g, size(0.15), {}, &rh);
  EXPECT_FALSE(rh.quality.closed);
  EXPECT_EQ(rh.quality.boundary_loops, 1);
  EXPECT_EQ(rh.quality.genus, 0);
  EXPECT_EQ(misoriented(h, *g), 0);
  EXPECT_GE(rh.quality.unit_edge_share, 0.97);
}

TEST(SurfMesh, AJaggedCutBoundaryIsResampledOnItsPolygon) {
  // An icosphere's whole triangles above z = 0.2: the boundary zigzags by
  // more than the ridge angle at most of its vertices, yet it is one smooth
  // curve, resampled to the size rather than kept vertex by vertex.
  const Surface sphere = test::sphere_surface({0, 0, 0}, 1, 4);
  Surface cap;
  std::vector<int> id(sphere.points.size(), -1);
  for (const auto& t : sphere.triangles) {
    if (sphere.points[t[0]][2] < 0.2 || sphere.points[t[1]][2] < 0.2 ||
        sphere.points[t[2]][2] < 0.2)
      continue;
    std::array<int, 3> n{};
    for (int k = 0; k < 3; ++k) {
      if (id[t[k]] < 0)
        id[t[k]] = static_cast<int>(cap.points.size()), cap.points.push_back(sphere.points[t[k]]);
      n[k] = id[t[k]];
    }
    cap.triangles.push_back(n);
  }
  cap.refs.assign(cap.triangles.size(), 1);
  // The input's boundary edges, and how many of its vertices zigzag.
  std::map<std::pair<int, int>, int> uses;
  for (const auto& t : cap.triangles)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(t[k], t[(k + 1) % 3])];
  std::vector<std::array<Point3, 2>> boundary;
  std::map<int, std::vector<int>> next;
  for (const auto& [e, n] : uses)
    if (n == 1) {
      boundary.push_back({cap.points[e.first], cap.points[e.second]});
      next[e.first].push_back(e.second), next[e.second].push_back(e.first);
    }
  int zigzag = 0;
  for (const auto& [v, w] : next) {
    const Point3 a = sub(cap.points[v], cap.points[w[0]]), b = sub(cap.points[w[1]], cap.points[v]);
    zigzag += dot(a, b) < std::cos(M_PI / 4) * norm(a) * norm(b);
  }
  ASSERT_GT(zigzag, static_cast<int>(next.size()) / 4);  // a jagged boundary indeed
  const auto g = triangulated_geometry(cap, "cap");
  SurfMeshReport r;
  const double h = 0.2;
  const Surface out = surfmesh(*g, size(h), {}, &r);
  EXPECT_EQ(r.quality.boundary_loops, 1);
  EXPECT_EQ(r.quality.genus, 0);
  EXPECT_EQ(misoriented(out, *g), 0);
  std::map<std::pair<int, int>, int> out_uses;
  for (const auto& t : out.triangles)
    for (int k = 0; k < 3; ++k) ++out_uses[std::minmax(t[k], t[(k + 1) % 3])];
  std::set<int> on_boundary;
  for (const auto& [e, n] : out_uses)
    if (n == 1) on_boundary.insert(e.first), on_boundary.insert(e.second);
  // About the perimeter over h (2π √(1 − 0.2²) / 0.2 ≈ 31), far fewer than
  // the input's boundary vertices, each on the input's boundary polygon.
  EXPECT_LT(on_boundary.size(), 0.6 * next.size());
  EXPECT_GT(on_boundary.size(), 20u);
  for (int v : on_boundary) {
    double d = INFINITY;
    for (const auto& [a, b] : boundary) {
      const Point3 ab = sub(b, a);
      const double s = std::clamp(dot(sub(out.points[v], a), ab) / dot(ab, ab), 0.0, 1.0);
      d = std::min(d, norm(sub(out.points[v], add(a, scale(ab, s)))));
    }
    EXPECT_LE(d, 1e-12) << "boundary vertex " << v;
  }
  EXPECT_GE(r.quality.unit_edge_share, 0.95);
}

/// What every remesh of a closed triangulated input must give: closed,
/// genus 0, oriented with it, a unit mesh of good quality, every vertex on it.
void expect_a_unit_mesh_of_its_input(const Surface& out, const SurfaceGeometry& g,
                                     const SurfMeshReport& r) {
  EXPECT_TRUE(r.quality.closed);
  EXPECT_EQ(r.quality.genus, 0);
  EXPECT_EQ(misoriented(out, g), 0);
  EXPECT_GE(r.quality.unit_edge_share, 0.98);
  EXPECT_GE(r.quality.quality_min, 0.5);
  for (const auto& p : out.points) EXPECT_LE(g.distance(p), 1e-12);
}

TEST(SurfMesh, AConeOfFineFansKeepsItsTipAndMeetsTheMetric) {
  // A CAD cone: 3,000 needles from the tip to the base circle, and the base
  // a fan of 3,000 from its centre. The tip has no ridge (adjacent needles
  // meet at 0.1 degrees) yet its faces point 90 degrees apart: a corner.
  // A triangle up the side with both base vertices on the rim's ridge has
  // no free vertex to take a normal from (the rim's stored normal may be
  // the base's, 135 degrees off).
  const Surface cone = test::needle_cone(3000);
  const auto g = triangulated_geometry(cone, "cone");
  const auto corners = g->initial(0).corners;
  EXPECT_EQ(std::count(corners.begin(), corners.end(), 0), 1);  // the tip
  EXPECT_EQ(std::count(corners.begin(), corners.end(), 1), 0);  // the flat base's centre
  SurfMeshReport r;
  const Surface out = surfmesh(*g, size(0.1), {}, &r);
  expect_a_unit_mesh_of_its_input(out, *g, r);
  EXPECT_GE(r.quality.quality_mean, 0.95);
  EXPECT_NEAR(r.quality.vertices, r.quality.expected_vertices, 0.05 * r.quality.expected_vertices);
  EXPECT_EQ(std::count(out.points.begin(), out.points.end(), Point3{0, 0, 1}), 1);
}

TEST(SurfMesh, ACoinOfNeedlesIsCoarsenedToTheMetric) {
  // A CAD coin: each face a fan of 3,000 needles, the side 3,000 strips of
  // 0.5 by 0.002. Every triangle of the side, split to the size, stays far
  // below quality 0.05; collapses along the rims are what removes them, and
  // they must be allowed to leave triangles as bad as those they remove.
  const Surface coin = test::needle_coin(3000, 0.5);
  const auto g = triangulated_geometry(coin, "coin");
  SurfMeshReport r;
  const Surface out = surfmesh(*g, size(0.1), {}, &r);
  expect_a_unit_mesh_of_its_input(out, *g, r);
  // About 2π/0.1 ≈ 63 vertices on each rim, not the input's 3,000.
  EXPECT_LT(r.quality.vertices, 1.15 * r.quality.expected_vertices);
}

TEST(SurfMesh, Deterministic) {
  const auto g = shape_geometry("torus(1,0.3)");
  const Surface a = surfmesh(*g, size(0.1), {}), b = surfmesh(*g, size(0.1), {});
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.triangles, b.triangles);
}

int run(const std::string& args, std::string* err) {
  const fs::path e = scratch("stderr.txt");
  const int rc = std::system(
      (std::string(COADAPT_BINARY) + " " + args + " 2> " + e.string() + " > /dev/null").c_str());
  std::ifstream in(e);
  std::stringstream ss;
  ss << in.rdbuf();
  *err = ss.str();
  return WEXITSTATUS(rc);
}

TEST(SurfMeshCommand, MeshesAndReports) {
  const fs::path out = scratch("torus.off"), json = scratch("torus.json");
  fs::remove(out);
  std::string err;
  ASSERT_EQ(run("surfmesh --shape 'torus(1,0.3)' --size-expr 0.1 --out " + out.string() +
                    " --json " + json.string() + " --vtu --quiet",
                &err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(out));
  EXPECT_TRUE(fs::exists(scratch("torus.vtu")));
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key : {"\"genus\": 1", "\"hausdorff_relative\"", "\"unit_edge_fraction\"",
                          "\"quality_min\"", "\"angle_min_deg\"", "\"acvt_energy\""})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  // An implicit surface with an anisotropic tensor, and an exact count.
  const fs::path blob = scratch("blob.mesh"), bjson = scratch("blob.json");
  ASSERT_EQ(run("surfmesh --implicit 'x^2 + 2*y^2 + 4*z^2 - 1' --box -1.2,1.2,-1,1,-0.6,0.6 "
                "--metric-expr '100; 0; 0; 25; 0; 25' --vertices 700 --method lloyd --out " +
                    blob.string() + " --json " + bjson.string() + " --quiet",
                &err),
            0)
      << err;
  std::ifstream bin(bjson);
  const std::string btext((std::istreambuf_iterator<char>(bin)), std::istreambuf_iterator<char>());
  EXPECT_NE(btext.find("\"n_vertices\": 700"), std::string::npos) << btext.substr(0, 600);
  EXPECT_NE(btext.find("\"genus\": 0"), std::string::npos);
  // Its output is a closed surface the tetrahedral mesher takes.
  ASSERT_EQ(run("tetmesh " + out.string() + " --out " + scratch("torus.mesh").string() + " --quiet",
                &err),
            0)
      << err;
}

TEST(SurfMeshCommand, TorusSurfaceToSolidToPoissonSolve) {
  // examples/problems/torus-3d.prm: the solid torus bounded by surfmesh's
  // torus, meshed by tetmesh and solved under uniform refinement.
  const fs::path out = scratch("torus-solve");
  fs::remove_all(out);
  std::string err;
  ASSERT_EQ(run(std::string("solve ") + COADAPT_TESTS_DIR +
                    "/../examples/problems/torus-3d.prm --set Adaptation/cycles=2 --output " +
                    out.string() + " --quiet",
                &err),
            0)
      << err;
  std::ifstream in(out / "report.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("\"error_H1\":", text.find("\"rates\""));
  ASSERT_NE(at, std::string::npos) << text.substr(0, 400);
  const double rate = std::atof(text.c_str() + at + 11);
  EXPECT_LT(rate, -0.3);
  EXPECT_GT(rate, -0.45);
}

TEST(SurfMeshCommand, BadInputExitsOneNamesTheFaultAndWritesNothing) {
  const fs::path out = scratch("never.off");
  fs::remove(out);
  Surface open = test::sphere_surface({0, 0, 0}, 1, 1);
  open.triangles.pop_back();
  open.refs.pop_back();
  const fs::path open_file = scratch("open.off");
  write_surface(open, open_file.string());
  Surface pinched = test::sphere_surface({0, 0, 0}, 1, 1);
  pinched.triangles.push_back(pinched.triangles[0]);
  pinched.refs.push_back(1);
  const fs::path pinched_file = scratch("pinched.off");
  write_surface(pinched, pinched_file.string());
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{"--implicit 'x^2 + y^2 + z^2 + 1' --box -1,1,-1,1,-1,1 --size-expr 0.1", "no zero"},
        Case{"--implicit 'x^2 + y^2 + z^2 - 1.2' --box -1,1,-1,1,-1,1 --size-expr 0.1",
             "leaves the box"},
        Case{"--shape 'sphere(1)' --metric-expr '1;0;0;-1;0;1'", "not symmetric positive definite"},
        Case{"--shape 'sphere(1)' --size-expr '-0.1'", "must be > 0"},
        Case{"--shape 'cube(1)' --size-expr 0.1", "unknown shape"},
        Case{"--shape 'torus(0.3,1)' --size-expr 0.1", "must be smaller"},
        Case{pinched_file.string() + " --size-expr 0.1", "non-manifold"},
        Case{"--shape 'sphere(1)' --size-expr 0.1 --chordal 0.01", "exactly one of"},
        Case{"--shape 'sphere(1)' --size-expr 1e-5", "more than the limit"},
        Case{"--shape 'torus(1,0.3)' --size-expr 0.1 --vertices 4", "the mesh stops at"}}) {
    std::string err;
    EXPECT_EQ(run("surfmesh " + c.args + " --out " + out.string(), &err), 1) << c.args;
    EXPECT_NE(err.find(c.message), std::string::npos) << c.args << ": " << err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // An open surface is a geometry with a boundary; the tetrahedral mesher,
  // which needs a closed one, refuses it.
  std::string err;
  EXPECT_EQ(run("tetmesh " + open_file.string() + " --out " + scratch("never.mesh").string(), &err),
            1);
}

}  // namespace
}  // namespace coadapt
