#pragma once
// What the 2D and 3D metric algebras share: the logarithmic mean of edge
// lengths and the fixed-point sweep of the gradation. Private to coadapt::mesh.

#include <cmath>
#include <vector>

namespace coadapt::detail {

/// (a − b) / ln(a / b), the mean length of an edge whose metric length
/// varies geometrically from a to b. With x = (a − b)/(a + b),
/// ln(a/b) = 2 atanh x, so the mean is ((a + b)/2) / (1 + x²/3 + x⁴/5 + …);
/// for |x| ≤ 0.1 (the usual edge of a graded metric) five terms leave a
/// relative error below 10⁻¹¹, without the logarithm.
inline double logarithmic_mean(double a, double b) {
  const double sum = a + b;
  if (!(sum > 0)) return 0.5 * sum;  // 0 (or NaN)
  const double x = (a - b) / sum;
  if (std::abs(x) <= 0.1) {
    const double x2 = x * x;
    return 0.5 * sum / (1 + x2 * (1.0 / 3 + x2 * (1.0 / 5 + x2 * (1.0 / 7 + x2 * (1.0 / 9)))));
  }
  return (a - b) / std::log(a / b);
}

/// Sweeps `spread(from, to)` (true when it changed `to`) over every edge in
/// both directions, forwards then backwards (information travels both ways
/// in one sweep pair), until nothing changes or `max_sweeps`. Returns the
/// sweeps used.
template <class Edge, class Spread>
int sweep_to_fixed_point(const std::vector<Edge>& edges, Spread&& spread, int max_sweeps) {
  int sweep = 0;
  for (; sweep < max_sweeps; ++sweep) {
    bool changed = false;
    for (const auto& e : edges) {
      changed |= spread(e[0], e[1]);
      changed |= spread(e[1], e[0]);
    }
    for (auto it = edges.rbegin(); it != edges.rend(); ++it) {
      changed |= spread((*it)[0], (*it)[1]);
      changed |= spread((*it)[1], (*it)[0]);
    }
    if (!changed) break;
  }
  return sweep + 1;
}

}  // namespace coadapt::detail
