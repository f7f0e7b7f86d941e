#include "boundary_reference.hpp"

#include <algorithm>
#include <cmath>

namespace coadapt::detail {

BoundaryReference::BoundaryReference(const Mesh& mesh) {
  const auto along = boundary_neighbours(mesh);
  edges_.reserve(mesh.edges.size());
  double x1 = -INFINITY, y1 = -INFINITY, total = 0;
  x0_ = y0_ = INFINITY;
  for (int e = 0; e < mesh.n_edges(); ++e) {
    const int a = mesh.edges[e][0], b = mesh.edges[e][1];
    Edge r;
    r.a = mesh.points[a];
    r.b = mesh.points[b];
    r.marker = mesh.edge_markers[e];
    const auto [prev, next] = boundary_edge_beyond(mesh, along, a, b);
    const auto [ka, kb] = boundary_arc_curvatures(prev, r.a, r.b, next);
    r.kappa_a = ka, r.kappa_b = kb;
    for (const auto& p : {r.a, r.b}) {
      x0_ = std::min(x0_, p[0]), y0_ = std::min(y0_, p[1]);
      x1 = std::max(x1, p[0]), y1 = std::max(y1, p[1]);
    }
    total += std::hypot(r.b[0] - r.a[0], r.b[1] - r.a[1]);
    edges_.push_back(r);
  }
  if (edges_.empty()) return;
  // Cells of about the mean edge length, at most 4 per edge on average.
  const double extent = std::max(x1 - x0_, y1 - y0_);
  cell_ = std::max({total / edges_.size(), extent / 2048, 1e-300});
  nx_ = std::max(1, static_cast<int>((x1 - x0_) / cell_) + 1);
  ny_ = std::max(1, static_cast<int>((y1 - y0_) / cell_) + 1);
  start_.assign(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill;
    if (pass == 1) {
      for (std::size_t c = 0; c + 1 < start_.size(); ++c) start_[c + 1] += start_[c];
      items_.resize(start_.back());
      fill.assign(start_.begin(), start_.end() - 1);
    }
    for (int e = 0; e < static_cast<int>(edges_.size()); ++e) {
      int i0, i1, j0, j1;
      cells_of(edges_[e], i0, i1, j0, j1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
          if (pass == 0)
            ++start_[c + 1];
          else
            items_[fill[c]++] = e;
        }
    }
  }
}

void BoundaryReference::cells_of(const Edge& e, int& i0, int& i1, int& j0, int& j1) const {
  const auto ci = [&](double x) {
    return std::clamp(static_cast<int>((x - x0_) / cell_), 0, nx_ - 1);
  };
  const auto cj = [&](double y) {
    return std::clamp(static_cast<int>((y - y0_) / cell_), 0, ny_ - 1);
  };
  i0 = ci(std::min(e.a[0], e.b[0])), i1 = ci(std::max(e.a[0], e.b[0]));
  j0 = cj(std::min(e.a[1], e.b[1])), j1 = cj(std::max(e.a[1], e.b[1]));
}

Point2 BoundaryReference::project(const Point2& x, int marker, double reach) const {
  if (edges_.empty() || !(reach > 0)) return x;
  // The cells within `reach` of x (capped: a reach of many cells means a
  // coarse working mesh on a fine reference, where the nearest chords are
  // found in the first rings anyway).
  const int r = std::min(8, static_cast<int>(reach / cell_) + 1);
  const int ci = static_cast<int>(std::floor((x[0] - x0_) / cell_));
  const int cj = static_cast<int>(std::floor((x[1] - y0_) / cell_));
  double best = reach;
  Point2 out = x;
  for (int j = std::max(0, cj - r); j <= std::min(ny_ - 1, cj + r); ++j)
    for (int i = std::max(0, ci - r); i <= std::min(nx_ - 1, ci + r); ++i) {
      const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
      for (int k = start_[c]; k < start_[c + 1]; ++k) {
        const Edge& e = edges_[items_[k]];
        if (e.marker != marker) continue;
        const double ex = e.b[0] - e.a[0], ey = e.b[1] - e.a[1];
        const double t = std::clamp(
            ((x[0] - e.a[0]) * ex + (x[1] - e.a[1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
        const Point2 y = arc_point(e.a, e.b, (1 - t) * e.kappa_a + t * e.kappa_b, t);
        const double d = std::hypot(y[0] - x[0], y[1] - x[1]);
        if (d < best) {
          best = d;
          out = y;
        }
      }
    }
  return out;
}

}  // namespace coadapt::detail
