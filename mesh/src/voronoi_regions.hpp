// The anisotropic Voronoi regions of a triangle's vertices inside the
// triangle, for M constant on it: the moments the ACVT integrates
// (internal to coadapt_mesh; tested against each other in test_work_mesh).
#pragma once

#include "coadapt/mesh/metric.hpp"

namespace coadapt::detail {

/// Area, first and second moments about the generator (y − z) of a
/// region, accumulated unscaled: area = a2/2, ∫(y−z) = s6/6, ∫(y−z)(y−z)ᵀ = c24/24.
struct RegionMoments {
  double a2 = 0, sx6 = 0, sy6 = 0, cxx24 = 0, cxy24 = 0, cyy24 = 0;
  /// Adds triangle (0, a, b) in coordinates relative to the generator.
  void add(double ax, double ay, double bx, double by) {
    const double d = ax * by - ay * bx;  // twice its area
    const double cx = ax + bx, cy = ay + by;
    a2 += d;
    sx6 += d * cx;
    sy6 += d * cy;
    cxx24 += d * (ax * ax + bx * bx + cx * cx);
    cxy24 += d * (ax * ay + bx * by + cx * cy);
    cyy24 += d * (ay * ay + by * by + cy * cy);
  }
  /// 24 M : ∫(y−z)(y−z)ᵀ, i.e. 24 × the region's energy for ρ = 1.
  double energy24(const Tensor2& M) const {
    return M.m11 * cxx24 + 2 * M.m12 * cxy24 + M.m22 * cyy24;
  }
};

/// The region of z in triangle (z, pj, pk) by clipping: the triangle cut by
/// the metric bisectors {y : 2 (q − z)ᵀ M y ≤ qᵀMq − zᵀMz} for q = pj, pk.
/// Any positively oriented triangle, any SPD M.
inline RegionMoments clipped_region(const Point2& z, const Point2& pj, const Point2& pk,
                                    const Tensor2& M) {
  RegionMoments mo;
  // In coordinates relative to z the bisector of q is 2 dᵀM y ≤ dᵀMd, d = q − z.
  double px[8] = {0, pj[0] - z[0], pk[0] - z[0]}, py[8] = {0, pj[1] - z[1], pk[1] - z[1]};
  double tx[8], ty[8];
  int np = 3;
  const double dj[2] = {pj[0] - z[0], pj[1] - z[1]}, dk[2] = {pk[0] - z[0], pk[1] - z[1]};
  for (const double* d : {dj, dk}) {
    const double nx = 2 * (M.m11 * d[0] + M.m12 * d[1]), ny = 2 * (M.m12 * d[0] + M.m22 * d[1]);
    const double rhs = M.quad(d[0], d[1]);
    int nt = 0;
    for (int q = 0; q < np; ++q) {
      const int r = (q + 1) % np;
      const double fp = nx * px[q] + ny * py[q] - rhs, fq = nx * px[r] + ny * py[r] - rhs;
      if (fp <= 0) tx[nt] = px[q], ty[nt++] = py[q];
      if ((fp < 0) != (fq < 0) && fp != fq) {
        const double s = fp / (fp - fq);
        if (s > 0 && s < 1)
          tx[nt] = px[q] + s * (px[r] - px[q]), ty[nt++] = py[q] + s * (py[r] - py[q]);
      }
    }
    np = nt;
    for (int q = 0; q < np; ++q) px[q] = tx[q], py[q] = ty[q];
    if (np == 0) return mo;
  }
  // The generator (the origin) stays first: fan from it.
  for (int q = 1; q + 1 < np; ++q)
    mo.add(px[q] - px[0], py[q] - py[0], px[q + 1] - px[0], py[q + 1] - py[0]);
  return mo;
}

/// The three regions of a positively oriented triangle (o, j, k) obtuse at
/// o in M (d_jᵀ M d_k < 0, d = vertex − o), in closed form. The metric
/// circumcentre lies beyond edge jk, so the bisector of o and j crosses jk
/// at s_j = j + t_j (k − j), t_j = q_j / (2 (q_j − q_jk)) < 1/2 (and
/// likewise s_k): j's region is the triangle (j, s_j, m_oj), k's is
/// (k, m_ok, s_k), and o's the pentagon (o, m_oj, s_j, s_k, m_ok); the
/// bisector of j and k stays outside the triangle. False (nothing written)
/// unless the triangle is obtuse at o with a positive area.
inline bool obtuse_regions(const Point2& o, const Point2& j, const Point2& k, const Tensor2& M,
                           RegionMoments& ro, RegionMoments& rj, RegionMoments& rk) {
  const double djx = j[0] - o[0], djy = j[1] - o[1], dkx = k[0] - o[0], dky = k[1] - o[1];
  const double qj = M.quad(djx, djy), qk = M.quad(dkx, dky);
  const double qjk = M.m11 * djx * dkx + M.m12 * (djx * dky + djy * dkx) + M.m22 * djy * dky;
  if (!(qjk < 0) || !(djx * dky - djy * dkx > 0)) return false;
  const double tj = qj / (2 * (qj - qjk)), tk = qk / (2 * (qk - qjk));
  // Relative to o: s_j = d_j + t_j (d_k − d_j), s_k = d_k + t_k (d_j − d_k).
  const double ex = dkx - djx, ey = dky - djy;
  const double sjx = djx + tj * ex, sjy = djy + tj * ey;
  const double skx = dkx - tk * ex, sky = dky - tk * ey;
  const double mjx = 0.5 * djx, mjy = 0.5 * djy, mkx = 0.5 * dkx, mky = 0.5 * dky;
  ro = RegionMoments{};
  ro.add(mjx, mjy, sjx, sjy);
  ro.add(sjx, sjy, skx, sky);
  ro.add(skx, sky, mkx, mky);
  rj = RegionMoments{};
  rj.add(sjx - djx, sjy - djy, mjx - djx, mjy - djy);
  rk = RegionMoments{};
  rk.add(mkx - dkx, mky - dky, skx - dkx, sky - dky);
  return true;
}

}  // namespace coadapt::detail
