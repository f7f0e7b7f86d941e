// Gradient and Hessian recovery and the ZZ indicator on tetrahedra.
#include "coadapt/adapt/recovery3.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "coadapt/common/error.hpp"
#include "tet_geometry.hpp"

namespace coadapt {

VolumeTopology::VolumeTopology(const VolumeMesh& mesh) : mesh_(mesh) {
  offset_.assign(mesh.n_vertices() + 1, 0);
  for (const auto& t : mesh.tetrahedra)
    for (const int v : t) ++offset_[v + 1];
  for (int v = 0; v < mesh.n_vertices(); ++v) offset_[v + 1] += offset_[v];
  index_.resize(offset_.back());
  std::vector<int> fill(offset_.begin(), offset_.end() - 1);
  for (int t = 0; t < mesh.n_tetrahedra(); ++t)
    for (const int v : mesh.tetrahedra[t]) index_[fill[v]++] = t;
}

using detail::element_gradient;
using detail::TetGeometry;

Recovered3 recover_derivatives3(const VolumeTopology& topo, const std::vector<double>& u) {
  const VolumeMesh& m = topo.mesh();
  COADAPT_CHECK(static_cast<int>(u.size()) == m.n_vertices(), "field has ", u.size(),
                " values for ", m.n_vertices(), " vertices");
  Recovered3 out;
  out.gradient.resize(m.n_vertices());
  out.hessian.resize(m.n_vertices());
  std::vector<int> mark(m.n_vertices(), -1), patch, frontier, next;
  std::vector<char> on_surface(m.n_vertices(), 0);
  for (const auto& f : m.triangles)
    for (const int v : f) on_surface[v] = 1;
  if (m.triangles.empty()) {
    // No listed faces: the hull's, faces of one tetrahedron.
    std::map<std::array<int, 3>, int> count;
    for (const auto& t : m.tetrahedra)
      for (int i = 0; i < 4; ++i) {
        std::array<int, 3> f{t[(i + 1) % 4], t[(i + 2) % 4], t[(i + 3) % 4]};
        std::sort(f.begin(), f.end());
        ++count[f];
      }
    for (const auto& [f, c] : count)
      if (c == 1)
        for (const int v : f) on_surface[v] = 1;
  }
  for (int v = 0; v < m.n_vertices(); ++v) {
    patch.assign(1, v);
    frontier.assign(1, v);
    mark[v] = v;
    bool done = false;
    for (int rings = 1; rings <= 3 && !done; ++rings) {
      next.clear();
      for (const int w : frontier)
        for (const int* t = topo.tetrahedra_begin(w); t != topo.tetrahedra_end(w); ++t)
          for (const int z : m.tetrahedra[*t])
            if (mark[z] != v) {
              mark[z] = v;
              patch.push_back(z);
              next.push_back(z);
            }
      frontier.swap(next);
      // 10 unknowns and some slack; a boundary vertex's one-sided ring is
      // too thin for a quadratic, whose gradient it would extrapolate: two
      // rings there.
      if (rings < 3 && (patch.size() < 13 || (rings < 2 && on_surface[v]))) continue;
      // Coordinates ξ = J (x − x_v) with J = C^{-1/2} of the patch's covariance.
      const Point3& c = m.points[v];
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const int z : patch) {
        const Eigen::Vector3d d(m.points[z][0] - c[0], m.points[z][1] - c[1],
                                m.points[z][2] - c[2]);
        C += d * d.transpose();
      }
      C /= static_cast<double>(patch.size());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      if (!(es.eigenvalues()(0) > 1e-14 * es.eigenvalues()(2))) continue;
      const Eigen::Matrix3d J = es.operatorInverseSqrt();
      Eigen::MatrixXd A(patch.size(), 10);
      Eigen::VectorXd f(patch.size());
      for (std::size_t i = 0; i < patch.size(); ++i) {
        const int z = patch[i];
        const Eigen::Vector3d xi = J * Eigen::Vector3d(m.points[z][0] - c[0], m.points[z][1] - c[1],
                                                       m.points[z][2] - c[2]);
        A.row(i) << 1, xi[0], xi[1], xi[2], xi[0] * xi[0], xi[1] * xi[1], xi[2] * xi[2],
            xi[0] * xi[1], xi[0] * xi[2], xi[1] * xi[2];
        f[i] = u[z];
      }
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
      if (qr.rank() < 10) continue;
      // Ill-conditioned (points near a quadric's degenerate set): widen.
      const auto d = qr.matrixR().diagonal().cwiseAbs();
      if (rings < 3 && d.minCoeff() < 1e-3 * d.maxCoeff()) continue;
      const Eigen::VectorXd a = qr.solve(f);
      const Eigen::Vector3d g = J.transpose() * Eigen::Vector3d(a[1], a[2], a[3]);
      Eigen::Matrix3d H;
      H << 2 * a[4], a[7], a[8], a[7], 2 * a[5], a[9], a[8], a[9], 2 * a[6];
      const Eigen::Matrix3d Hx = J.transpose() * H * J;
      out.gradient[v] = {g[0], g[1], g[2]};
      out.hessian[v] = {Hx(0, 0), 0.5 * (Hx(0, 1) + Hx(1, 0)), 0.5 * (Hx(0, 2) + Hx(2, 0)),
                        Hx(1, 1), 0.5 * (Hx(1, 2) + Hx(2, 1)), Hx(2, 2)};
      done = true;
    }
    if (!done) {
      // A patch too small or flat for a quadratic (a tiny mesh): the
      // volume-weighted mean of the element gradients, no curvature.
      Point3 s{0, 0, 0};
      double w = 0;
      for (const int* t = topo.tetrahedra_begin(v); t != topo.tetrahedra_end(v); ++t) {
        const TetGeometry geo = detail::tet_geometry(m, *t);
        const Point3 d = element_gradient(m, u, *t, geo);
        for (int k = 0; k < 3; ++k) s[k] += geo.volume * d[k];
        w += geo.volume;
      }
      out.gradient[v] = {s[0] / w, s[1] / w, s[2] / w};
      out.hessian[v] = {0, 0, 0, 0, 0, 0};
    }
  }
  return out;
}

std::vector<double> zz_indicators3(const VolumeTopology& topo, const std::vector<double>& u,
                                   const std::vector<Point3>& gradient) {
  const VolumeMesh& m = topo.mesh();
  std::vector<double> eta(m.n_tetrahedra());
  for (int t = 0; t < m.n_tetrahedra(); ++t) {
    const TetGeometry geo = detail::tet_geometry(m, t);
    const Point3 d = element_gradient(m, u, t, geo);
    // ∫_K |L|² of a linear L with vertex values e_i is |K|/20 (Σ|e_i|² + |Σ e_i|²).
    double sum_sq = 0;
    Point3 sum{0, 0, 0};
    for (const int v : m.tetrahedra[t])
      for (int k = 0; k < 3; ++k) {
        const double e = gradient[v][k] - d[k];
        sum_sq += e * e;
        sum[k] += e;
      }
    const double s2 = sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2];
    eta[t] = std::sqrt(std::max(0.0, geo.volume * (sum_sq + s2) / 20));
  }
  return eta;
}

}  // namespace coadapt
