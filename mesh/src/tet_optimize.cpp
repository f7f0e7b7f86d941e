#include "tet_optimize.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace coadapt::detail {

namespace {

inline Point3 sub(const Point3& a, const Point3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Point3& a, const Point3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double norm(const Point3& a) { return std::sqrt(dot(a, a)); }

double quality(const Delaunay3& dt, const std::array<int, 4>& v) {
  return min_dihedral_sine(dt.point(v[0]), dt.point(v[1]), dt.point(v[2]), dt.point(v[3]));
}

/// The tetrahedra around edge (a, b): rotation through the faces that
/// hold the edge, from a tetrahedron containing it (any, found from the
/// star of a when `start` does not hold it). Empty when the ring is open.
void edge_ring(const Delaunay3& dt, int a, int b, std::vector<int>& ring, int start = -1) {
  ring.clear();
  auto holds = [&](int t) {
    const auto& v = dt.tet(t).v;
    return (v[0] == a || v[1] == a || v[2] == a || v[3] == a) &&
           (v[0] == b || v[1] == b || v[2] == b || v[3] == b);
  };
  if (start < 0 || !dt.alive(start) || !holds(start)) {
    static thread_local std::vector<int> star;
    dt.vertex_star(a, star);
    start = -1;
    for (const int t : star)
      if (holds(t)) {
        start = t;
        break;
      }
    if (start < 0) return;
  }
  // x, y: the other two vertices of the current tetrahedron; cross the
  // face opposite x (it holds a, b, y).
  int x = -1, y = -1;
  for (const int v : dt.tet(start).v)
    if (v != a && v != b) (x < 0 ? x : y) = v;
  int cur = start;
  ring.push_back(start);
  for (int steps = 0; steps < 128; ++steps) {
    const auto& v = dt.tet(cur).v;
    int ix = 0;
    while (v[ix] != x) ++ix;
    const int n = dt.tet(cur).n[ix];
    if (n < 0) {
      ring.clear();
      return;
    }
    const int u = n >> 2;
    if (u == start) return;
    ring.push_back(u);
    int z = -1;
    for (const int w : dt.tet(u).v)
      if (w != a && w != b && w != y) z = w;
    x = y;
    y = z;
    cur = u;
  }
  ring.clear();  // not closed within 128 steps: leave it
}

/// May the edge (a, b) with this ring be removed? Same tag, not a segment,
/// no surface face through it.
bool removable(const Delaunay3& dt, int a, int b, const std::vector<int>& ring,
               const SliverGuards& g) {
  if (g.segment(a, b)) return false;
  const int tag = dt.tag(ring[0]);
  if (tag <= 0 && !g.outside_too) return false;
  for (const int t : ring) {
    if (dt.tag(t) != tag) return false;
    const auto& v = dt.tet(t).v;
    for (int i = 0; i < 4; ++i)
      if (v[i] != a && v[i] != b && g.constraint_face(t, i)) return false;
  }
  return true;
}

bool apply_if_better(Delaunay3& dt, const std::vector<int>& old,
                     std::vector<std::array<int, 4>>& fresh, bool force) {
  // Each new tetrahedron contains one of the region's outer faces; it is
  // valid when its fourth vertex lies on the inner side of that face
  // (exact). All valid with the same boundary: a tiling of the region.
  std::vector<std::array<int, 3>> outer;
  for (const int t : old)
    for (int i = 0; i < 4; ++i) {
      const int n = dt.tet(t).n[i];
      if (n >= 0 && std::find(old.begin(), old.end(), n >> 2) != old.end()) continue;
      const auto& v = dt.tet(t).v;
      outer.push_back({v[kTetFace[i][0]], v[kTetFace[i][1]], v[kTetFace[i][2]]});
    }
  double q_old = 1, q_new = 1;
  for (const int t : old) q_old = std::min(q_old, quality(dt, dt.tet(t).v));
  for (auto& q : fresh) {
    bool placed = false;
    for (const auto& f : outer) {
      int x = -1, in = 0;
      for (const int v : q) {
        if (v == f[0] || v == f[1] || v == f[2])
          ++in;
        else
          x = v;
      }
      if (in != 3) continue;
      if (orient3d(dt.point(f[0]), dt.point(f[1]), dt.point(f[2]), dt.point(x)) <= 0) return false;
      q = {f[0], f[1], f[2], x};
      placed = true;
      break;
    }
    if (!placed) return false;
    q_new = std::min(q_new, quality(dt, q));
  }
  if (!force && !(q_new > q_old * 1.0001)) return false;
  dt.replace_tets(old, fresh);
  return true;
}

}  // namespace

double min_dihedral_sine(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  // sin θ at edge (i, j) = 3 V |e_ij| / (2 A_k A_l), faces k, l the two
  // containing the edge.
  const Point3 p[4] = {a, b, c, d};
  const double V = std::abs(dot(sub(b, a), cross(sub(c, a), sub(d, a)))) / 6;
  double A[4];
  const int f[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  for (int k = 0; k < 4; ++k)
    A[k] = 0.5 * norm(cross(sub(p[f[k][1]], p[f[k][0]]), sub(p[f[k][2]], p[f[k][0]])));
  double s = 1;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int k = -1, l = -1;
      for (int m = 0; m < 4; ++m)
        if (m != i && m != j) (k < 0 ? k : l) = m;
      const double denom = 2 * A[k] * A[l];
      if (!(denom > 0)) return 0;
      s = std::min(s, 3 * V * norm(sub(p[i], p[j])) / denom);
    }
  return s;
}

bool flip23(Delaunay3& dt, int t, int face, const SliverGuards& g, bool force) {
  const int n = dt.tet(t).n[face];
  if (n < 0) return false;
  const int u = n >> 2, j = n & 3;
  if ((dt.tag(t) <= 0 && !g.outside_too) || dt.tag(u) != dt.tag(t) || g.constraint_face(t, face))
    return false;
  const auto& v = dt.tet(t).v;
  const int a = v[kTetFace[face][0]], b = v[kTetFace[face][1]], c = v[kTetFace[face][2]];
  const int d = v[face], e = dt.tet(u).v[j];
  // The new edge (d, e) must cross the face's interior: the three new
  // tetrahedra then all have the same orientation.
  const Point3 &pa = dt.point(a), &pb = dt.point(b), &pc = dt.point(c), &pd = dt.point(d),
               &pe = dt.point(e);
  const int o1 = orient3d(pd, pe, pa, pb), o2 = orient3d(pd, pe, pb, pc),
            o3 = orient3d(pd, pe, pc, pa);
  if (o1 == 0 || o1 != o2 || o2 != o3) return false;
  std::vector<std::array<int, 4>> fresh = {{d, e, a, b}, {d, e, b, c}, {d, e, c, a}};
  return apply_if_better(dt, {t, u}, fresh, force);
}

bool flip32(Delaunay3& dt, int a, int b, const SliverGuards& g, bool force, int start) {
  static thread_local std::vector<int> ring;
  edge_ring(dt, a, b, ring, start);
  if (ring.size() != 3 || !removable(dt, a, b, ring, g)) return false;
  std::vector<int> others;
  for (const int t : ring)
    for (const int v : dt.tet(t).v)
      if (v != a && v != b && std::find(others.begin(), others.end(), v) == others.end())
        others.push_back(v);
  if (others.size() != 3) return false;
  const int c = others[0], d = others[1], e = others[2];
  // a and b on opposite sides of the plane (c, d, e).
  const int oa = orient3d(dt.point(c), dt.point(d), dt.point(e), dt.point(a));
  const int ob = orient3d(dt.point(c), dt.point(d), dt.point(e), dt.point(b));
  if (oa == 0 || ob == 0 || oa == ob) return false;
  std::vector<std::array<int, 4>> fresh = {{c, d, e, a}, {c, d, e, b}};
  return apply_if_better(dt, ring, fresh, force);
}

bool flip44(Delaunay3& dt, int a, int b, const SliverGuards& g, bool force, int start) {
  static thread_local std::vector<int> ring;
  edge_ring(dt, a, b, ring, start);
  if (ring.size() != 4 || !removable(dt, a, b, ring, g)) return false;
  // The ring's four other vertices in cyclic order: consecutive ones share
  // a tetrahedron.
  std::vector<std::array<int, 2>> pairs;
  for (const int t : ring) {
    std::array<int, 2> p{-1, -1};
    for (const int v : dt.tet(t).v)
      if (v != a && v != b) (p[0] < 0 ? p[0] : p[1]) = v;
    pairs.push_back(p);
  }
  std::vector<int> cyc{pairs[0][0], pairs[0][1]};
  std::vector<char> used(4, 0);
  used[0] = 1;
  while (cyc.size() < 4) {
    bool grown = false;
    for (int k = 0; k < 4 && !grown; ++k) {
      if (used[k]) continue;
      if (pairs[k][0] == cyc.back() || pairs[k][1] == cyc.back()) {
        cyc.push_back(pairs[k][0] == cyc.back() ? pairs[k][1] : pairs[k][0]);
        used[k] = 1;
        grown = true;
      }
    }
    if (!grown) return false;
  }
  // The four new tetrahedra around one diagonal of the ring quadrilateral
  // (both tried): (c0, c2) or (c1, c3); the quadrilateral must be planar
  // enough for them to be valid, which the orientation tests decide.
  bool applied = false;
  for (int s = 0; s < 2 && !applied; ++s) {
    const int p = cyc[s], q = cyc[s + 2], r1 = cyc[s + 1], r2 = cyc[(s + 3) % 4];
    std::vector<std::array<int, 4>> fresh = {
        {p, q, r1, a}, {p, q, r1, b}, {p, q, r2, a}, {p, q, r2, b}};
    applied = apply_if_better(dt, ring, fresh, force);
    if (applied) return true;
  }
  return false;
}

namespace {

/// Moves vertex v to a better place for its star: away from the face
/// opposite it in its worst tetrahedron, or to the centroid of its
/// neighbours; the best candidate that raises the star's minimum wins.
bool move_vertex(Delaunay3& dt, int v) {
  static thread_local std::vector<int> star;
  dt.vertex_star(v, star);
  if (star.empty()) return false;
  const int tag = dt.tag(star[0]);
  for (const int t : star)
    if (dt.tag(t) != tag || dt.has_super_vertex(t)) return false;
  const Point3 p0 = dt.point(v);
  auto star_quality = [&](const Point3& p) {
    dt.points()[v] = p;
    double q = 1;
    for (const int t : star) {
      const auto& w = dt.tet(t).v;
      if (orient3d(dt.point(w[0]), dt.point(w[1]), dt.point(w[2]), dt.point(w[3])) <= 0) {
        q = -1;
        break;
      }
      q = std::min(q, quality(dt, w));
    }
    dt.points()[v] = p0;
    return q;
  };
  const double q0 = star_quality(p0);
  int worst = star[0];
  double qw = 2, len = 0;
  Point3 centroid{0, 0, 0};
  int count = 0;
  for (const int t : star) {
    const double q = quality(dt, dt.tet(t).v);
    if (q < qw) qw = q, worst = t;
    for (const int w : dt.tet(t).v)
      if (w != v) {
        for (int k = 0; k < 3; ++k) centroid[k] += dt.point(w)[k];
        len += norm(sub(dt.point(w), p0));
        ++count;
      }
  }
  for (double& c : centroid) c /= count;
  len /= count;
  std::vector<Point3> cand{centroid};
  {
    const auto& w = dt.tet(worst).v;
    int i = 0;
    while (w[i] != v) ++i;
    const Point3 &a = dt.point(w[kTetFace[i][0]]), &b = dt.point(w[kTetFace[i][1]]),
                 &c = dt.point(w[kTetFace[i][2]]);
    Point3 n = cross(sub(b, a), sub(c, a));
    const double nn = norm(n);
    if (nn > 0)
      for (double& x : n) x /= nn;  // v lies on the positive side
    for (const double s : {0.02, 0.05, 0.1, 0.2})
      cand.push_back({p0[0] + s * len * n[0], p0[1] + s * len * n[1], p0[2] + s * len * n[2]});
    for (const double s : {0.25, 0.5})
      cand.push_back({p0[0] + s * (centroid[0] - p0[0]), p0[1] + s * (centroid[1] - p0[1]),
                      p0[2] + s * (centroid[2] - p0[2])});
  }
  double best = q0;
  Point3 bp = p0;
  for (const auto& c : cand) {
    const double q = star_quality(c);
    if (q > best * 1.0001) best = q, bp = c;
  }
  if (bp == p0) return false;
  dt.points()[v] = bp;
  dt.delaunay = false;
  return true;
}

}  // namespace

bool insert_to_improve(Delaunay3& dt, int t, const SliverGuards& g) {
  const auto v = dt.tet(t).v;
  const int tag = dt.tag(t);
  if (tag <= 0) return false;
  const double q_old = quality(dt, v);
  Point3 p[4];
  double len = 0;
  for (int k = 0; k < 4; ++k) p[k] = dt.point(v[k]);
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) len += norm(sub(p[i], p[j])) / 6;
  std::vector<Point3> cand{{(p[0][0] + p[1][0] + p[2][0] + p[3][0]) / 4,
                            (p[0][1] + p[1][1] + p[2][1] + p[3][1]) / 4,
                            (p[0][2] + p[1][2] + p[2][2] + p[3][2]) / 4}};
  for (int i = 0; i < 4; ++i) {
    if (!g.constraint_face(t, i)) continue;
    const Point3 &a = p[kTetFace[i][0]], &b = p[kTetFace[i][1]], &c = p[kTetFace[i][2]];
    Point3 n = cross(sub(b, a), sub(c, a));  // towards the tetrahedron (v_i's side)
    const double nn = norm(n);
    if (!(nn > 0)) continue;
    const Point3 m{(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    for (const double s : {0.3, 0.6})
      cand.push_back(
          {m[0] + s * len * n[0] / nn, m[1] + s * len * n[1] / nn, m[2] + s * len * n[2] / nn});
  }
  // A cap (two surface faces meeting at a flat crease): points above the
  // crease's midpoint split its dihedral angle.
  {
    std::vector<int> faces;
    for (int i = 0; i < 4; ++i)
      if (g.constraint_face(t, i)) faces.push_back(i);
    if (faces.size() == 2) {
      // The crease is the edge opposite the two faces' own vertices.
      const int i = faces[0], j = faces[1];
      int a = -1, b = -1;
      for (int k = 0; k < 4; ++k)
        if (k != i && k != j) (a < 0 ? a : b) = k;
      Point3 n{0, 0, 0};
      for (const int f : faces) {
        const Point3 &x = p[kTetFace[f][0]], &y = p[kTetFace[f][1]], &z = p[kTetFace[f][2]];
        Point3 m = cross(sub(y, x), sub(z, x));
        const double l = norm(m);
        for (int k = 0; k < 3; ++k) n[k] += l > 0 ? m[k] / l : 0;
      }
      const double nn = norm(n);
      const Point3 mid{0.5 * (p[a][0] + p[b][0]), 0.5 * (p[a][1] + p[b][1]),
                       0.5 * (p[a][2] + p[b][2])};
      const double lab = norm(sub(p[a], p[b]));
      if (nn > 0)
        for (const double s : {0.15, 0.3, 0.5})
          cand.push_back({mid[0] + s * lab * n[0] / nn, mid[1] + s * lab * n[1] / nn,
                          mid[2] + s * lab * n[2] / nn});
    }
  }
  dt.blocked = g.constraint_face;
  std::vector<int> cav, bnd, best_cav, best_bnd;
  double best = q_old;
  Point3 best_p{};
  for (const auto& c : cand) {
    const int loc = dt.locate(c, t);
    if (dt.tag(loc) != tag) continue;
    bool on_vertex = false;
    for (const int w : dt.tet(loc).v) on_vertex |= dt.point(w) == c;
    if (on_vertex || !dt.cavity(c, loc, cav, bnd)) continue;
    // The cavity must be one region, hold t, and no blocked face inside it.
    bool ok = std::find(cav.begin(), cav.end(), t) != cav.end();
    for (const int u : cav) ok &= dt.tag(u) == tag;
    std::sort(cav.begin(), cav.end());
    double q_new = 1, q_cav = 1;
    for (const int bf : bnd) {
      if (!ok) break;
      const int n = dt.tet(bf >> 2).n[bf & 3];
      if (n >= 0 && std::binary_search(cav.begin(), cav.end(), n >> 2)) ok = false;
      const auto& w = dt.tet(bf >> 2).v;
      const int i = bf & 3;
      q_new = std::min(q_new,
                       min_dihedral_sine(dt.point(w[kTetFace[i][0]]), dt.point(w[kTetFace[i][1]]),
                                         dt.point(w[kTetFace[i][2]]), c));
    }
    if (!ok) continue;
    for (const int u : cav) q_cav = std::min(q_cav, quality(dt, dt.tet(u).v));
    if (q_new > best * 1.0001 && q_new > q_cav * 1.0001) {
      best = q_new;
      best_p = c;
      best_cav = cav;
      best_bnd = bnd;
    }
  }
  dt.blocked = nullptr;
  if (best_cav.empty()) return false;
  const int vp = dt.add_vertex(best_p);
  dt.fill_cavity(vp, best_cav, best_bnd);
  dt.delaunay = false;
  if (g.added) g.added(vp);
  return true;
}

SliverStats remove_slivers(Delaunay3& dt, const SliverGuards& g, double target_degrees,
                           int passes) {
  SliverStats st;
  const double target = std::sin(target_degrees * 3.14159265358979323846 / 180);
  std::size_t previous_bad = ~std::size_t{0};
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<std::pair<int, std::array<int, 4>>> bad;
    for (int t = 0; t < static_cast<int>(dt.tets().size()); ++t)
      if (dt.alive(t) && dt.tag(t) > 0 && quality(dt, dt.tet(t).v) < target)
        bad.emplace_back(t, dt.tet(t).v);
    // Where there are many, stop when a pass lowers the count by less
    // than 2 %: the rest are beyond these operations, and trying them
    // again costs without end.
    if (bad.empty() || (previous_bad != ~std::size_t{0} && previous_bad > 500 &&
                        static_cast<double>(bad.size()) > 0.98 * static_cast<double>(previous_bad)))
      break;
    previous_bad = bad.size();
    ++st.passes;
    int changed = 0;
    for (const auto& [t, verts] : bad) {
      if (!dt.alive(t) || dt.tet(t).v != verts) continue;
      bool done = false;
      for (int i = 0; i < 4 && !done; ++i) done = flip23(dt, t, i, g) && ++st.flips23;
      for (int i = 0; i < 4 && !done; ++i)
        for (int j = i + 1; j < 4 && !done; ++j) {
          done = flip32(dt, verts[i], verts[j], g, false, t) && ++st.flips32;
          if (!done) done = flip44(dt, verts[i], verts[j], g, false, t) && ++st.flips44;
        }
      for (int i = 0; i < 4 && !done; ++i)
        if (g.movable(verts[i])) done = move_vertex(dt, verts[i]) && ++st.moves;
      if (!done) done = insert_to_improve(dt, t, g) && ++st.insertions;
      changed += done;
    }
    if (changed == 0) break;
  }
  return st;
}

}  // namespace coadapt::detail
