#include "coadapt/adapt/recovery.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "coadapt/common/error.hpp"
#include "coadapt/solver/mpi.hpp"

namespace coadapt {

GradientRecovery parse_gradient_recovery(const std::string& name) {
  if (name == "averaging") return GradientRecovery::Averaging;
  if (name == "ppr") return GradientRecovery::Ppr;
  throw InputError(detail::concat("gradient recovery '", name, "' is not one of averaging, ppr"));
}

HessianRecovery parse_hessian_recovery(const std::string& name) {
  if (name == "least-squares") return HessianRecovery::LeastSquares;
  if (name == "l2-projection") return HessianRecovery::L2Projection;
  throw InputError(detail::concat("Adaptation/hessian recovery = '", name,
                                  "' is not one of least-squares, l2-projection"));
}

MeshTopology::MeshTopology(const Mesh& mesh) : mesh_(mesh) {
  const int nv = mesh.n_vertices(), nt = mesh.n_triangles();
  vt_offset_.assign(nv + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int v : t) ++vt_offset_[v + 1];
  for (int v = 0; v < nv; ++v) vt_offset_[v + 1] += vt_offset_[v];
  vt_index_.resize(vt_offset_[nv]);
  std::vector<int> fill(vt_offset_.begin(), vt_offset_.end() - 1);
  for (int t = 0; t < nt; ++t)
    for (int v : mesh.triangles[t]) vt_index_[fill[v]++] = t;
  edges_ = unique_edges(mesh);
  tri_edges_.resize(nt);
  for (int t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      std::array<int, 2> key{mesh.triangles[t][i], mesh.triangles[t][(i + 1) % 3]};
      if (key[0] > key[1]) std::swap(key[0], key[1]);
      const auto it = std::lower_bound(edges_.begin(), edges_.end(), key);
      tri_edges_[t][i] = static_cast<int>(it - edges_.begin());
    }
  // Sides: flood fill across the edges that are not interior marked edges.
  std::vector<char> cut(edges_.size(), 0);
  bool any_cut = false;
  for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
    std::array<int, 2> key = mesh.edges[e];
    if (key[0] > key[1]) std::swap(key[0], key[1]);
    const auto it = std::lower_bound(edges_.begin(), edges_.end(), key);
    if (it != edges_.end() && *it == key) cut[it - edges_.begin()] = 1;
  }
  std::vector<std::array<int, 2>> edge_tris(edges_.size(), {-1, -1});
  for (int t = 0; t < nt; ++t)
    for (int i = 0; i < 3; ++i) {
      auto& et = edge_tris[tri_edges_[t][i]];
      (et[0] < 0 ? et[0] : et[1]) = t;
    }
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    if (edge_tris[e][1] < 0) cut[e] = 0;  // a boundary edge separates nothing
    any_cut = any_cut || cut[e];
  }
  if (!any_cut) return;
  side_.assign(nt, -1);
  n_sides_ = 0;
  std::vector<int> stack;
  for (int s = 0; s < nt; ++s) {
    if (side_[s] >= 0) continue;
    side_[s] = n_sides_;
    stack.assign(1, s);
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int i = 0; i < 3; ++i) {
        const int e = tri_edges_[t][i];
        if (cut[e]) continue;
        const int n = edge_tris[e][0] == t ? edge_tris[e][1] : edge_tris[e][0];
        if (n >= 0 && side_[n] < 0) {
          side_[n] = n_sides_;
          stack.push_back(n);
        }
      }
    }
    ++n_sides_;
  }
}

void MeshTopology::vertex_sides(int v, std::vector<int>& out) const {
  out.clear();
  for (const int* t = triangles_begin(v); t != triangles_end(v); ++t)
    if (std::find(out.begin(), out.end(), side(*t)) == out.end()) out.push_back(side(*t));
  std::sort(out.begin(), out.end());
}

namespace {

struct TriangleGeometry {
  std::array<std::array<double, 2>, 3> grad;  ///< ∇λᵢ
  double area;
};

TriangleGeometry geometry(const Mesh& mesh, int t) {
  const auto& tri = mesh.triangles[t];
  const Point2& a = mesh.points[tri[0]];
  const Point2& b = mesh.points[tri[1]];
  const Point2& c = mesh.points[tri[2]];
  TriangleGeometry g;
  g.area = signed_area(a, b, c);
  const double s = 1.0 / (2 * g.area);
  g.grad[0] = {(b[1] - c[1]) * s, (c[0] - b[0]) * s};
  g.grad[1] = {(c[1] - a[1]) * s, (a[0] - c[0]) * s};
  g.grad[2] = {(a[1] - b[1]) * s, (b[0] - a[0]) * s};
  return g;
}

void check_field(const MeshTopology& topo, const NodalField& u) {
  COADAPT_CHECK(u.degree == 1 || u.degree == 2, "nodal field of degree ", u.degree);
  COADAPT_CHECK(static_cast<int>(u.vertex_values.size()) == topo.mesh().n_vertices(),
                "nodal field has ", u.vertex_values.size(), " vertex values for ",
                topo.mesh().n_vertices(), " vertices");
  if (u.degree == 2)
    COADAPT_CHECK(u.edge_values.size() == topo.edges().size(), "P2 field has ",
                  u.edge_values.size(), " edge values for ", topo.edges().size(), " edges");
}

// A least-squares polynomial fit of degree m (2 or 3) around a centre, in
// coordinates normalised by the patch's covariance (anisotropic patches stay
// well conditioned).
struct LocalFit {
  bool ok = false;
  Point2 centre{};
  Eigen::Matrix2d J;  ///< ξ = J (x − centre)
  Eigen::VectorXd a;  ///< coefficients of 1, ξ, η, ξ², ξη, η², ξ³, ξ²η, ξη², η³

  std::array<double, 2> gradient(const Point2& x) const {
    const Eigen::Vector2d xi = J * Eigen::Vector2d(x[0] - centre[0], x[1] - centre[1]);
    Eigen::Vector2d g(a[1] + 2 * a[3] * xi[0] + a[4] * xi[1],
                      a[2] + a[4] * xi[0] + 2 * a[5] * xi[1]);
    if (a.size() == 10) {
      g[0] += 3 * a[6] * xi[0] * xi[0] + 2 * a[7] * xi[0] * xi[1] + a[8] * xi[1] * xi[1];
      g[1] += a[7] * xi[0] * xi[0] + 2 * a[8] * xi[0] * xi[1] + 3 * a[9] * xi[1] * xi[1];
    }
    const Eigen::Vector2d gx = J.transpose() * g;
    return {gx[0], gx[1]};
  }
  Tensor2 hessian() const {
    Eigen::Matrix2d H;
    H << 2 * a[3], a[4], a[4], 2 * a[5];
    const Eigen::Matrix2d Hx = J.transpose() * H * J;
    return {Hx(0, 0), 0.5 * (Hx(0, 1) + Hx(1, 0)), Hx(1, 1)};
  }
  CubicForm third() const {
    // T_ξ[i][j][k], symmetric.
    double T[2][2][2];
    T[0][0][0] = 6 * a[6];
    T[0][0][1] = T[0][1][0] = T[1][0][0] = 2 * a[7];
    T[0][1][1] = T[1][0][1] = T[1][1][0] = 2 * a[8];
    T[1][1][1] = 6 * a[9];
    auto tx = [&](int p, int q, int r) {
      double s = 0;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
          for (int k = 0; k < 2; ++k) s += J(i, p) * J(j, q) * J(k, r) * T[i][j][k];
      return s;
    };
    return {tx(0, 0, 0), tx(0, 0, 1), tx(0, 1, 1), tx(1, 1, 1)};
  }
};

// Nodes (positions, values) of the triangles within `rings` rings of vertex v.
class PatchCollector {
 public:
  PatchCollector(const MeshTopology& topo, const NodalField& u) : topo_(topo), u_(u) {
    vmark_.assign(topo.mesh().n_vertices(), -1);
    tmark_.assign(topo.mesh().n_triangles(), -1);
    if (u.degree == 2) emark_.assign(topo.edges().size(), -1);
  }
  /// With side ≥ 0, only that side's triangles (a one-sided patch at an interface).
  void collect(int v, int rings, std::vector<Point2>& x, std::vector<double>& f, int side = -1) {
    ++stamp_;
    x.clear();
    f.clear();
    tris_.clear();
    frontier_.assign(1, v);
    vmark_[v] = stamp_;
    const Mesh& mesh = topo_.mesh();
    for (int r = 0; r < rings; ++r) {
      std::vector<int> next;
      for (int w : frontier_)
        for (const int* t = topo_.triangles_begin(w); t != topo_.triangles_end(w); ++t) {
          if (tmark_[*t] == stamp_ || (side >= 0 && topo_.side(*t) != side)) continue;
          tmark_[*t] = stamp_;
          tris_.push_back(*t);
          for (int z : mesh.triangles[*t])
            if (vmark_[z] != stamp_) {
              vmark_[z] = stamp_;
              next.push_back(z);
            }
        }
      frontier_.swap(next);
    }
    // The vertex nodes: v and everything reached.
    ++stamp_;
    auto add_vertex = [&](int z) {
      if (vmark_[z] == stamp_) return;
      vmark_[z] = stamp_;
      x.push_back(mesh.points[z]);
      f.push_back(u_.vertex_values[z]);
    };
    add_vertex(v);
    for (int t : tris_)
      for (int z : mesh.triangles[t]) add_vertex(z);
    if (u_.degree == 2)
      for (int t : tris_)
        for (int i = 0; i < 3; ++i) {
          const int e = topo_.triangle_edge(t, i);
          if (emark_[e] == stamp_) continue;
          emark_[e] = stamp_;
          const auto& ed = topo_.edges()[e];
          const Point2& p = mesh.points[ed[0]];
          const Point2& q = mesh.points[ed[1]];
          x.push_back({0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])});
          f.push_back(u_.edge_values[e]);
        }
  }

 private:
  const MeshTopology& topo_;
  const NodalField& u_;
  std::vector<int> vmark_, tmark_, emark_, tris_, frontier_;
  int stamp_ = 0;
};

LocalFit fit(const Point2& centre, const std::vector<Point2>& x, const std::vector<double>& f,
             int degree) {
  LocalFit out;
  out.centre = centre;
  const int nc = degree == 2 ? 6 : 10;
  const int n = static_cast<int>(x.size());
  if (n < nc + 1) return out;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& p : x) {
    const Eigen::Vector2d d(p[0] - centre[0], p[1] - centre[1]);
    C += d * d.transpose();
  }
  C /= n;
  Eigen::LLT<Eigen::Matrix2d> llt(C);
  if (llt.info() != Eigen::Success) return out;
  out.J = llt.matrixL().solve(Eigen::Matrix2d::Identity());
  Eigen::MatrixXd A(n, nc);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d xi = out.J * Eigen::Vector2d(x[i][0] - centre[0], x[i][1] - centre[1]);
    const double s = xi[0], t = xi[1];
    A(i, 0) = 1;
    A(i, 1) = s;
    A(i, 2) = t;
    A(i, 3) = s * s;
    A(i, 4) = s * t;
    A(i, 5) = t * t;
    if (nc == 10) {
      A(i, 6) = s * s * s;
      A(i, 7) = s * s * t;
      A(i, 8) = s * t * t;
      A(i, 9) = t * t * t;
    }
    b[i] = f[i];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-8);
  if (qr.rank() < nc) return out;
  out.a = qr.solve(b);
  out.ok = out.a.allFinite();
  return out;
}

// The fit of degree `degree` at vertex v on the smallest patch (from
// `first_ring` rings, at most 4) with at least `min_nodes` nodes and full rank.
LocalFit vertex_fit(PatchCollector& patches, const Mesh& mesh, int v, int degree, int first_ring,
                    int min_nodes, std::vector<Point2>& x, std::vector<double>& f, int side = -1) {
  for (int rings = first_ring; rings <= 4; ++rings) {
    patches.collect(v, rings, x, f, side);
    if (static_cast<int>(x.size()) < min_nodes) continue;
    LocalFit lf = fit(mesh.points[v], x, f, degree);
    if (lf.ok) return lf;
  }
  return {};
}

std::array<std::vector<double>, 2> averaged_gradient(const MeshTopology& topo,
                                                     const NodalField& u) {
  const Mesh& mesh = topo.mesh();
  const int nv = mesh.n_vertices();
  std::array<std::vector<double>, 2> g{std::vector<double>(nv, 0.0), std::vector<double>(nv, 0.0)};
  std::vector<double> w(nv, 0.0);
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const double area = geometry(mesh, t).area;
    for (int i = 0; i < 3; ++i) {
      std::array<double, 3> b{0, 0, 0};
      b[i] = 1;
      const auto gt = field_gradient(topo, u, t, b);
      const int v = mesh.triangles[t][i];
      g[0][v] += area * gt[0];
      g[1][v] += area * gt[1];
      w[v] += area;
    }
  }
  for (int v = 0; v < nv; ++v) {
    g[0][v] /= w[v];
    g[1][v] /= w[v];
  }
  return g;
}

}  // namespace

double field_value(const MeshTopology& topo, const NodalField& u, int t,
                   const std::array<double, 3>& b) {
  const auto& tri = topo.mesh().triangles[t];
  if (u.degree == 1)
    return b[0] * u.vertex_values[tri[0]] + b[1] * u.vertex_values[tri[1]] +
           b[2] * u.vertex_values[tri[2]];
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    s += b[i] * (2 * b[i] - 1) * u.vertex_values[tri[i]];
    s += 4 * b[i] * b[(i + 1) % 3] * u.edge_values[topo.triangle_edge(t, i)];
  }
  return s;
}

std::array<double, 2> field_gradient(const MeshTopology& topo, const NodalField& u, int t,
                                     const std::array<double, 3>& b) {
  const auto& tri = topo.mesh().triangles[t];
  const auto g = geometry(topo.mesh(), t);
  std::array<double, 2> out{0, 0};
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const double cv =
        u.degree == 1 ? u.vertex_values[tri[i]] : (4 * b[i] - 1) * u.vertex_values[tri[i]];
    out[0] += cv * g.grad[i][0];
    out[1] += cv * g.grad[i][1];
    if (u.degree == 2) {
      const double ue = 4 * u.edge_values[topo.triangle_edge(t, i)];
      out[0] += ue * (b[j] * g.grad[i][0] + b[i] * g.grad[j][0]);
      out[1] += ue * (b[j] * g.grad[i][1] + b[i] * g.grad[j][1]);
    }
  }
  return out;
}

Tensor2 field_hessian(const MeshTopology& topo, const NodalField& u, int t) {
  if (u.degree == 1) return {0, 0, 0};
  const auto& tri = topo.mesh().triangles[t];
  const auto g = geometry(topo.mesh(), t);
  Tensor2 H{0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const double cv = 4 * u.vertex_values[tri[i]];
    H.m11 += cv * g.grad[i][0] * g.grad[i][0];
    H.m12 += cv * g.grad[i][0] * g.grad[i][1];
    H.m22 += cv * g.grad[i][1] * g.grad[i][1];
    const double ce = 4 * u.edge_values[topo.triangle_edge(t, i)];
    H.m11 += ce * 2 * g.grad[i][0] * g.grad[j][0];
    H.m12 += ce * (g.grad[i][0] * g.grad[j][1] + g.grad[i][1] * g.grad[j][0]);
    H.m22 += ce * 2 * g.grad[i][1] * g.grad[j][1];
  }
  return H;
}

std::array<std::vector<double>, 2> recover_gradient(const MeshTopology& topo, const NodalField& u,
                                                    GradientRecovery method, bool collective) {
  check_field(topo, u);
  const Mesh& mesh = topo.mesh();
  const int nv = mesh.n_vertices();
  std::array<std::vector<double>, 2> g = averaged_gradient(topo, u);
  if (method == GradientRecovery::Ppr) {
    // Polynomial-preserving recovery (Zhang–Naga): fit degree p + 1 on the
    // vertex patch (one ring, enlarged at boundaries and where it is too small).
    PatchCollector patches(topo, u);
    std::vector<Point2> x;
    std::vector<double> f;
    const int degree = u.degree + 1;
    std::vector<LocalFit> fits(u.degree == 2 ? nv : 0);
    std::vector<int> sides;
    // P2's edge values need both endpoints' fits: split only P1.
    const bool split = collective && u.degree == 1;
    const IndexBlock block = split ? mpi_own_block(nv) : IndexBlock{0, nv};
    for (int v = block.first; v < block.last; ++v) {
      const int first = mesh.vertex_kinds[v] == VertexKind::Interior ? 1 : 2;
      // With interfaces, a vertex of one side fits on that side alone (its
      // enlarged patch would reach across); interface vertices keep the
      // whole patch here, their one-sided values come from
      // recover_sided_gradients.
      int side = -1;
      if (topo.n_sides() > 1) {
        topo.vertex_sides(v, sides);
        if (sides.size() == 1) side = sides[0];
      }
      LocalFit lf = vertex_fit(patches, mesh, v, degree, first, degree == 2 ? 7 : 12, x, f, side);
      if (!lf.ok) continue;  // keep the averaged value
      const auto gv = lf.gradient(mesh.points[v]);
      g[0][v] = gv[0];
      g[1][v] = gv[1];
      if (u.degree == 2) fits[v] = std::move(lf);
    }
    if (split) {
      mpi_allgather_blocks(g[0].data(), nv, 1);
      mpi_allgather_blocks(g[1].data(), nv, 1);
    }
    if (u.degree == 2) {
      // Edge midpoints: the mean of the endpoint fits evaluated there.
      std::array<std::vector<double>, 2> ge{std::vector<double>(topo.edges().size()),
                                            std::vector<double>(topo.edges().size())};
      for (std::size_t e = 0; e < topo.edges().size(); ++e) {
        const auto& ed = topo.edges()[e];
        const Point2& p = mesh.points[ed[0]];
        const Point2& q = mesh.points[ed[1]];
        const Point2 m{0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])};
        double sx = 0, sy = 0;
        int n = 0;
        for (int z : ed)
          if (fits[z].ok) {
            const auto gm = fits[z].gradient(m);
            sx += gm[0];
            sy += gm[1];
            ++n;
          }
        if (n == 0) {
          sx = 0.5 * (g[0][ed[0]] + g[0][ed[1]]);
          sy = 0.5 * (g[1][ed[0]] + g[1][ed[1]]);
          n = 1;
        }
        ge[0][e] = sx / n;
        ge[1][e] = sy / n;
      }
      g[0].insert(g[0].end(), ge[0].begin(), ge[0].end());
      g[1].insert(g[1].end(), ge[1].begin(), ge[1].end());
    }
    return g;
  }
  if (u.degree == 2) {
    // Averaging for P2: element gradients averaged at vertices and midpoints.
    std::array<std::vector<double>, 2> ge{std::vector<double>(topo.edges().size(), 0.0),
                                          std::vector<double>(topo.edges().size(), 0.0)};
    std::vector<double> w(topo.edges().size(), 0.0);
    for (int t = 0; t < mesh.n_triangles(); ++t) {
      const double area = geometry(mesh, t).area;
      for (int i = 0; i < 3; ++i) {
        std::array<double, 3> b{0, 0, 0};
        b[i] = b[(i + 1) % 3] = 0.5;
        const auto gt = field_gradient(topo, u, t, b);
        const int e = topo.triangle_edge(t, i);
        ge[0][e] += area * gt[0];
        ge[1][e] += area * gt[1];
        w[e] += area;
      }
    }
    for (std::size_t e = 0; e < w.size(); ++e) {
      ge[0][e] /= w[e];
      ge[1][e] /= w[e];
    }
    g[0].insert(g[0].end(), ge[0].begin(), ge[0].end());
    g[1].insert(g[1].end(), ge[1].begin(), ge[1].end());
  }
  return g;
}

SidedGradients recover_sided_gradients(const MeshTopology& topo, const NodalField& u,
                                       GradientRecovery method) {
  SidedGradients out;
  if (topo.n_sides() == 1 || method != GradientRecovery::Ppr || u.degree != 1) return out;
  check_field(topo, u);
  const Mesh& mesh = topo.mesh();
  PatchCollector patches(topo, u);
  std::vector<Point2> x;
  std::vector<double> f;
  std::vector<int> sides;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    topo.vertex_sides(v, sides);
    if (sides.size() < 2) continue;
    for (const int sd : sides) {
      // One-sided, like a boundary vertex's patch: from two rings.
      const LocalFit lf = vertex_fit(patches, mesh, v, 2, 2, 12, x, f, sd);
      if (lf.ok) out[{v, sd}] = lf.gradient(mesh.points[v]);
    }
  }
  return out;
}

std::vector<Tensor2> recover_hessian(const MeshTopology& topo, const NodalField& u,
                                     HessianRecovery method, bool collective) {
  check_field(topo, u);
  const Mesh& mesh = topo.mesh();
  const int nv = mesh.n_vertices();
  std::vector<Tensor2> H(nv, Tensor2{0, 0, 0});
  if (method == HessianRecovery::LeastSquares) {
    // Quadratic fit on two rings (P1; noisy nodal data needs the larger
    // patch), or the Hessian of the cubic fit on one ring (P2).
    PatchCollector patches(topo, u);
    std::vector<Point2> x;
    std::vector<double> f;
    const int degree = u.degree + 1;
    const int first = u.degree == 1 ? 2 : 1;
    std::vector<int> sides;
    const IndexBlock block = collective ? mpi_own_block(nv) : IndexBlock{0, nv};
    for (int v = block.first; v < block.last; ++v) {
      if (topo.n_sides() == 1) {
        const LocalFit lf =
            vertex_fit(patches, mesh, v, degree, first, degree == 2 ? 12 : 16, x, f);
        if (lf.ok) H[v] = lf.hessian();
        continue;
      }
      // Interfaces: u's gradient jumps across them (a kink the interface-
      // conforming mesh represents exactly), so a patch across one sees a
      // curvature that is not there. Fit each side on its own; an interface
      // vertex keeps the side with the largest curvature.
      topo.vertex_sides(v, sides);
      double largest = -1;
      for (const int sd : sides) {
        const LocalFit lf =
            vertex_fit(patches, mesh, v, degree, first, degree == 2 ? 12 : 16, x, f, sd);
        if (!lf.ok) continue;
        const Tensor2 h = lf.hessian();
        const EigenDecomposition e = eigen(h);
        const double size = std::max(std::abs(e.lambda1), std::abs(e.lambda2));
        if (size > largest) largest = size, H[v] = h;
      }
    }
    if (collective) {
      std::vector<double> flat(3 * static_cast<std::size_t>(nv));
      for (int v = block.first; v < block.last; ++v)
        flat[3 * v] = H[v].m11, flat[3 * v + 1] = H[v].m12, flat[3 * v + 2] = H[v].m22;
      mpi_allgather_blocks(flat.data(), nv, 3);
      for (int v = 0; v < nv; ++v) H[v] = Tensor2{flat[3 * v], flat[3 * v + 1], flat[3 * v + 2]};
    }
    return H;
  }
  // Double L² projection (lumped): P1 gradients averaged to the vertices, then
  // the gradients of that field averaged again (P2: the element Hessians
  // averaged once).
  std::vector<double> w(nv, 0.0);
  if (u.degree == 1) {
    const auto g = averaged_gradient(topo, u);
    const NodalField gx{1, g[0], {}}, gy{1, g[1], {}};
    for (int t = 0; t < mesh.n_triangles(); ++t) {
      const double area = geometry(mesh, t).area;
      const std::array<double, 3> c{1.0 / 3, 1.0 / 3, 1.0 / 3};
      const auto dgx = field_gradient(topo, gx, t, c);
      const auto dgy = field_gradient(topo, gy, t, c);
      const Tensor2 Ht{dgx[0], 0.5 * (dgx[1] + dgy[0]), dgy[1]};
      for (int v : mesh.triangles[t]) {
        H[v] = H[v] + area * Ht;
        w[v] += area;
      }
    }
  } else {
    for (int t = 0; t < mesh.n_triangles(); ++t) {
      const double area = geometry(mesh, t).area;
      const Tensor2 Ht = field_hessian(topo, u, t);
      for (int v : mesh.triangles[t]) {
        H[v] = H[v] + area * Ht;
        w[v] += area;
      }
    }
  }
  for (int v = 0; v < nv; ++v) H[v] = (1.0 / w[v]) * H[v];
  // Boundary vertices see a one-sided patch: take the mean of their interior neighbours.
  std::vector<Tensor2> Hb = H;
  for (int v = 0; v < nv; ++v) {
    if (mesh.vertex_kinds[v] == VertexKind::Interior) continue;
    Tensor2 s{0, 0, 0};
    int n = 0;
    for (const int* t = topo.triangles_begin(v); t != topo.triangles_end(v); ++t)
      for (int z : mesh.triangles[*t])
        if (mesh.vertex_kinds[z] == VertexKind::Interior) {
          s = s + H[z];
          ++n;
        }
    if (n > 0) Hb[v] = (1.0 / n) * s;
  }
  return Hb;
}

std::vector<CubicForm> recover_third_derivatives(const MeshTopology& topo, const NodalField& u) {
  check_field(topo, u);
  const Mesh& mesh = topo.mesh();
  const int nv = mesh.n_vertices();
  std::vector<CubicForm> T(nv, CubicForm{0, 0, 0, 0});
  PatchCollector patches(topo, u);
  std::vector<Point2> x;
  std::vector<double> f;
  const int first = u.degree == 1 ? 2 : 1;
  for (int v = 0; v < nv; ++v) {
    const LocalFit lf = vertex_fit(patches, mesh, v, 3, first, 16, x, f);
    if (lf.ok) T[v] = lf.third();
  }
  return T;
}

}  // namespace coadapt
