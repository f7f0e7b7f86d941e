#pragma once
// Analytic metrics and an M-matrix check shared by the remesher's and the
// ACVT's tests.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>

#include "coadapt/mesh/metric.hpp"

namespace coadapt::test {

inline AnalyticMetric linear2d(double h0, double H) {
  return AnalyticMetric([=](const Point2& p) {
    return from_sizes(H, h0 + 2 * (H - h0) * std::abs(p[1] - 0.5), 0.0);
  });
}
inline AnalyticMetric circle(double h0, double H) {
  return AnalyticMetric([=](const Point2& p) {
    const double dx = p[0] - 0.5, dy = p[1] - 0.5;
    return from_sizes(h0 + 2 * (H - h0) * std::abs(std::hypot(dx, dy) - 0.5), H,
                      std::atan2(dy, dx));
  });
}

// Largest P1 stiffness entry a_ij = Σ_T |T| ∇φᵢ·K∇φⱼ over the edges shared by
// two triangles, relative to the largest diagonal entry; K constant.
inline double largest_interior_offdiagonal(const Mesh& m, const Tensor2& K) {
  std::map<std::pair<int, int>, std::pair<double, int>> a;
  double diag = 0;
  for (const auto& t : m.triangles) {
    std::array<Point2, 3> g;  // |T|-scaled gradients: (−e_y, e_x)/2 with e the opposite edge
    for (int i = 0; i < 3; ++i) {
      const Point2& p = m.points[t[(i + 1) % 3]];
      const Point2& q = m.points[t[(i + 2) % 3]];
      g[i] = {-(q[1] - p[1]), q[0] - p[0]};
    }
    const double area2 = g[1][0] * g[2][1] - g[1][1] * g[2][0];  // 2|T|
    auto kdot = [&](int i, int j) {
      return (g[i][0] * (K.m11 * g[j][0] + K.m12 * g[j][1]) +
              g[i][1] * (K.m12 * g[j][0] + K.m22 * g[j][1])) /
             (2 * area2);
    };
    for (int i = 0; i < 3; ++i) {
      diag = std::max(diag, kdot(i, i));
      const int x = t[i], y = t[(i + 1) % 3];
      auto& e = a[{std::min(x, y), std::max(x, y)}];
      e.first += kdot(i, (i + 1) % 3);
      ++e.second;
    }
  }
  double worst = -1e300;
  for (const auto& [edge, e] : a)
    if (e.second == 2) worst = std::max(worst, e.first);
  return worst / diag;
}

}  // namespace coadapt::test
