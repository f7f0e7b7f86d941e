// The remesher and the ACVT optimisation on the analytic metrics of
// docs/benchmarks.md: validity, counts as ranges, quality, boundaries, energy.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "mesh_test_fields.hpp"
#include "test_util.hpp"

using namespace coadapt;
using coadapt::test::circle;
using coadapt::test::largest_interior_offdiagonal;
using coadapt::test::linear2d;

namespace {

double exact_expected_vertices(const MetricField& f, const Mesh& domain_mesh) {
  Mesh fine = domain_mesh;
  while (fine.n_triangles() < 100000) fine = refine_uniform(fine);
  return expected_vertices(complexity(fine, sample(f, fine)));
}

}  // namespace

// A constant metric on a structured start: midpoint splits alone stop at
// right triangles with legs ≈ 0.8 (16,641 vertices, quality 0.866, every
// edge in the unit range), which flips, smoothing and ACVT leave as they
// are; the coarsening rounds must bring it to an equilateral unit mesh of
// 2C/√3 + L_∂/2 vertices (11,547 + 200 at h = 0.01 in the unit square).
TEST(Remesh, ConstantMetricOnAStructuredStartGivesTheExpectedCount) {
  const Mesh input = structured_rectangle(4, 4);
  const AnalyticMetric field([](const Point2&) { return Tensor2{1e4, 0, 1e4}; });
  const Mesh m = remesh(input, field, {});
  ASSERT_TRUE(m.check().ok) << m.check().message;
  const Metric on_input = sample(field, input);
  const double with_boundary = expected_vertices_with_boundary(input, on_input);
  EXPECT_NEAR(with_boundary, 2 / (std::sqrt(3.0) * 1e-4) + 200, 1e-6);
  EXPECT_GE(m.n_vertices(), 0.97 * with_boundary);
  EXPECT_LE(m.n_vertices(), 1.05 * with_boundary);
  const auto q = measure(m, sample(field, m));
  EXPECT_GE(q.quality_mean, 0.95);
  EXPECT_GE(q.unit_edge_fraction, 0.99);
  EXPECT_EQ(q.inverted, 0);
}

// The same below the coarsening rounds' 400 vertices: the dense structured
// configuration (quality 0.866, up to +25 % at h = 0.15) is collapsed to the
// expected count directly; the clean-up after the ACVT may add a few back.
TEST(Remesh, SmallConstantMetricMeshIsNotLeftDense) {
  for (const double h : {0.2, 0.15, 0.1, 0.07}) {
    const Mesh input = structured_rectangle(4, 4);
    const AnalyticMetric field([h](const Point2&) { return isotropic(h); });
    const Mesh m = remesh(input, field, {});
    ASSERT_TRUE(m.check().ok) << m.check().message;
    const double expected = expected_vertices_with_boundary(input, sample(field, input));
    EXPECT_LE(m.n_vertices(), 1.08 * expected) << "h = " << h;
    EXPECT_GE(m.n_vertices(), 0.95 * expected) << "h = " << h;
    const auto q = measure(m, sample(field, m));
    EXPECT_GE(q.quality_mean, 0.93) << "h = " << h;
    EXPECT_GE(q.unit_edge_fraction, 0.95) << "h = " << h;
    EXPECT_EQ(q.inverted, 0);
  }
}

TEST(Remesh, Linear2dFromStructuredMesh) {
  const Mesh input = structured_rectangle(20, 20);
  const auto field = linear2d(1.5e-3, 0.025);
  RemeshReport r;
  const Mesh m = remesh(input, field, {}, &r);
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_EQ(r.status, RemeshStatus::Converged) << r.message;
  const auto q = measure(m, sample(field, m));
  const double expected = exact_expected_vertices(field, input);
  EXPECT_GE(q.n_vertices, 0.95 * expected);
  EXPECT_LE(q.n_vertices, 1.08 * expected);
  EXPECT_GE(q.unit_edge_fraction, 0.975);
  EXPECT_GE(q.quality_mean, 0.955);
  EXPECT_GE(q.quality_min, 0.4);
  EXPECT_EQ(q.inverted, 0);
  // Boundary preserved: the area, the corners, the markers and their lines.
  EXPECT_NEAR(m.area(), 1.0, 1e-12);
  EXPECT_EQ(std::set<int>(m.edge_markers.begin(), m.edge_markers.end()),
            (std::set<int>{1, 2, 3, 4}));
  std::set<std::pair<double, double>> corners;
  for (int v = 0; v < m.n_vertices(); ++v) {
    const auto& p = m.points[v];
    if (m.vertex_kinds[v] == VertexKind::Corner) corners.insert({p[0], p[1]});
    if (m.vertex_kinds[v] != VertexKind::Boundary) continue;
    switch (m.vertex_markers[v]) {
      case 1:
        ASSERT_EQ(p[1], 0.0);
        break;
      case 2:
        ASSERT_EQ(p[0], 1.0);
        break;
      case 3:
        ASSERT_EQ(p[1], 1.0);
        break;
      case 4:
        ASSERT_EQ(p[0], 0.0);
        break;
      default:
        FAIL() << "marker " << m.vertex_markers[v];
    }
  }
  EXPECT_EQ(corners, (std::set<std::pair<double, double>>{{0, 0}, {1, 0}, {1, 1}, {0, 1}}));
}

TEST(Remesh, CircleOnLshapeWithHoleAndRegions) {
  // A non-convex domain with a re-entrant corner, a hole and an interface.
  Domain d = Domain::lshape();
  const Mesh input = triangulate(d, {0.25});
  const auto field = circle(3e-3, 0.05);
  const Mesh m = remesh(input, field);
  ASSERT_TRUE(m.check().ok) << m.check().message;
  const auto q = measure(m, sample(field, m));
  EXPECT_NEAR(m.area(), 3.0, 1e-12);
  EXPECT_GE(q.unit_edge_fraction, 0.97);
  EXPECT_GE(q.quality_mean, 0.94);
  EXPECT_GE(q.quality_min, 0.3);
  EXPECT_EQ(std::set<int>(m.edge_markers.begin(), m.edge_markers.end()),
            (std::set<int>{1, 2, 3, 4, 5, 6}));

  const Mesh h = triangulate(Domain::rectangle_with_hole(0, 1, 0, 1, 0.3, 0.6, 0.3, 0.6), {0.2});
  const auto iso = AnalyticMetric([](const Point2& p) { return isotropic(0.01 + 0.05 * p[0]); });
  const Mesh mh = remesh(h, iso);
  ASSERT_TRUE(mh.check().ok);
  EXPECT_NEAR(mh.area(), 1 - 0.09, 1e-12);
  EXPECT_GE(measure(mh, sample(iso, mh)).quality_mean, 0.95);
}

TEST(Remesh, SameInputGivesTheSameMesh) {
  const Mesh input = structured_rectangle(10, 10);
  const auto field = circle(5e-3, 0.05);
  const Mesh a = remesh(input, field), b = remesh(input, field);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.edges, b.edges);
}

// A target count (docs/benchmarks.md: "exactly the requested count when a target
// complexity is given"): within 5 % the remesher splits or collapses to it
// before the optimisation, which spreads the change; the unit-mesh targets
// still hold, markers and corners survive, the result is deterministic.
TEST(Remesh, ExactVertexCount) {
  const Mesh input = structured_rectangle(10, 10);
  const auto field = circle(1.5e-3, 0.025);
  RemeshReport free_report;
  const Mesh free = remesh(input, field, {}, &free_report);
  const int n0 = free.n_vertices();
  for (const double f : {0.96, 0.99, 1.01, 1.04}) {
    RemeshOptions o;
    o.exact_vertices = static_cast<int>(std::lround(f * n0));
    RemeshReport r;
    const Mesh m = remesh(input, field, o, &r);
    ASSERT_TRUE(m.check().ok) << m.check().message;
    EXPECT_EQ(m.n_vertices(), o.exact_vertices) << "factor " << f;
    EXPECT_EQ(r.status, RemeshStatus::Converged) << r.message;
    EXPECT_NE(r.count_adjustment, 0);
    EXPECT_EQ(f > 1, r.count_adjustment > 0);
    const auto q = measure(m, sample(field, m));
    EXPECT_GE(q.unit_edge_fraction, 0.99) << "factor " << f;
    EXPECT_GE(q.quality_mean, 0.96) << "factor " << f;
    EXPECT_GE(q.quality_min, 0.4) << "factor " << f;
    EXPECT_EQ(q.inverted, 0);
    EXPECT_NEAR(m.area(), 1.0, 1e-12);
    EXPECT_EQ(std::set<int>(m.edge_markers.begin(), m.edge_markers.end()),
              (std::set<int>{1, 2, 3, 4}));
    if (f == 1.04) {
      const Mesh again = remesh(input, field, o);
      EXPECT_EQ(again.points, m.points);
      EXPECT_EQ(again.triangles, m.triangles);
    }
  }
  // Beyond the tolerance the count is left alone (the caller rescales).
  RemeshOptions far;
  far.exact_vertices = static_cast<int>(1.2 * n0);
  RemeshReport r;
  EXPECT_EQ(remesh(input, field, far, &r).n_vertices(), n0);
  EXPECT_EQ(r.count_adjustment, 0);
}

// The same adjustment on any valid mesh, all the way to the count asked.
TEST(Remesh, MatchVertexCountOnAGivenMesh) {
  const Mesh input = structured_rectangle(10, 10);
  const auto field = linear2d(3e-3, 0.05);
  const Mesh base = remesh(input, field);
  for (const double f : {0.9, 1.1}) {
    Mesh m = base;
    const int target = static_cast<int>(std::lround(f * base.n_vertices()));
    RemeshReport r;
    EXPECT_EQ(match_vertex_count(m, field, target, {}, &r), target);
    ASSERT_TRUE(m.check().ok) << m.check().message;
    EXPECT_EQ(m.n_vertices(), target);
    EXPECT_EQ(r.count_adjustment, target - base.n_vertices());
    EXPECT_EQ(r.status, RemeshStatus::Converged);
    const auto q = measure(m, sample(field, m));
    EXPECT_EQ(q.inverted, 0);
    EXPECT_GE(q.quality_min, 0.3) << "factor " << f;
    EXPECT_GE(q.unit_edge_fraction, 0.9) << "factor " << f;
    EXPECT_NEAR(m.area(), 1.0, 1e-12);
  }
  Mesh tiny = base;
  EXPECT_THROW(match_vertex_count(tiny, field, 2), InputError);
  EXPECT_EQ(tiny.n_vertices(), base.n_vertices()) << "refused before any change";
}

TEST(Remesh, BackgroundMetricFromVertices) {
  // The same linear-2d metric given at the vertices of a fine background mesh.
  const Mesh bg = structured_rectangle(60, 60);
  const auto analytic = linear2d(3e-3, 0.04);
  const BackgroundMetric field(bg, sample(analytic, bg));
  const Mesh m = remesh(structured_rectangle(5, 5), field);
  ASSERT_TRUE(m.check().ok);
  const auto q = measure(m, sample(field, m));
  EXPECT_GE(q.unit_edge_fraction, 0.97);
  EXPECT_GE(q.quality_mean, 0.95);
}

TEST(Remesh, BadMetricIsRejectedWithThePoint) {
  const AnalyticMetric bad([](const Point2& p) {
    return p[0] > 0.5 ? Tensor2{1, 2, 1} : isotropic(0.1);
  });
  EXPECT_INPUT_ERROR(remesh(structured_rectangle(4, 4), bad), "is not symmetric positive definite");
  const AnalyticMetric nan([](const Point2&) { return Tensor2{NAN, 0, 1}; });
  EXPECT_INPUT_ERROR(remesh(structured_rectangle(4, 4), nan), "metric at (");
}

TEST(Remesh, DelaunayReconnectInKInverseMakesAnMMatrix) {
  // dmp-aniso's K = R(π/4) diag(1000, 1) R(π/4)ᵀ on a domain with a hole; an
  // isotropic unit mesh has many positive off-diagonal entries for this K.
  const Mesh input =
      triangulate(Domain::rectangle_with_hole(0, 1, 0, 1, 0.4, 0.6, 0.4, 0.6), {0.2});
  Mesh m = remesh(input, AnalyticMetric([](const Point2&) { return isotropic(0.02); }));
  const Tensor2 K{500.5, 499.5, 500.5};
  ASSERT_GT(largest_interior_offdiagonal(m, K), 0.1);
  const Mesh before = m;
  const long flips =
      delaunay_reconnect(m, AnalyticMetric([&](const Point2&) { return inverse(K); }));
  EXPECT_GT(flips, m.n_triangles() / 4);
  ASSERT_TRUE(m.check().ok) << m.check().message;
  EXPECT_LE(largest_interior_offdiagonal(m, K), 1e-12);
  // The vertices, the boundary and its markers are those of the input.
  EXPECT_EQ(m.points, before.points);
  EXPECT_EQ(m.vertex_kinds, before.vertex_kinds);
  EXPECT_EQ(m.n_triangles(), before.n_triangles());
  EXPECT_NEAR(m.area(), before.area(), 1e-12);
  auto marked = [](const Mesh& x) {
    std::set<std::tuple<int, int, int>> s;
    for (int e = 0; e < x.n_edges(); ++e)
      s.insert({std::min(x.edges[e][0], x.edges[e][1]), std::max(x.edges[e][0], x.edges[e][1]),
                x.edge_markers[e]});
    return s;
  };
  EXPECT_EQ(marked(m), marked(before));
  // A fixed point: Delaunay in K⁻¹ already.
  EXPECT_EQ(delaunay_reconnect(m, AnalyticMetric([&](const Point2&) { return inverse(K); })), 0);
  // Isotropic K: the isotropic unit mesh needs few flips, and keeps its quality.
  Mesh iso = before;
  delaunay_reconnect(iso, AnalyticMetric([](const Point2&) { return isotropic(1.0); }));
  EXPECT_LE(largest_interior_offdiagonal(iso, Tensor2{1, 0, 1}), 1e-12);
}

// Huang's measures: 1 for a mesh of triangles equilateral in the metric and
// of equal metric area; alignment grows with stretching in the metric,
// equidistribution with unequal shares; both are invariant under scaling
// the metric.
TEST(Measure, HuangAlignmentAndEquidistribution) {
  Mesh eq;
  eq.points = {{0, 0}, {1, 0}, {0.5, std::sqrt(3.0) / 2}, {1.5, std::sqrt(3.0) / 2}};
  eq.triangles = {{0, 1, 2}, {1, 3, 2}};
  const Metric identity{std::vector<Tensor2>(4, Tensor2{1, 0, 1})};
  const MetricMeshQuality q = measure(eq, identity);
  EXPECT_NEAR(q.alignment_max, 1, 1e-12);
  EXPECT_NEAR(q.alignment_l2, 1, 1e-12);
  EXPECT_NEAR(q.equidistribution_max, 1, 1e-12);
  EXPECT_NEAR(q.equidistribution_l2, 1, 1e-12);
  // Stretched 4x along x in the metric: an element of aspect 4 in it.
  const Metric stretched{std::vector<Tensor2>(4, Tensor2{16, 0, 1})};
  const MetricMeshQuality s = measure(eq, stretched);
  EXPECT_NEAR(s.alignment_max, (16 + 1) / (2 * 4.0), 1e-12);  // tr(FᵀMF)/(2 det F √det M), F = I
  EXPECT_NEAR(s.equidistribution_max, 1, 1e-12);
  const Metric scaled{std::vector<Tensor2>(4, Tensor2{1600, 0, 100})};
  EXPECT_NEAR(measure(eq, scaled).alignment_max, s.alignment_max, 1e-12);
  // Unequal metric areas: the second triangle twice the density.
  const Metric unequal{{Tensor2{1, 0, 1}, Tensor2{1, 0, 1}, Tensor2{1, 0, 1}, Tensor2{7, 0, 7}}};
  const MetricMeshQuality u = measure(eq, unequal);
  EXPECT_GT(u.equidistribution_max, 1.2);
  EXPECT_GT(u.equidistribution_l2, 1);
}
