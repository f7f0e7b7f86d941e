// The tetrahedral metric remesher: validity after every kind of operation,
// the unit-length and quality statistics on analytic metrics, kept
// boundaries and regions, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/volume_domain.hpp"

using namespace coadapt;

namespace {

/// A planar shock across x = ½: h_x from h0 at the plane to h1 far away.
MetricFunction3 shock(double h0, double h1) {
  return [=](const Point3& p) {
    const double hx = h0 + 2 * (h1 - h0) * std::abs(p[0] - 0.5);
    return Tensor3{1 / (hx * hx), 0, 0, 1 / (h1 * h1), 0, 1 / (h1 * h1)};
  };
}

}  // namespace

TEST(Remesh3, PlanarShockOnTheCube) {
  const VolumeMesh in = structured_box(5, 5, 5, {0, 1, 0, 1, 0, 1});
  Remesh3Report r;
  const MetricFunction3 m = shock(0.02, 0.2);
  const VolumeMesh out = remesh3(in, m, {}, &r);
  ASSERT_TRUE(out.check().ok) << out.check().message;
  EXPECT_NEAR(out.volume(), 1.0, 1e-12);
  EXPECT_GT(r.quality.unit_edge_fraction, 0.94);
  EXPECT_GT(r.quality.quality_mean, 0.7);
  EXPECT_GT(r.quality.quality_min, 0.05);
  // The count over the complexity's prediction: on so small a mesh the
  // boundary adds about a fifth (collapses bounded at √2 left 1.36).
  EXPECT_LT(out.n_vertices(), 1.3 * r.quality.expected_vertices);
  // The boundary: every marker kept, the faces of marker k on their plane.
  for (int f = 0; f < out.n_triangles(); ++f) {
    const int k = out.triangle_markers[f];
    ASSERT_GE(k, 1);
    ASSERT_LE(k, 6);
    const int axis = (k - 1) / 2;
    const double plane = (k - 1) % 2;
    for (const int v : out.triangles[f]) ASSERT_EQ(out.points[v][axis], plane) << f;
  }
}

// Two regions split by the plane x = ½ (an interface of marker 7): every
// tetrahedron keeps its region's side, the interface stays a surface of
// faces on the plane, and a rotated anisotropic metric is reached.
TEST(Remesh3, RegionsAndInterfacesAreKept) {
  VolumeMesh in = structured_box(6, 4, 4, {0, 1, 0, 1, 0, 1});
  for (int t = 0; t < in.n_tetrahedra(); ++t) {
    double cx = 0;
    for (const int v : in.tetrahedra[t]) cx += in.points[v][0] / 4;
    in.tetrahedron_regions[t] = cx < 0.5 ? 1 : 2;
  }
  // The interface faces: shared by tetrahedra of both regions.
  std::map<std::array<int, 3>, std::vector<int>> faces;
  for (int t = 0; t < in.n_tetrahedra(); ++t)
    for (int i = 0; i < 4; ++i) {
      std::array<int, 3> f{};
      int k = 0;
      for (int j = 0; j < 4; ++j)
        if (j != i) f[k++] = in.tetrahedra[t][j];
      std::sort(f.begin(), f.end());
      faces[f].push_back(t);
    }
  for (const auto& [f, ts] : faces)
    if (ts.size() == 2 && in.tetrahedron_regions[ts[0]] != in.tetrahedron_regions[ts[1]]) {
      in.triangles.push_back(f);
      in.triangle_markers.push_back(7);
    }
  ASSERT_TRUE(in.check().ok) << in.check().message;
  const MetricFunction3 rotated = [](const Point3& p) {
    const double c = std::cos(M_PI * p[1]), s = std::sin(M_PI * p[1]);
    const double l1 = 1 / (0.03 * 0.03), l2 = 1 / (0.15 * 0.15);
    return Tensor3{l1 * c * c + l2 * s * s, (l1 - l2) * c * s, 0, l1 * s * s + l2 * c * c, 0, l2};
  };
  Remesh3Report r;
  const VolumeMesh out = remesh3(in, rotated, {}, &r);
  ASSERT_TRUE(out.check().ok) << out.check().message;
  EXPECT_GT(r.quality.unit_edge_fraction, 0.91);
  EXPECT_GT(r.quality.quality_mean, 0.7);
  EXPECT_GT(out.n_vertices(), 3 * in.n_vertices());
  EXPECT_LT(out.n_vertices(), 1.45 * r.quality.expected_vertices);  // 1.52 at the √2 bound
  double volume[3] = {0, 0, 0};
  for (int t = 0; t < out.n_tetrahedra(); ++t) {
    const int region = out.tetrahedron_regions[t];
    ASSERT_TRUE(region == 1 || region == 2);
    const auto& T = out.tetrahedra[t];
    for (const int v : T) {
      const double x = out.points[v][0];
      ASSERT_TRUE(region == 1 ? x <= 0.5 : x >= 0.5) << "tet " << t << " crosses the interface";
    }
    const auto &a = out.points[T[0]], &b = out.points[T[1]], &c = out.points[T[2]],
               &d = out.points[T[3]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]},
                 w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    volume[region] += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                       u[2] * (v[0] * w[1] - v[1] * w[0])) /
                      6;
  }
  EXPECT_NEAR(volume[1], 0.5, 1e-12);
  EXPECT_NEAR(volume[2], 0.5, 1e-12);
  double interface_area = 0;
  for (int f = 0; f < out.n_triangles(); ++f) {
    if (out.triangle_markers[f] != 7) continue;
    const auto& F = out.triangles[f];
    for (const int v : F) ASSERT_EQ(out.points[v][0], 0.5);
    const auto &a = out.points[F[0]], &b = out.points[F[1]], &c = out.points[F[2]];
    interface_area += 0.5 * std::abs((b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]));
  }
  EXPECT_NEAR(interface_area, 1.0, 1e-12);
}

TEST(Remesh3, DeterministicAndRefusesBadMetrics) {
  const VolumeMesh in = structured_box(3, 3, 3, {0, 1, 0, 1, 0, 1});
  const MetricFunction3 m = shock(0.05, 0.3);
  const VolumeMesh a = remesh3(in, m), b = remesh3(in, m);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.tetrahedra, b.tetrahedra);
  EXPECT_EQ(a.triangles, b.triangles);
  const MetricFunction3 bad = [](const Point3& p) {
    return Tensor3{1, 0, 0, 1, 0, p[2] > 0.5 ? -1.0 : 1.0};
  };
  try {
    remesh3(in, bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not symmetric positive definite"), std::string::npos)
        << e.what();
  }
}

// Each operation alone: the mesh stays valid (exact orientation, manifold,
// the boundary covered) with only splits (a fine metric), only collapses (a
// coarse one) and the quality operations (the metric the mesh already has).
TEST(Remesh3, EveryKindOfOperationLeavesAValidMesh) {
  const VolumeMesh in = structured_box(4, 4, 4, {0, 1, 0, 1, 0, 1});
  for (const double h : {0.1, 2.0, 0.25}) {
    SCOPED_TRACE(h);
    Remesh3Report r;
    const VolumeMesh out = remesh3(
        in, [h](const Point3&) { return isotropic3(h); }, {}, &r);
    ASSERT_TRUE(out.check().ok) << out.check().message;
    EXPECT_NEAR(out.volume(), 1.0, 1e-12);
    if (h == 0.1) {
      EXPECT_GT(r.splits, 0);
    }
    if (h == 2.0) {
      EXPECT_GT(r.collapses, 0);
    }
    EXPECT_GT(r.quality.quality_min, 0.1);
  }
}

// The exact count: a target 5 % above or below what the metric gives is met
// exactly, by splits or collapses that leave a valid mesh with its boundary
// (the volume) and near-unit edges; a target beyond the tolerance is left
// alone.
TEST(Remesh3, ExactCountWithinTheTolerance) {
  const VolumeMesh in = structured_box(4, 4, 4, {0, 1, 0, 1, 0, 1});
  const MetricFunction3 m = shock(0.04, 0.2);
  Remesh3Report free_report;
  const int natural = remesh3(in, m, {}, &free_report).n_vertices();
  EXPECT_EQ(free_report.count_adjustment, 0);
  for (const double f : {1.05, 0.95}) {
    SCOPED_TRACE(f);
    Remesh3Options o;
    o.exact_vertices = static_cast<int>(std::lround(f * natural));
    o.exact_tolerance = 0.08;
    Remesh3Report r;
    const VolumeMesh out = remesh3(in, m, o, &r);
    ASSERT_TRUE(out.check().ok) << out.check().message;
    EXPECT_EQ(out.n_vertices(), o.exact_vertices);
    EXPECT_EQ(r.count_adjustment, o.exact_vertices - natural);
    EXPECT_NEAR(out.volume(), 1.0, 1e-12);
    EXPECT_GT(r.quality.unit_edge_fraction, 0.85);
    EXPECT_GT(r.quality.quality_min, 0.05);
  }
  Remesh3Options far;
  far.exact_vertices = 2 * natural;
  far.exact_tolerance = 0.08;
  Remesh3Report r;
  EXPECT_EQ(remesh3(in, m, far, &r).n_vertices(), natural);
  EXPECT_EQ(r.count_adjustment, 0);
}
