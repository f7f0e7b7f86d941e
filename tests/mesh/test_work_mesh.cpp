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
      if (w.nb[t][i] < 0 || w.nb[t][i] / 3 > t)
        edges.push_back({w.v[t][(i + 1) % 3], w.v[t][(i + 2) % 3]});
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
  for (int a = 0; a < w.n_vertex_slots(); ++a)
    corners += !w.vdead[a] && w.kind[a] == VertexKind::Corner;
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
