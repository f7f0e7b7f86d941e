#include "coadapt/adapt/estimators.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/solver/mpi.hpp"

namespace coadapt {

const std::array<TriangleQuadraturePoint, 7>& triangle_quadrature_degree5() {
  static const std::array<TriangleQuadraturePoint, 7> rule = [] {
    using Q = TriangleQuadraturePoint;
    const double a1 = 0.059715871789770, b1 = 0.470142064105115, w1 = 0.132394152788506;
    const double a2 = 0.797426985353087, b2 = 0.101286507323456, w2 = 0.125939180544827;
    return std::array<Q, 7>{Q{{1.0 / 3, 1.0 / 3, 1.0 / 3}, 0.225},
                            Q{{a1, b1, b1}, w1},
                            Q{{b1, a1, b1}, w1},
                            Q{{b1, b1, a1}, w1},
                            Q{{a2, b2, b2}, w2},
                            Q{{b2, a2, b2}, w2},
                            Q{{b2, b2, a2}, w2}};
  }();
  return rule;
}

namespace {

Point2 at(const Mesh& mesh, int t, const std::array<double, 3>& b) {
  const auto& tri = mesh.triangles[t];
  Point2 p{0, 0};
  for (int i = 0; i < 3; ++i) {
    p[0] += b[i] * mesh.points[tri[i]][0];
    p[1] += b[i] * mesh.points[tri[i]][1];
  }
  return p;
}

double distance(const Point2& p, const Point2& q) { return std::hypot(q[0] - p[0], q[1] - p[1]); }

ErrorEstimate finish(std::vector<double> cell) {
  ErrorEstimate e;
  double s = 0;
  for (double c : cell) s += c;
  e.cell_squared = std::move(cell);
  e.total = std::sqrt(s);
  return e;
}

}  // namespace

namespace {

// One recovery and one pass for both ZZ estimates: the plain one into
// `plain` and, with `problem`, the energy-norm one into `energy`
// (`collective`: see zz_estimates).
void zz_pass(const MeshTopology& topo, const NodalField& u, GradientRecovery method,
             const Problem* problem, std::vector<double>* plain, std::vector<double>* energy,
             bool collective = false) {
  const Mesh& mesh = topo.mesh();
  const auto G = recover_gradient(topo, u, method, collective);
  const NodalField gx{u.degree,
                      {G[0].begin(), G[0].begin() + mesh.n_vertices()},
                      {G[0].begin() + mesh.n_vertices(), G[0].end()}};
  const NodalField gy{u.degree,
                      {G[1].begin(), G[1].begin() + mesh.n_vertices()},
                      {G[1].begin() + mesh.n_vertices(), G[1].end()}};
  // At interfaces each side's triangles see their side's recovered gradient
  // (a patch across the jump averages two different gradients).
  const SidedGradients sided = recover_sided_gradients(topo, u, method);
  const int nt = mesh.n_triangles();
  if (plain) plain->assign(nt, 0.0);
  if (energy) energy->assign(nt, 0.0);
  const IndexBlock block = collective ? mpi_own_block(nt) : IndexBlock{0, nt};
  for (int t = block.first; t < block.last; ++t) {
    const auto& tri = mesh.triangles[t];
    const double area = signed_area(mesh.points[tri[0]], mesh.points[tri[1]], mesh.points[tri[2]]);
    std::array<std::array<double, 2>, 3>
        own{};  // P1 with a one-sided vertex: the vertex gradients here
    bool one_sided = false;
    if (!sided.empty())
      for (int i = 0; i < 3; ++i) {
        const auto it = sided.find({tri[i], topo.side(t)});
        one_sided = one_sided || it != sided.end();
        own[i] = it != sided.end()
                     ? it->second
                     : std::array<double, 2>{gx.vertex_values[tri[i]], gy.vertex_values[tri[i]]};
      }
    double s = 0, se = 0;
    for (const auto& q : triangle_quadrature_degree5()) {
      const auto g = field_gradient(topo, u, t, q.b);
      double rx = 0, ry = 0;
      if (one_sided) {
        for (int i = 0; i < 3; ++i) rx += q.b[i] * own[i][0], ry += q.b[i] * own[i][1];
      } else {
        rx = field_value(topo, gx, t, q.b);
        ry = field_value(topo, gy, t, q.b);
      }
      const double ex = rx - g[0];
      const double ey = ry - g[1];
      if (energy) {
        const auto K = problem->diffusion(at(mesh, t, q.b));
        se += q.w * (K[0] * ex * ex + 2 * K[1] * ex * ey + K[2] * ey * ey);
      }
      if (plain) s += q.w * (ex * ex + ey * ey);
    }
    if (plain) (*plain)[t] = s * area;
    if (energy) (*energy)[t] = se * area;
  }
  if (collective) {
    if (plain) mpi_allgather_blocks(plain->data(), nt, 1);
    if (energy) mpi_allgather_blocks(energy->data(), nt, 1);
  }
}

}  // namespace

ErrorEstimate zz_estimate(const MeshTopology& topo, const NodalField& u, GradientRecovery method,
                          const Problem* problem) {
  std::vector<double> cell;
  zz_pass(topo, u, method, problem, problem ? nullptr : &cell, problem ? &cell : nullptr);
  return finish(std::move(cell));
}

std::pair<ErrorEstimate, ErrorEstimate> zz_estimates(const MeshTopology& topo, const NodalField& u,
                                                     GradientRecovery method,
                                                     const Problem& problem, bool collective) {
  std::vector<double> plain, energy;
  zz_pass(topo, u, method, &problem, &plain, &energy, collective);
  return {finish(std::move(plain)), finish(std::move(energy))};
}

ErrorEstimate residual_estimate(const MeshTopology& topo, const NodalField& u,
                                const Problem& problem, bool collective) {
  const Mesh& mesh = topo.mesh();
  const int nt = mesh.n_triangles();
  std::vector<double> cell(nt, 0.0), hmin(nt, 0.0), area(nt, 0.0);
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    area[t] = signed_area(mesh.points[tri[0]], mesh.points[tri[1]], mesh.points[tri[2]]);
    double longest = 0;
    for (int i = 0; i < 3; ++i)
      longest = std::max(longest, distance(mesh.points[tri[i]], mesh.points[tri[(i + 1) % 3]]));
    hmin[t] = 2 * area[t] / longest;
  }
  // The element residuals, then the edge jumps: each rank its own block of
  // either when collective, gathered before the jumps are added in edge
  // order (the same sums as on one rank).
  const IndexBlock cells = collective ? mpi_own_block(nt) : IndexBlock{0, nt};
  for (int t = cells.first; t < cells.last; ++t) {
    const Tensor2 H = field_hessian(topo, u, t);
    double r2 = 0;
    for (const auto& q : triangle_quadrature_degree5()) {
      const Point2 x = at(mesh, t, q.b);
      const auto K = problem.diffusion(x);
      const double div = K[0] * H.m11 + 2 * K[1] * H.m12 + K[2] * H.m22;
      const double r = problem.rhs(x) + div - problem.reaction(x) * field_value(topo, u, t, q.b);
      r2 += q.w * r * r;
    }
    cell[t] = hmin[t] * hmin[t] * r2 * area[t];
  }
  if (collective) mpi_allgather_blocks(cell.data(), nt, 1);
  // Edge jumps, by two-point Gauss quadrature along each edge.
  std::unordered_map<long long, int> marker;
  for (int e = 0; e < mesh.n_edges(); ++e) {
    const auto& ed = mesh.edges[e];
    marker[static_cast<long long>(std::min(ed[0], ed[1])) * mesh.n_vertices() +
           std::max(ed[0], ed[1])] = mesh.edge_markers[e];
  }
  // For each unique edge, the (triangle, local edge) on each side.
  const auto& edges = topo.edges();
  std::vector<std::array<int, 4>> sides(edges.size(), {-1, -1, -1, -1});
  for (int t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      auto& s = sides[topo.triangle_edge(t, i)];
      if (s[0] < 0) {
        s[0] = t;
        s[1] = i;
      } else {
        s[2] = t;
        s[3] = i;
      }
    }
  const double g = 0.5 / std::sqrt(3.0);
  const int ne = static_cast<int>(edges.size());
  // Per edge, its weight and ‖[K∇u_h·n]‖²_e (weight 0: a Dirichlet edge).
  std::vector<double> jumps(2 * static_cast<std::size_t>(ne), 0.0);
  const IndexBlock own_edges = collective ? mpi_own_block(ne) : IndexBlock{0, ne};
  for (int e = own_edges.first; e < own_edges.last; ++e) {
    const auto& s = sides[e];
    const int t0 = s[0], i0 = s[1];
    const auto& tri0 = mesh.triangles[t0];
    const Point2& p = mesh.points[tri0[i0]];
    const Point2& q = mesh.points[tri0[(i0 + 1) % 3]];
    const double len = distance(p, q);
    // Outward normal of t0 (counter-clockwise: the edge p→q has the interior on its left).
    const double nx = (q[1] - p[1]) / len, ny = -(q[0] - p[0]) / len;
    double weight = 0.5;
    bool boundary = false, neumann_data = false;
    if (s[2] < 0) {
      const auto it =
          marker.find(static_cast<long long>(edges[e][0]) * mesh.n_vertices() + edges[e][1]);
      const int m = it == marker.end() ? 0 : it->second;
      if (problem.is_dirichlet(m)) continue;
      boundary = true;
      neumann_data = problem.is_neumann(m);  // otherwise natural: K∇u·n = 0
      weight = 1.0;
    }
    double j2 = 0;
    for (const double sg : {-g, g}) {
      const double tpar = 0.5 + sg;  // from p to q
      std::array<double, 3> b0{0, 0, 0};
      b0[i0] = 1 - tpar;
      b0[(i0 + 1) % 3] = tpar;
      const Point2 x{p[0] + tpar * (q[0] - p[0]), p[1] + tpar * (q[1] - p[1])};
      const auto K = problem.diffusion(x);
      const auto g0 = field_gradient(topo, u, t0, b0);
      double flux = (K[0] * g0[0] + K[1] * g0[1]) * nx + (K[1] * g0[0] + K[2] * g0[1]) * ny;
      if (boundary) {
        if (neumann_data) flux -= problem.neumann_value(x);
      } else {
        const int t1 = s[2], i1 = s[3];
        // On t1 the same edge runs q→p.
        std::array<double, 3> b1{0, 0, 0};
        b1[i1] = tpar;
        b1[(i1 + 1) % 3] = 1 - tpar;
        const auto g1 = field_gradient(topo, u, t1, b1);
        flux -= (K[0] * g1[0] + K[1] * g1[1]) * nx + (K[1] * g1[0] + K[2] * g1[1]) * ny;
      }
      j2 += 0.5 * flux * flux;
    }
    j2 *= len;
    jumps[2 * e] = weight;
    jumps[2 * e + 1] = j2;
  }
  if (collective) mpi_allgather_blocks(jumps.data(), ne, 2);
  for (int e = 0; e < ne; ++e) {
    const double weight = jumps[2 * e], j2 = jumps[2 * e + 1];
    if (weight == 0) continue;
    const auto& s = sides[e];
    const auto& tri0 = mesh.triangles[s[0]];
    const double len = distance(mesh.points[tri0[s[1]]], mesh.points[tri0[(s[1] + 1) % 3]]);
    for (int side = 0; side < (s[2] < 0 ? 1 : 2); ++side) {
      const int t = s[2 * side];
      const double he = 2 * area[t] / len;
      cell[t] += weight * hmin[t] * hmin[t] / he * j2;
    }
  }
  return finish(std::move(cell));
}

ErrorEstimate residual_estimate_L2(const Mesh& mesh, const ErrorEstimate& residual) {
  COADAPT_CHECK(static_cast<int>(residual.cell_squared.size()) == mesh.n_triangles(),
                "residual estimate has ", residual.cell_squared.size(), " cells for ",
                mesh.n_triangles(), " triangles");
  std::vector<double> cell(mesh.n_triangles());
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    double longest = 0;
    for (int i = 0; i < 3; ++i)
      longest = std::max(longest, distance(mesh.points[tri[i]], mesh.points[tri[(i + 1) % 3]]));
    const double hmin =
        2 * signed_area(mesh.points[tri[0]], mesh.points[tri[1]], mesh.points[tri[2]]) / longest;
    cell[t] = hmin * hmin * residual.cell_squared[t];
  }
  return finish(std::move(cell));
}

ErrorEstimate interpolation_estimate(const Mesh& mesh, const std::vector<Tensor2>& Q, int degree) {
  COADAPT_CHECK(static_cast<int>(Q.size()) == mesh.n_vertices(), "error model has ", Q.size(),
                " tensors for ", mesh.n_vertices(), " vertices");
  const double c = degree == 1 ? 24.0 : 72.0;
  const double power = 0.5 * (degree + 1);
  std::vector<double> cell(mesh.n_triangles(), 0.0);
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Tensor2 q = (1.0 / 3.0) * (Q[tri[0]] + Q[tri[1]] + Q[tri[2]]);
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const Point2& a = mesh.points[tri[i]];
      const Point2& b = mesh.points[tri[(i + 1) % 3]];
      s += std::pow(std::max(0.0, q.quad(b[0] - a[0], b[1] - a[1])), power);
    }
    const double area = signed_area(mesh.points[tri[0]], mesh.points[tri[1]], mesh.points[tri[2]]);
    cell[t] = area * (s / c) * (s / c);
  }
  return finish(std::move(cell));
}

}  // namespace coadapt
