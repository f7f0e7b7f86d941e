#include "coadapt/adapt/estimators3.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <utility>

#include "coadapt/common/error.hpp"
#include "tet_geometry.hpp"

namespace coadapt {
namespace {

double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// (K∇u)·n with K as (K11, K12, K13, K22, K23, K33).
double flux(const std::array<double, 6>& K, const Point3& g, const Point3& n) {
  return (K[0] * g[0] + K[1] * g[1] + K[2] * g[2]) * n[0] +
         (K[1] * g[0] + K[3] * g[1] + K[4] * g[2]) * n[1] +
         (K[2] * g[0] + K[4] * g[1] + K[5] * g[2]) * n[2];
}

ErrorEstimate finish3(std::vector<double> cell) {
  ErrorEstimate e;
  double s = 0;
  for (const double c : cell) s += c;
  e.cell_squared = std::move(cell);
  e.total = std::sqrt(s);
  return e;
}

struct FaceSide {
  std::array<int, 3> key;  // sorted vertices
  int side;                // 4 t + i: the face of t opposite its vertex i
};

}  // namespace

ErrorEstimate residual_estimate3(const VolumeMesh& mesh, const std::vector<double>& u,
                                 const Problem& problem) {
  const int nt = mesh.n_tetrahedra();
  COADAPT_VERIFY(static_cast<int>(u.size()) == mesh.n_vertices(), "residual_estimate3: ", u.size(),
                 " values for ", mesh.n_vertices(), " vertices");
  std::vector<detail::TetGeometry> geo(nt);
  std::vector<Point3> grad_u(nt);
  std::vector<double> hmin(nt), cell(nt);
  // Degree 2, four points: barycentric (α, β, β, β) and permutations.
  const double alpha = 0.5854101966249685, beta = 0.1381966011250105;
  for (int t = 0; t < nt; ++t) {
    const auto& T = mesh.tetrahedra[t];
    geo[t] = detail::tet_geometry(mesh, t);
    grad_u[t] = detail::element_gradient(mesh, u, t, geo[t]);
    double largest = 0;
    for (const auto& g : geo[t].grad) largest = std::max(largest, dot(g, g));
    hmin[t] = 1 / std::sqrt(largest);
    double r2 = 0;
    for (int q = 0; q < 4; ++q) {
      Point3 x{0, 0, 0};
      double uq = 0;
      for (int i = 0; i < 4; ++i) {
        const double b = i == q ? alpha : beta;
        for (int d = 0; d < 3; ++d) x[d] += b * mesh.points[T[i]][d];
        uq += b * u[T[i]];
      }
      const double r = problem.rhs(x) - problem.reaction(x) * uq;
      r2 += 0.25 * r * r;
    }
    cell[t] = hmin[t] * hmin[t] * r2 * geo[t].volume;
  }

  // The faces, paired by sorting their vertex keys.
  std::vector<FaceSide> sides;
  sides.reserve(4 * static_cast<std::size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int i = 0; i < 4; ++i) {
      const auto& T = mesh.tetrahedra[t];
      std::array<int, 3> k{T[(i + 1) % 4], T[(i + 2) % 4], T[(i + 3) % 4]};
      std::sort(k.begin(), k.end());
      sides.push_back({k, 4 * t + i});
    }
  std::sort(sides.begin(), sides.end(),
            [](const FaceSide& a, const FaceSide& b) { return a.key < b.key; });
  // The boundary triangles' markers, sorted by their vertex keys.
  std::vector<std::pair<std::array<int, 3>, int>> marker(mesh.triangles.size());
  for (int f = 0; f < mesh.n_triangles(); ++f) {
    std::array<int, 3> k = mesh.triangles[f];
    std::sort(k.begin(), k.end());
    marker[f] = {k, mesh.triangle_markers[f]};
  }
  std::sort(marker.begin(), marker.end());

  // Degree 2 on a triangle: barycentric (2/3, 1/6, 1/6) and permutations.
  for (std::size_t s = 0; s < sides.size();) {
    const bool interior = s + 1 < sides.size() && sides[s + 1].key == sides[s].key;
    const int t0 = sides[s].side / 4, i0 = sides[s].side % 4;
    const int t1 = interior ? sides[s + 1].side / 4 : -1;
    const auto& k = sides[s].key;
    s += interior ? 2 : 1;
    double weight = 0.5;
    bool neumann_data = false;
    if (!interior) {
      const auto it = std::lower_bound(marker.begin(), marker.end(), std::make_pair(k, INT_MIN));
      COADAPT_CHECK(it != marker.end() && it->first == k, "residual estimate: the boundary face (",
                    k[0], ", ", k[1], ", ", k[2],
                    ") of the 3D mesh is not among its triangles, so it has no "
                    "boundary marker");
      if (problem.is_dirichlet(it->second)) continue;
      neumann_data = problem.is_neumann(it->second);  // otherwise natural: K∇u·n = 0
      weight = 1.0;
    }
    // The outward unit normal of t0 and the face's area, from its gradient.
    const Point3& g = geo[t0].grad[i0];
    const double norm_g = std::sqrt(dot(g, g));
    const Point3 n{-g[0] / norm_g, -g[1] / norm_g, -g[2] / norm_g};
    const double area = 3 * geo[t0].volume * norm_g;
    double j2 = 0;
    for (int q = 0; q < 3; ++q) {
      Point3 x{0, 0, 0};
      for (int i = 0; i < 3; ++i) {
        const double b = i == q ? 2.0 / 3 : 1.0 / 6;
        for (int d = 0; d < 3; ++d) x[d] += b * mesh.points[k[i]][d];
      }
      const auto K = problem.diffusion(x);
      double jump = flux(K, grad_u[t0], n);
      if (interior)
        jump -= flux(K, grad_u[t1], n);
      else if (neumann_data)
        jump -= problem.neumann_value(x);
      j2 += jump * jump / 3;
    }
    j2 *= area;
    // h_min,K² / h_{F,K} with h_{F,K} = 1/|∇λ| of K's vertex opposite F.
    cell[t0] += weight * hmin[t0] * hmin[t0] * norm_g * j2;
    if (interior) {
      const int i1 = sides[s - 1].side % 4;
      const Point3& g1 = geo[t1].grad[i1];
      cell[t1] += weight * hmin[t1] * hmin[t1] * std::sqrt(dot(g1, g1)) * j2;
    }
  }
  return finish3(std::move(cell));
}

ErrorEstimate residual_estimate_L2_3(const VolumeMesh& mesh, const ErrorEstimate& residual) {
  COADAPT_VERIFY(static_cast<int>(residual.cell_squared.size()) == mesh.n_tetrahedra(),
                 "residual estimate has ", residual.cell_squared.size(), " cells for ",
                 mesh.n_tetrahedra(), " tetrahedra");
  std::vector<double> cell(mesh.n_tetrahedra());
  for (int t = 0; t < mesh.n_tetrahedra(); ++t) {
    const detail::TetGeometry g = detail::tet_geometry(mesh, t);
    double largest = 0;
    for (const auto& gi : g.grad) largest = std::max(largest, dot(gi, gi));
    cell[t] = residual.cell_squared[t] / largest;
  }
  return finish3(std::move(cell));
}

}  // namespace coadapt
