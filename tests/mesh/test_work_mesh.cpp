// The remesher's local operations one kind at a time: the mesh is validated
// after each kind (exact orientation, conformity, closed marked boundary).
#include <gtest/gtest.h>

#include <random>

#include "coadapt/mesh/domain.hpp"
#include "test_util.hpp"
#include "voronoi_regions.hpp"
#include "work_mesh.hpp"

using namespace coadapt;
using detail::WorkMesh;

namespace {
Mesh lshape_mesh() { return triangulate(Domain::lshape(), {0.2}); }
void expect_valid(const WorkMesh& w, const char* after) {
  const Mesh m = w.to_mesh();
  const auto c = m.check();
  EXPECT_TRUE(c.ok) << "after " << after << ": " << c.message;
  EXPECT_NEAR(m.area(), 3.0, 1e-12) << after;
}
}  // namespace

TEST(WorkMesh, SplitEveryEdge) {
  const AnalyticMetric field([](const Point2&) { return isotropic(0.05); });
  WorkMesh w(lshape_mesh(), field);
  const int t0 = w.n_live_triangles();
  std::vector<std::pair<int, int>> edges;
  for (int t = 0; t < w.n_triangle_slots(); ++t)
    for (int i = 0; i < 3; ++i)
      if (w.nb[t][i] < 0 || w.nb[t][i] / 3 > t) edges.push_back({w.v[t][(i + 1) % 3], w.v[t][(i + 2) % 3]});
  long splits = 0;
  for (const auto& [a, b] : edges) {
    int t, i;
    if (w.find_edge(a, b, t, i)) splits += w.split(t, i);
  }
  EXPECT_EQ(splits, static_cast<long>(edges.size()));
  EXPECT_GT(w.n_live_triangles(), 3 * t0);
  expect_valid(w, "splits");
}

TEST(WorkMesh, CollapseManyVertices) {
  const AnalyticMetric field([](const Point2&) { return isotropic(1.0); });  // every edge is short
  WorkMesh w(refine_uniform(lshape_mesh()), field);
  const int v0 = w.n_live_vertices();
  std::vector<int> ball;
  long collapses = 0;
  for (int a = 0; a < w.n_vertex_slots(); ++a) {
    if (w.vdead[a]) continue;
    w.ball(a, ball);
    const int b = w.v[ball[0]][(w.local(ball[0], a) + 1) % 3];
    collapses += w.collapse(a, b, 10.0, 0.0) || w.collapse(b, a, 10.0, 0.0);
  }
  EXPECT_GT(collapses, v0 / 4);
  expect_valid(w, "collapses");
  // Corners never go.
  int corners = 0;
  for (int a = 0; a < w.n_vertex_slots(); ++a) corners += !w.vdead[a] && w.kind[a] == VertexKind::Corner;
  EXPECT_EQ(corners, 6);
}

TEST(WorkMesh, FlipsToAnotherMetric) {
  // Built isotropic, flipped to a strongly anisotropic metric.
  const AnalyticMetric field([](const Point2&) { return from_sizes(0.01, 0.2, 0.5); });
  WorkMesh w(refine_uniform(lshape_mesh()), field);
  const long flips = w.flip_sweeps(50);
  EXPECT_GT(flips, 100);
  expect_valid(w, "flips");
  EXPECT_LT(w.flip_sweeps(1), flips / 10);  // near the fixed point
}

TEST(WorkMesh, MovesNeverInvert) {
  const AnalyticMetric field([](const Point2&) { return isotropic(0.1); });
  WorkMesh w(refine_uniform(lshape_mesh()), field);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.05);
  std::vector<int> ball;
  long accepted = 0, tried = 0;
  for (int round = 0; round < 3; ++round)
    for (int a = 0; a < w.n_vertex_slots(); ++a) {
      if (w.kind[a] != VertexKind::Interior) continue;
      w.ball(a, ball);
      ++tried;
      accepted += w.move(a, {w.p[a][0] + n(rng), w.p[a][1] + n(rng)}, ball, -1);
    }
  EXPECT_GT(accepted, 0);
  EXPECT_LT(accepted, tried);  // some random moves would invert: refused
  expect_valid(w, "moves");
}

// The ACVT's closed-form regions of a triangle obtuse in M against the
// triangle clipped by the metric bisectors, on random anisotropic metrics
// (anisotropy up to 10⁴) and triangles obtuse at a random vertex; and the
// three regions partition the triangle.
TEST(VoronoiRegions, ObtuseClosedFormMatchesClipping) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), ang(0, 3.141592653589793);
  int tested = 0;
  for (int trial = 0; trial < 20000 && tested < 2000; ++trial) {
    const double th = ang(rng), l1 = std::pow(10.0, 2 * u(rng)), l2 = std::pow(10.0, 2 * u(rng));
    const double c = std::cos(th), s = std::sin(th);
    const Tensor2 M{l1 * c * c + l2 * s * s, (l1 - l2) * c * s, l1 * s * s + l2 * c * c};
    Point2 P[3];
    for (auto& p : P) p = {u(rng), u(rng)};
    const double area2 = (P[1][0] - P[0][0]) * (P[2][1] - P[0][1]) - (P[1][1] - P[0][1]) * (P[2][0] - P[0][0]);
    if (area2 < 1e-3) continue;  // positively oriented, not degenerate
    for (int o = 0; o < 3; ++o) {
      const Point2 &po = P[o], &pj = P[(o + 1) % 3], &pk = P[(o + 2) % 3];
      detail::RegionMoments r[3];
      if (!detail::obtuse_regions(po, pj, pk, M, r[0], r[1], r[2])) continue;
      ++tested;
      const Point2* z[3] = {&po, &pj, &pk};
      double sum = 0;
      for (int i = 0; i < 3; ++i) {
        const auto ref = detail::clipped_region(*z[i], *z[(i + 1) % 3], *z[(i + 2) % 3], M);
        const double scale = area2 * (1 + std::abs(M.m11) + std::abs(M.m22));
        EXPECT_NEAR(r[i].a2, ref.a2, 1e-9 * area2) << "trial " << trial << " vertex " << i;
        EXPECT_NEAR(r[i].sx6, ref.sx6, 1e-9 * area2 * 6) << "trial " << trial;
        EXPECT_NEAR(r[i].sy6, ref.sy6, 1e-9 * area2 * 6) << "trial " << trial;
        EXPECT_NEAR(r[i].energy24(M), ref.energy24(M), 1e-8 * scale * 24) << "trial " << trial;
        EXPECT_GE(r[i].a2, 0) << "trial " << trial;
        sum += r[i].a2;
      }
      EXPECT_NEAR(sum, area2, 1e-12 * area2);
    }
  }
  EXPECT_GT(tested, 1000);
}

// Not obtuse at the vertex asked: nothing is written, false.
TEST(VoronoiRegions, ObtuseClosedFormRefusesOtherTriangles) {
  detail::RegionMoments r[3];
  r[0].a2 = 42;
  // Right-angled at the origin in the identity metric (dᵀMd' = 0): not obtuse.
  EXPECT_FALSE(detail::obtuse_regions({0, 0}, {1, 0}, {0, 1}, Tensor2{}, r[0], r[1], r[2]));
  EXPECT_EQ(r[0].a2, 42);
  // Obtuse at the origin but negatively oriented.
  EXPECT_FALSE(detail::obtuse_regions({0, 0}, {-1, 0.2}, {1, 0.2}, Tensor2{}, r[0], r[1], r[2]));
  // Obtuse at the origin, positively oriented; the same triangle in a
  // metric 100× coarser along x is acute there.
  EXPECT_TRUE(detail::obtuse_regions({0, 0}, {1, 0.2}, {-1, 0.2}, Tensor2{}, r[0], r[1], r[2]));
  EXPECT_FALSE(detail::obtuse_regions({0, 0}, {1, 0.2}, {-1, 0.2}, Tensor2{1e-4, 0, 1}, r[0], r[1], r[2]));
}
