// The tetrahedral mesher: its predicates, the Delaunay kernel (empty
// spheres, co-spherical points, the star-shape correction), each flip, the
// surface readers and checks, and the meshes of the robustness cases,
// validated from the written file by an independent routine.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "mesh/tet_surfaces.hpp"
#include "tet_delaunay.hpp"
#include "tet_optimize.hpp"

namespace coadapt {
namespace {

namespace fs = std::filesystem;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 P(const Point3& p) { return K::Point_3(p[0], p[1], p[2]); }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "coadapt_test_tetmesh";
  fs::create_directories(d);
  return d / name;
}

TEST(TetPredicates, FilteredSignsEqualCgalsOnRandomAndNearDegenerateInput) {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(-1, 1);
  // Near-degenerate: points of a small grid (exactly coplanar and
  // co-spherical sets) and the same moved by a few ulps.
  std::vector<Point3> pool;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        pool.push_back({0.1 * i, 0.1 * j, 0.1 * k});
        pool.push_back({std::nextafter(0.1 * i, 1.0), 0.1 * j, std::nextafter(0.1 * k, -1.0)});
      }
  for (int n = 0; n < 60; ++n) pool.push_back({u(g), u(g), u(g)});
  std::uniform_int_distribution<int> pick(0, static_cast<int>(pool.size()) - 1);
  int zeros = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const Point3 &a = pool[pick(g)], &b = pool[pick(g)], &c = pool[pick(g)], &d = pool[pick(g)],
                 &e = pool[pick(g)];
    const int o = static_cast<int>(CGAL::orientation(P(a), P(b), P(c), P(d)));
    ASSERT_EQ(detail::orient_filtered(a, b, c, d), o);
    zeros += o == 0;
    if (o > 0) {
      ASSERT_EQ(detail::insphere_filtered(a, b, c, d, e),
                static_cast<int>(CGAL::side_of_oriented_sphere(P(a), P(b), P(c), P(d), P(e))))
          << "(" << a[0] << " " << a[1] << " " << a[2] << ") (" << b[0] << " " << b[1] << " "
          << b[2] << ") (" << c[0] << " " << c[1] << " " << c[2] << ") (" << d[0] << " " << d[1]
          << " " << d[2] << ") (" << e[0] << " " << e[1] << " " << e[2] << ")";
    }
  }
  EXPECT_GT(zeros, 100);  // the degenerate cases were exercised
}

TEST(TetDelaunay, RandomPointsHaveEmptyCircumspheres) {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Point3> pts(400);
  for (auto& p : pts) p = {u(g), u(g), u(g)};
  const VolumeMesh m = delaunay_tetrahedralization(pts);
  ASSERT_TRUE(m.check().ok) << m.check().message;
  for (const auto& t : m.tetrahedra)
    for (int v = 0; v < m.n_vertices(); ++v) {
      if (v == t[0] || v == t[1] || v == t[2] || v == t[3]) continue;
      ASSERT_NE(CGAL::side_of_oriented_sphere(P(m.points[t[0]]), P(m.points[t[1]]),
                                              P(m.points[t[2]]), P(m.points[t[3]]), P(m.points[v])),
                CGAL::ON_POSITIVE_SIDE);
    }
}

TEST(TetDelaunay, CoSphericalGridTerminatesAndTilesTheCube) {
  std::vector<Point3> pts;
  const int n = 7;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) pts.push_back({i / 6.0, j / 6.0, k / 6.0});
  pts.push_back({0.5, 0.5, 0.5});  // a duplicate is merged
  const VolumeMesh m = delaunay_tetrahedralization(pts);
  EXPECT_EQ(m.n_vertices(), n * n * n);
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_NEAR(m.volume(), 1.0, 1e-12);
}

TEST(TetDelaunay, StarShapeCorrectionRemovesTheTetrahedraThatHidePoint) {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(0, 1);
  detail::Delaunay3 dt({0, 0, 0}, {1, 1, 1});
  for (int i = 0; i < 60; ++i) dt.insert({u(g), u(g), u(g)});
  // A cavity that is not star-shaped: the true cavity of p and one more
  // tetrahedron behind it with a face p does not see.
  bool built = false;
  for (int trial = 0; trial < 50 && !built; ++trial) {
    const Point3 p{0.2 + 0.6 * u(g), 0.2 + 0.6 * u(g), 0.2 + 0.6 * u(g)};
    const int t = dt.locate(p, -1);
    std::vector<int> cav, bnd;
    ASSERT_TRUE(dt.cavity(p, t, cav, bnd));
    for (const int bf : bnd) {
      const int n = dt.tet(bf >> 2).n[bf & 3];
      if (n < 0) continue;
      const int w = n >> 2;
      std::vector<int> tets = cav, boundary;
      tets.push_back(w);
      for (const int c : tets)
        for (int f = 0; f < 4; ++f) {
          const int nb = dt.tet(c).n[f];
          if (nb < 0 || std::find(tets.begin(), tets.end(), nb >> 2) == tets.end())
            boundary.push_back(4 * c + f);
        }
      bool hidden = false;
      for (const int b : boundary) hidden |= dt.orient_face(b >> 2, b & 3, p) <= 0;
      if (!hidden) continue;
      ASSERT_TRUE(dt.make_star_shaped_for_test(p, t, tets, boundary));
      EXPECT_EQ(std::find(tets.begin(), tets.end(), w), tets.end());
      EXPECT_NE(std::find(tets.begin(), tets.end(), t), tets.end());
      for (const int b : boundary) EXPECT_GT(dt.orient_face(b >> 2, b & 3, p), 0);
      const int vp = dt.add_vertex(p);
      dt.fill_cavity(vp, tets, boundary);
      built = true;
      break;
    }
  }
  ASSERT_TRUE(built) << "no cavity could be made non-star-shaped";
  const VolumeMesh m = dt.to_volume_mesh();
  EXPECT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(m.n_vertices(), 61);
}

detail::SliverGuards no_guards() {
  detail::SliverGuards g;
  g.constraint_face = [](int, int) { return false; };
  g.segment = [](int, int) { return false; };
  g.movable = [](int) { return true; };
  return g;
}

/// Tags the real tetrahedra 1 and those of the super-tetrahedron 0, as the
/// mesher's regions would.
void tag_real_tets(detail::Delaunay3& dt) {
  for (int t = 0; t < static_cast<int>(dt.tets().size()); ++t)
    if (dt.alive(t)) dt.set_tag(t, dt.has_super_vertex(t) ? 0 : 1);
}

TEST(TetFlips, TwoThreeAndThreeTwoAreInversesAndKeepTheVolume) {
  detail::Delaunay3 dt({-1, -1, -1}, {1, 1, 2});
  // Two tetrahedra on the triangle (a, b, c); the edge (d, e) crosses it.
  for (const Point3& p :
       std::vector<Point3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3, 0.3, 1}, {0.3, 0.3, -1}})
    dt.insert(p);
  tag_real_tets(dt);
  const double v0 = dt.to_volume_mesh().volume();
  const auto g = no_guards();
  // Find the face shared by the two real tetrahedra.
  int flipped = 0;
  for (int t = 0; t < static_cast<int>(dt.tets().size()) && !flipped; ++t) {
    if (!dt.alive(t) || dt.tag(t) != 1) continue;
    for (int i = 0; i < 4 && !flipped; ++i) flipped = detail::flip23(dt, t, i, g, true);
  }
  ASSERT_TRUE(flipped);
  VolumeMesh m = dt.to_volume_mesh();
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(m.n_tetrahedra(), 3);
  EXPECT_NEAR(m.volume(), v0, 1e-14);
  // The new edge joins the two apices (ids 7 and 8 in the kernel).
  ASSERT_TRUE(detail::flip32(dt, 7, 8, g, true));
  m = dt.to_volume_mesh();
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(m.n_tetrahedra(), 2);
  EXPECT_NEAR(m.volume(), v0, 1e-14);
}

TEST(TetFlips, FourFourTurnsTheOctahedronsDiagonal) {
  detail::Delaunay3 dt({-1, -1, -1}, {1, 1, 1});
  for (const Point3& p :
       std::vector<Point3>{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}})
    dt.insert(p);
  tag_real_tets(dt);
  VolumeMesh m = dt.to_volume_mesh();
  ASSERT_EQ(m.n_tetrahedra(), 4);
  // The diagonal the four tetrahedra share.
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : m.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) ++count[std::minmax(t[i], t[j])];
  std::pair<int, int> diag{-1, -1};
  for (const auto& [e, c] : count)
    if (c == 4) diag = e;
  ASSERT_GE(diag.first, 0);
  ASSERT_TRUE(detail::flip44(dt, diag.first + 4, diag.second + 4, no_guards(), true));
  m = dt.to_volume_mesh();
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(m.n_tetrahedra(), 4);
  EXPECT_NEAR(m.volume(), 4.0 / 3.0, 1e-14);
  count.clear();
  for (const auto& t : m.tetrahedra)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) ++count[std::minmax(t[i], t[j])];
  EXPECT_EQ(count[diag], 0);  // the old diagonal is gone
}

TEST(TetFlips, AFlipThatWouldInvertIsRefused) {
  detail::Delaunay3 dt({-1, -1, -1}, {2, 2, 2});
  // The edge (d, e) passes outside the triangle (a, b, c): 2-3 invalid.
  for (const Point3& p :
       std::vector<Point3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1.5, 1.5, 1}, {1.5, 1.5, -1}})
    dt.insert(p);
  tag_real_tets(dt);
  const auto g = no_guards();
  const int before = dt.to_volume_mesh().n_tetrahedra();
  int tried = 0;
  for (int t = 0; t < static_cast<int>(dt.tets().size()); ++t) {
    if (!dt.alive(t) || dt.tag(t) != 1) continue;
    const auto& v = dt.tet(t).v;
    for (int i = 0; i < 4; ++i) {
      const int n = dt.tet(t).n[i];
      if (n < 0 || dt.tag(n >> 2) != 1) continue;
      // Only the face (0, 1, 2) + 4 (ids 4, 5, 6) is tried: d, e are 7, 8.
      int on = 0;
      for (int k = 0; k < 3; ++k)
        on += v[detail::kTetFace[i][k]] >= 4 && v[detail::kTetFace[i][k]] <= 6;
      if (on != 3) continue;
      ++tried;
      EXPECT_FALSE(detail::flip23(dt, t, i, g, true));
    }
  }
  EXPECT_GT(tried, 0);
  EXPECT_EQ(dt.to_volume_mesh().n_tetrahedra(), before);
  EXPECT_TRUE(dt.to_volume_mesh().check().ok);
}

TEST(Surface, FilesRoundTripInEveryFormat) {
  const Surface s = test::sphere_surface({0, 0, 0}, 1, 1);
  for (const char* ext : {".off", ".stl", ".mesh"}) {
    const fs::path p = scratch(std::string("round") + ext);
    write_surface(s, p.string());
    const Surface r = read_surface(p.string());
    EXPECT_EQ(r.points.size(), s.points.size()) << ext;
    EXPECT_EQ(r.triangles.size(), s.triangles.size()) << ext;
    EXPECT_NO_THROW(check_surface(r, ext));
  }
  // Binary STL: 80-byte header, count, 50 bytes per facet.
  const fs::path bin = scratch("round-binary.stl");
  {
    std::ofstream o(bin, std::ios::binary);
    char header[80] = {};
    o.write(header, 80);
    const std::uint32_t n = static_cast<std::uint32_t>(s.triangles.size());
    o.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : s.triangles) {
      float rec[12] = {};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) rec[3 + 3 * k + c] = static_cast<float>(s.points[t[k]][c]);
      o.write(reinterpret_cast<const char*>(rec), 48);
      const std::uint16_t attr = 0;
      o.write(reinterpret_cast<const char*>(&attr), 2);
    }
  }
  const Surface r = read_surface(bin.string());
  EXPECT_EQ(r.points.size(), s.points.size());
  EXPECT_EQ(r.triangles.size(), s.triangles.size());
}

void expect_bad(const Surface& s, const std::string& fragment) {
  try {
    check_surface(s, "case");
    ADD_FAILURE() << "accepted a surface that should fail with '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Surface, BadSurfacesAreNamedWithTheirFault) {
  const Surface good = test::sphere_surface({0, 0, 0}, 1, 1);
  Surface open = good;
  open.triangles.pop_back();
  open.refs.pop_back();
  expect_bad(open, "is not closed: edge");
  Surface degenerate = good;
  degenerate.points.push_back({2, 0, 0});
  degenerate.points.push_back({3, 0, 0});
  degenerate.points.push_back({4, 0, 0});
  degenerate.triangles.push_back({static_cast<int>(good.points.size()),
                                  static_cast<int>(good.points.size()) + 1,
                                  static_cast<int>(good.points.size()) + 2});
  degenerate.refs.push_back(1);
  expect_bad(degenerate, "is degenerate");
  Surface dup = good;
  test::append(dup, test::sphere_surface({0, 0, 0}, 1, 1));
  expect_bad(dup, "are at the same point");
  Surface crossing = good;
  test::append(crossing, test::sphere_surface({0.7, 0.1, 0.05}, 1, 1));
  expect_bad(crossing, "intersects itself");
  // Three triangles on one edge: two tetrahedra glued along an edge's fan.
  Surface fan = test::sphere_surface({0, 0, 0}, 1, 0);
  const auto t0 = fan.triangles[0];
  fan.points.push_back({5, 5, 5});
  fan.triangles.push_back({t0[0], t0[1], static_cast<int>(fan.points.size()) - 1});
  fan.refs.push_back(1);
  expect_bad(fan, "not manifold");
}

struct Meshed {
  VolumeMesh mesh;
  TetMeshReport report;
};

/// Meshes `s`, writes the mesh, reads it back and validates the file's
/// mesh against the surface (independently of the mesher's structures).
Meshed mesh_and_validate(const Surface& s, TetMeshOptions o, const std::string& name) {
  Meshed r;
  const VolumeMesh m = tetmesh(s, o, &r.report);
  const fs::path file = scratch(name + ".mesh");
  write_volume_mesh(m, file.string());
  r.mesh = read_volume_mesh(file.string());
  const MeshCheck c = check_tetmesh(r.mesh, s, o.recovery);
  EXPECT_TRUE(c.ok) << name << ": " << c.message;
  return r;
}

TetMeshOptions sized(double h) {
  TetMeshOptions o;
  o.size = [h](const Point3&) { return h; };
  return o;
}

TEST(TetMesh, SphereAndCubeMeetTheQualityTargets) {
  for (const auto& [name, s] : std::vector<std::pair<std::string, Surface>>{
           {"sphere", test::sphere_surface({0, 0, 0}, 1, 3)},
           {"cube-grid", test::box_surface({0, 0, 0}, {1, 1, 1}, 8)}}) {
    // The default: Lloyd until the mean ratio's mean reaches 0.845 (before
    // the sliver removal), 8 iterations at most.
    const TetMeshOptions o = sized(0.08);
    const auto r = mesh_and_validate(s, o, name);
    const auto& q = r.report.quality;
    EXPECT_GE(q.dihedral_min, 15) << name;
    EXPECT_LE(q.dihedral_max, 160) << name;
    EXPECT_GE(q.mean_ratio_mean, 0.85) << name;
    EXPECT_GE(r.report.size_share, 0.9) << name;
    EXPECT_EQ(r.report.regions, 1);
    EXPECT_EQ(r.report.steiner_interior, 0);  // conforming recovery adds only surface points
    // The CVDT energy falls.
    for (std::size_t k = 1; k < r.report.cvdt_energy.size(); ++k)
      EXPECT_LE(r.report.cvdt_energy[k], r.report.cvdt_energy[k - 1] * (1 + 1e-3)) << name << k;
    // It stopped at the first iteration that reached the target, or ran
    // them all.
    const auto& mr = r.report.cvdt_mean_ratio;
    ASSERT_EQ(static_cast<int>(mr.size()), r.report.cvdt_iterations) << name;
    for (std::size_t k = 0; k + 1 < mr.size(); ++k) EXPECT_LT(mr[k], o.cvdt_mean_ratio) << name;
    EXPECT_TRUE(mr.back() >= o.cvdt_mean_ratio || r.report.cvdt_iterations == o.cvdt_iterations);
  }
}

TEST(TetMesh, CvdtRunsEveryIterationWithoutATarget) {
  TetMeshOptions o = sized(0.15);
  o.cvdt_iterations = 5;
  o.cvdt_mean_ratio = 0;
  TetMeshReport r;
  tetmesh(test::sphere_surface({0, 0, 0}, 1, 2), o, &r);
  EXPECT_EQ(r.cvdt_iterations, 5);
  EXPECT_EQ(r.cvdt_energy.size(), 5u);
  // The mean quality rises over the iterations.
  EXPECT_GT(r.cvdt_mean_ratio.back(), r.cvdt_mean_ratio.front());
}

TEST(TetMesh, SliversOfAFlatFaceDoNotCapTheQuality) {
  // A cube whose faces are fans around a point 10^-4 from an edge, as CAD
  // exports leave them: coplanar triangles of one reference merge into one
  // facet, so their thin triangles are no constraint.
  Surface s;
  const Point3 lo{0, 0, 0}, hi{1, 1, 1};
  const Surface box = test::box_surface(lo, hi, 1);
  s.points = box.points;
  for (std::size_t t = 0; t < box.triangles.size(); t += 2) {
    // The face's quad (p00, p10, p11, p01) from its two triangles.
    const auto& A = box.triangles[t];
    const auto& B = box.triangles[t + 1];
    const int p00 = A[0], p11 = A[2] == B[1] ? A[2] : A[1], pa = A[2] == B[1] ? A[1] : A[2],
              pb = B[2] == p11 ? B[1] : B[2];
    // A point near the edge (p00, pa), the fan around it.
    const Point3 &x = s.points[p00], &y = s.points[pa];
    const Point3& z = s.points[p11];
    Point3 q;
    for (int k = 0; k < 3; ++k) q[k] = 0.5 * (x[k] + y[k]) + 1e-4 * (z[k] - y[k]);
    const int c = static_cast<int>(s.points.size());
    s.points.push_back(q);
    for (const auto& [u, v] :
         std::vector<std::pair<int, int>>{{p00, pa}, {pa, p11}, {p11, pb}, {pb, p00}}) {
      // Keep the face's orientation: (u, v) runs as in the quad's triangles.
      s.triangles.push_back({u, v, c});
      s.refs.push_back(box.refs[t]);
    }
  }
  ASSERT_NO_THROW(check_surface(s, "fan cube"));
  TetMeshOptions o = sized(0.1);
  const auto r = mesh_and_validate(s, o, "fan-cube");
  EXPECT_EQ(r.report.facets, 6);
  EXPECT_GE(r.report.quality.dihedral_min, 15);
}

TEST(TetMesh, RegionsFromNestingSeedsAndHoles) {
  Surface nested = test::sphere_surface({0, 0, 0}, 1, 2, 1);
  test::append(nested, test::sphere_surface({0, 0, 0}, 0.5, 2, 2));
  auto r = mesh_and_validate(nested, sized(0.2), "nested");
  EXPECT_EQ(r.report.regions, 2);
  std::set<int> regions(r.mesh.tetrahedron_regions.begin(), r.mesh.tetrahedron_regions.end());
  EXPECT_EQ(regions, (std::set<int>{1, 2}));
  TetMeshOptions o = sized(0.2);
  o.holes = {{0, 0, 0}};
  r.report = {};
  const VolumeMesh holed = tetmesh(nested, o, &r.report);
  EXPECT_EQ(r.report.regions, 1);
  EXPECT_NEAR(
      holed.volume(),
      r.mesh.volume() -
          [&] {
            double v = 0;
            for (int t = 0; t < r.mesh.n_tetrahedra(); ++t)
              if (r.mesh.tetrahedron_regions[t] == 2) {
                VolumeMesh one;
                one.points = r.mesh.points;
                one.tetrahedra = {r.mesh.tetrahedra[t]};
                v += one.volume();
              }
            return v;
          }(),
      1e-9);
  o.holes.clear();
  o.region_seeds = {{{0, 0, 0}, 7}, {{0.75, 0, 0}, 3}};
  const VolumeMesh seeded = tetmesh(nested, o);
  std::set<int> refs(seeded.tetrahedron_regions.begin(), seeded.tetrahedron_regions.end());
  EXPECT_EQ(refs, (std::set<int>{3, 7}));
}

TEST(TetMesh, CubeWithEightInclusionsHasNineRegions) {
  const auto r = mesh_and_validate(test::cube_with_inclusions(), sized(0.08), "inclusions");
  EXPECT_EQ(r.report.regions, 9);
  EXPECT_GT(r.report.quality.dihedral_min, 5);
}

TEST(TetMesh, HardInputsCompleteValid) {
  // Schönhardt's prism, Chazelle-type notches, a thin slab, a torus: each
  // completes with a valid mesh whose boundary is the input surface.
  mesh_and_validate(test::schoenhardt_surface(), TetMeshOptions{}, "schoenhardt");
  for (const int n : {4, 8})
    mesh_and_validate(test::chazelle_surface(n), TetMeshOptions{}, "chazelle");
  mesh_and_validate(test::box_surface({0, 0, 0}, {1, 1, 0.004}, 1), TetMeshOptions{}, "slab");
  const auto torus = mesh_and_validate(test::torus_surface(1, 0.3, 48, 16), sized(0.1), "torus");
  EXPECT_GT(torus.report.quality.dihedral_min, 5);
  EXPECT_GE(torus.report.quality.mean_ratio_mean, 0.75);
}

TEST(TetMesh, FlatTetrahedraNearASmallFeatureDoNotCascade) {
  // Found by fuzz_surface: a twisted prism whose flat tetrahedra, split by
  // their circumcentres, made flatter ones without end at h = 0.6.
  const Surface s = read_surface(std::string(COADAPT_TESTS_DIR) + "/data/flat-cascade.off");
  mesh_and_validate(s, sized(0.6), "flat-cascade");
}

TEST(TetMesh, DeterministicAndRecoveryOnlyMode) {
  const Surface s = test::sphere_surface({0, 0, 0}, 1, 2);
  const VolumeMesh a = tetmesh(s, sized(0.2)), b = tetmesh(s, sized(0.2));
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.tetrahedra, b.tetrahedra);
  TetMeshOptions o;
  o.refine = false;
  o.cvdt_iterations = 0;
  TetMeshReport r;
  const VolumeMesh m = tetmesh(s, o, &r);
  EXPECT_EQ(m.n_vertices(), static_cast<int>(s.points.size()) + r.steiner_surface);
  EXPECT_TRUE(check_tetmesh(m, s, Recovery::Conforming).ok);
}

TEST(TetMeshConstrained, SchoenhardtsPrismGetsOneInteriorPointAndNoneOnItsSurface) {
  // The twisted prism cannot be tetrahedralized with its own six vertices:
  // the conforming stage puts points on its faces, which are split off into
  // the interior, and those not needed are collapsed: one remains.
  TetMeshOptions o;
  o.recovery = Recovery::Constrained;
  o.refine = false;
  o.cvdt_iterations = 0;
  const Surface s = test::schoenhardt_surface();
  const auto r = mesh_and_validate(s, o, "schoenhardt-constrained");
  EXPECT_GT(r.report.steiner_conforming, 0);
  EXPECT_EQ(r.report.steiner_surface, 0);
  EXPECT_EQ(r.report.steiner_interior, 1);
  EXPECT_EQ(r.mesh.n_vertices(), static_cast<int>(s.points.size()) + 1);
  EXPECT_EQ(r.mesh.n_triangles(), static_cast<int>(s.triangles.size()));
  EXPECT_GT(r.report.quality.dihedral_min, 1);
}

TEST(TetMeshConstrained, EveryInputTriangleStaysOneFace) {
  // check_tetmesh(Constrained) recomputes from the written file that the
  // boundary is exactly the input triangles and every tetrahedron positive.
  TetMeshOptions o = sized(0.25);
  o.recovery = Recovery::Constrained;
  const auto sphere = mesh_and_validate(test::sphere_surface({0, 0, 0}, 1, 2), o, "sphere-kept");
  EXPECT_EQ(sphere.report.steiner_surface, 0);
  EXPECT_GE(sphere.report.quality.dihedral_min, 15);
  // The input triangles stay as they are (conforming mode refines them to
  // the size), so a small mesh's mean is held down by its surface layer.
  EXPECT_GE(sphere.report.quality.mean_ratio_mean, 0.78);
  o.size = nullptr;  // the input's edge lengths
  const auto torus = mesh_and_validate(test::torus_surface(1, 0.3, 48, 16), o, "torus-kept");
  EXPECT_GT(torus.report.steiner_conforming, 0);  // the curved surface's recovery needed points
  EXPECT_GE(torus.report.quality.dihedral_min, 15);
  mesh_and_validate(test::chazelle_surface(4), o, "chazelle-kept");
  mesh_and_validate(test::box_surface({0, 0, 0}, {1, 1, 0.004}, 1), o, "slab-kept");
  Surface nested = test::sphere_surface({0, 0, 0}, 1, 2);
  test::append(nested, test::sphere_surface({0, 0, 0}, 0.5, 2, 2));
  const auto two = mesh_and_validate(nested, o, "nested-kept");
  EXPECT_EQ(two.report.regions, 2);
  const auto nine = mesh_and_validate(test::cube_with_inclusions(), o, "inclusions-kept");
  EXPECT_EQ(nine.report.regions, 9);
}

TEST(TetMeshConstrained, Deterministic) {
  TetMeshOptions o;
  o.recovery = Recovery::Constrained;
  const Surface s = test::torus_surface(1, 0.3, 32, 12);
  const VolumeMesh a = tetmesh(s, o), b = tetmesh(s, o);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.tetrahedra, b.tetrahedra);
}

int run(const std::string& args, std::string* err = nullptr) {
  const fs::path e = scratch("stderr.txt");
  const int rc = std::system(
      (std::string(COADAPT_BINARY) + " " + args + " 2> " + e.string() + " > /dev/null").c_str());
  if (err) {
    std::ifstream in(e);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  return WEXITSTATUS(rc);
}

TEST(TetMeshCommand, MeshesReportsAndMeasures) {
  const fs::path out = scratch("cli.mesh"), json = scratch("cli.json"), qjson = scratch("q.json");
  fs::remove(out);
  ASSERT_EQ(
      run(std::string("tetmesh ") + COADAPT_TESTS_DIR + "/../examples/surfaces/sphere.mesh --out " +
          out.string() + " --json " + json.string() + " --size-expr '0.15 + 0.05 * x' --quiet"),
      0);
  ASSERT_TRUE(fs::exists(out));
  std::ifstream in(json);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* key : {"\"steiner_points\"", "\"dihedral_min_deg\"", "\"mean_ratio_mean\"",
                          "\"times\"", "\"edges_within_size\"", "\"cvdt\""})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  ASSERT_EQ(run("quality --mesh " + out.string() + " --json " + qjson.string()), 0);
  std::ifstream qin(qjson);
  const std::string qtext((std::istreambuf_iterator<char>(qin)), std::istreambuf_iterator<char>());
  EXPECT_NE(qtext.find("\"radius_ratio_min\""), std::string::npos);
  ASSERT_EQ(run(std::string("tetmesh ") + COADAPT_TESTS_DIR +
                "/../examples/surfaces/schoenhardt.off --recovery constrained --out " +
                out.string() + " --json " + json.string() + " --quiet"),
            0);
  std::ifstream cin(json);
  const std::string ctext((std::istreambuf_iterator<char>(cin)), std::istreambuf_iterator<char>());
  EXPECT_NE(ctext.find("\"moved_off_surface\""), std::string::npos) << ctext;
}

TEST(TetMeshCommand, BadInputExitsOneAndWritesNothing) {
  const fs::path bad = scratch("open.off"), out = scratch("never.mesh");
  Surface open = test::sphere_surface({0, 0, 0}, 1, 1);
  open.triangles.pop_back();
  open.refs.pop_back();
  write_surface(open, bad.string());
  fs::remove(out);
  std::string err;
  EXPECT_EQ(run("tetmesh " + bad.string() + " --out " + out.string(), &err), 1);
  EXPECT_NE(err.find("not closed"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(run(std::string("tetmesh ") + COADAPT_TESTS_DIR +
                    "/../examples/surfaces/sphere.mesh --out " + out.string() + " --size-expr '-1'",
                &err),
            1);
  EXPECT_NE(err.find("must be positive"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace coadapt
