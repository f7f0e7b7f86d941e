// Du & Wang's constrained boundary recovery, after the conforming one: each
// Steiner point the conforming recovery put on the surface is split into two
// points moved off it, one to each side, and the surface around it is
// triangulated again without it; the surface's faces are then exactly the
// input triangles. Interior points that are not needed are suppressed by
// collapsing them onto a neighbour; those that stay (Schönhardt's prism needs
// one) are moved to the middle of their star. From then on the kernel's
// cavities never cross an input triangle (constrained Delaunay insertion),
// for the refinement and for each Lloyd iteration, which inserts the
// centroids into the stored boundary mesh.
#include <algorithm>

#include "coadapt/mesh/mesh.hpp"
#include "tet_mesher.hpp"

namespace coadapt::detail {

namespace {

Point3 unit(const Point3& a) {
  const double l = std::sqrt(dot(a, a));
  return {a[0] / l, a[1] / l, a[2] / l};
}

/// The triangulation of a simple planar polygon with the largest smallest
/// angle (dynamic programming over its diagonals, as for convex polygons;
/// each triangle must be oriented as the polygon, `sense`, and hold no other
/// polygon vertex, both by exact 2D orientation in the projection that drops
/// the normal's largest coordinate). Rounding slivers (three nearly collinear
/// points along a segment) come last, so they are avoided wherever the
/// polygon allows. False when no valid triangulation exists.
bool triangulate_polygon(const std::vector<int>& poly, const std::vector<Point3>& pts, int drop,
                         int sense, std::vector<std::array<int, 3>>& out) {
  const int m = static_cast<int>(poly.size());
  std::vector<Point2> q(m);
  for (int i = 0; i < m; ++i) {
    const Point3& p = pts[poly[i]];
    q[i] = drop == 0 ? Point2{p[1], p[2]} : drop == 1 ? Point2{p[2], p[0]} : Point2{p[0], p[1]};
  }
  auto quality = [&](int a, int b, int c) {
    if (orient2d(q[a], q[b], q[c]) != sense) return -1.0;
    for (int j = 0; j < m; ++j) {
      if (j == a || j == b || j == c) continue;
      if (orient2d(q[a], q[b], q[j]) != -sense && orient2d(q[b], q[c], q[j]) != -sense &&
          orient2d(q[c], q[a], q[j]) != -sense)
        return -1.0;
    }
    double worst = -1;  // the largest cosine: of the smallest angle
    const int v[3] = {poly[a], poly[b], poly[c]};
    for (int k = 0; k < 3; ++k) {
      const Point3 u = sub(pts[v[(k + 1) % 3]], pts[v[k]]), w = sub(pts[v[(k + 2) % 3]], pts[v[k]]);
      worst = std::max(worst, dot(u, w) / std::sqrt(dot(u, u) * dot(w, w)));
    }
    return 1 - worst;
  };
  // best[i][j]: the sub-polygon i..j closed by the diagonal (j, i).
  std::vector<double> best(static_cast<std::size_t>(m) * m, -1);
  std::vector<int> arg(static_cast<std::size_t>(m) * m, -1);
  auto at = [m](int i, int j) { return static_cast<std::size_t>(i) * m + j; };
  for (int i = 0; i + 1 < m; ++i) best[at(i, i + 1)] = 2;  // an edge: nothing to triangulate
  for (int len = 2; len < m; ++len)
    for (int i = 0; i + len < m; ++i) {
      const int j = i + len;
      for (int k = i + 1; k < j; ++k) {
        if (best[at(i, k)] < 0 || best[at(k, j)] < 0) continue;
        const double t = quality(i, k, j);
        if (t < 0) continue;
        const double v = std::min({t, best[at(i, k)], best[at(k, j)]});
        if (v > best[at(i, j)]) best[at(i, j)] = v, arg[at(i, j)] = k;
      }
    }
  if (best[at(0, m - 1)] < 0) return false;
  std::vector<std::pair<int, int>> stack{{0, m - 1}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (j - i < 2) continue;
    const int k = arg[at(i, j)];
    out.push_back({poly[i], poly[k], poly[j]});
    stack.emplace_back(i, k);
    stack.emplace_back(k, j);
  }
  return true;
}

}  // namespace

bool Mesher::tiles_cavity(const std::vector<int>& cav, const std::vector<std::array<int, 4>>& fresh,
                          int s) const {
  // Combinatorially: every outer face of the cavity is a face of exactly
  // one new tetrahedron, with the same orientation, and every other face of
  // the new ones is shared by two with opposite orientations. With every new
  // tetrahedron positive (checked by the caller) they tile the cavity.
  // Faces are keyed by their smallest vertex first; `up` says which way the
  // other two run.
  struct Use {
    std::array<int, 3> k;
    bool up;
    bool outer;
  };
  auto use = [](int a, int b, int c, bool outer) {
    while (a > b || a > c) {
      const int t = a;
      a = b, b = c, c = t;
    }
    return Use{{a, std::min(b, c), std::max(b, c)}, b < c, outer};
  };
  std::vector<Use> uses;
  for (const int t : cav) {
    const Tet& T = dt_.tet(t);
    for (int i = 0; i < 4; ++i) {
      const bool through_s =
          T.v[i] != s && (T.v[0] == s || T.v[1] == s || T.v[2] == s || T.v[3] == s);
      if (through_s) continue;  // inside the cavity
      const int nb = T.n[i];
      if (nb >= 0 && std::find(cav.begin(), cav.end(), nb >> 2) != cav.end()) continue;
      uses.push_back(use(T.v[kTetFace[i][0]], T.v[kTetFace[i][1]], T.v[kTetFace[i][2]], true));
    }
  }
  for (const auto& q : fresh)
    for (int i = 0; i < 4; ++i)
      uses.push_back(use(q[kTetFace[i][0]], q[kTetFace[i][1]], q[kTetFace[i][2]], false));
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) { return x.k < y.k; });
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    while (j < uses.size() && uses[j].k == uses[i].k) ++j;
    if (j - i != 2) return false;
    const Use &x = uses[i], &y = uses[i + 1];
    // An outer face and its new tetrahedron run it the same way; two new
    // tetrahedra sharing a face run it opposite ways.
    if ((x.outer || y.outer) ? (x.outer == y.outer || x.up != y.up) : x.up == y.up) return false;
    i = j;
  }
  return true;
}

bool Mesher::split_off_surface(int s) {
  dt_.vertex_star(s, star_);
  const std::vector<int> star = star_;
  const int n = static_cast<int>(star.size());
  auto index_of = [&](int t) {
    for (int k = 0; k < n; ++k)
      if (star[k] == t) return k;
    return -1;
  };
  // The surface faces through s split its star in two sides; each face is
  // kept oriented with side 0 on its positive side.
  struct SFace {
    int f;
    std::array<int, 3> v;
    int across;  // star index of the tetrahedron on side 1
  };
  std::vector<SFace> faces;
  std::vector<int> side(n, -1);
  int sides = 0;
  for (int k0 = 0; k0 < n; ++k0) {
    if (side[k0] >= 0) continue;
    if (sides == 2) return false;
    side[k0] = sides;
    std::vector<int> stack{k0};
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const Tet& T = dt_.tet(star[k]);
      for (int i = 0; i < 4; ++i) {
        if (T.v[i] == s) continue;  // the face opposite s is on the star's boundary
        const int u = T.n[i] < 0 ? -1 : index_of(T.n[i] >> 2);
        if (u < 0) return false;
        const std::array<int, 3> fv = {T.v[kTetFace[i][0]], T.v[kTetFace[i][1]],
                                       T.v[kTetFace[i][2]]};
        const int f = face_facet(fkey(fv[0], fv[1], fv[2]));
        if (f >= 0) {
          if (side[k] == 0) faces.push_back({f, fv, u});
          continue;
        }
        if (side[u] < 0) {
          side[u] = side[k];
          stack.push_back(u);
        }
      }
    }
    ++sides;
  }
  if (sides != 2 || faces.empty()) return false;
  for (const auto& F : faces)
    if (side[F.across] != 1) return false;

  // Per facet: the link of s (a cycle inside a facet, a path from one
  // subsegment's end to the other's on a segment), its new triangulation,
  // and the facet's unit normal towards side 0.
  std::vector<int> fids;
  for (const auto& F : faces)
    if (std::find(fids.begin(), fids.end(), F.f) == fids.end()) fids.push_back(F.f);
  std::vector<std::array<int, 3>> cap;  // new surface faces, side 0 positive
  std::vector<int> cap_facet;
  Point3 dir{0, 0, 0};
  int seg_a = -1, seg_b = -1;
  for (const int f : fids) {
    std::unordered_map<int, int> next;  // link edge a → b, oriented as the faces
    std::unordered_map<int, int> prev;
    int sense = 0;
    Point3 nrm{0, 0, 0};
    const auto& T0 = s_.triangles[facet_tris_[f][0]];
    const Point3 n_in =
        cross3(sub(s_.points[T0[1]], s_.points[T0[0]]), sub(s_.points[T0[2]], s_.points[T0[0]]));
    int drop = 0;
    for (int d = 1; d < 3; ++d)
      if (std::abs(n_in[d]) > std::abs(n_in[drop])) drop = d;
    for (const auto& F : faces) {
      if (F.f != f) continue;
      int j = 0;
      while (F.v[j] != s) ++j;
      const int a = F.v[(j + 1) % 3], b = F.v[(j + 2) % 3];
      next[a] = b;
      prev[b] = a;
      const Point3 c = cross3(sub(dt_.point(F.v[1]), dt_.point(F.v[0])),
                              sub(dt_.point(F.v[2]), dt_.point(F.v[0])));
      nrm = dot(c, n_in) > 0 ? n_in : Point3{-n_in[0], -n_in[1], -n_in[2]};
      auto proj = [&](int v) {
        const Point3& p = dt_.point(v);
        return drop == 0 ? Point2{p[1], p[2]} : drop == 1 ? Point2{p[2], p[0]} : Point2{p[0], p[1]};
      };
      const int o = orient2d(proj(s), proj(a), proj(b));
      if (o == 0 || (sense != 0 && o != sense)) return false;
      sense = o;
    }
    int start = next.begin()->first;
    for (const auto& [a, b] : next)
      if (!prev.count(a)) start = a;  // a path: start at its free end
    std::vector<int> poly{start};
    for (int v = next[start]; v != start; v = next[v]) {
      poly.push_back(v);
      if (!next.count(v)) break;
      if (poly.size() > next.size() + 1) return false;
    }
    if (prev.count(start) == 0) {
      if (seg_a < 0)
        seg_a = poly.front(), seg_b = poly.back();
      else if (std::minmax(seg_a, seg_b) != std::minmax(poly.front(), poly.back()))
        return false;
    }
    // Two vertices: the facet's only face at s is the rounding sliver
    // between two subsegments, which vanishes into the segment.
    if (poly.size() > 2 && !triangulate_polygon(poly, dt_.points(), drop, sense, cap)) return false;
    cap_facet.resize(cap.size(), f);
    const Point3 u = unit(nrm);
    for (int d = 0; d < 3; ++d) dir[d] += u[d];
  }
  if (dot(dir, dir) < 1e-12) return false;
  dir = unit(dir);

  // The two new points, each in the cavity of its side: that side's
  // tetrahedra of the star, grown across faces that do not see the point
  // (a nearly flat tetrahedron at s: four surface points coplanar but for
  // rounding) as in a constrained Delaunay insertion, never across the
  // surface. Each side's direction points to the positive side of its new
  // surface faces (rounding slivers among them can tilt): a few perceptron
  // corrections from the facets' normals.
  const Point3 ps = dt_.point(s);
  double dmin2 = 1e300;
  for (const int t : star)
    for (const int v : dt_.tet(t).v)
      if (v != s) dmin2 = std::min(dmin2, dist2(dt_.point(v), ps));
  Point3 dirs[2] = {dir, {-dir[0], -dir[1], -dir[2]}};
  for (int c = 0; c < 2; ++c) {
    std::vector<Point3> need;
    for (const auto& k : cap) {
      const Point3 nc =
          cross3(sub(dt_.point(k[1]), dt_.point(k[0])), sub(dt_.point(k[2]), dt_.point(k[0])));
      if (dot(nc, nc) > 0) need.push_back(unit(c == 0 ? nc : Point3{-nc[0], -nc[1], -nc[2]}));
    }
    Point3& d = dirs[c];
    for (int it = 0; it < 100; ++it) {
      const Point3* worst = nullptr;
      double wv = 1e-3;
      for (const auto& g : need)
        if (dot(g, d) < wv) wv = dot(g, d), worst = &g;
      if (!worst) break;
      for (int k = 0; k < 3; ++k) d[k] += 0.5 * (*worst)[k];
      d = unit(d);
    }
  }
  std::vector<FKey> cap_keys;
  for (const auto& k : cap) cap_keys.push_back(fkey(k[0], k[1], k[2]));
  std::vector<int> cav;
  std::vector<int> cav_side;
  std::vector<std::array<int, 4>> fresh;
  std::vector<int> fresh_side;
  Point3 p[2];
  std::vector<char> cap_used;
  bool ok = false;
  double delta = 0.25 * std::sqrt(dmin2);
  for (int tries = 0; tries < 40 && !ok; ++tries, delta *= 0.5) {
    for (int d = 0; d < 3; ++d)
      p[0][d] = ps[d] + delta * dirs[0][d], p[1][d] = ps[d] + delta * dirs[1][d];
    cav = star;
    cav_side = side;
    for (int grown = 0;; ++grown) {
      fresh.clear();
      fresh_side.clear();
      cap_used.assign(2 * cap.size(), 0);
      int grow = -1, grow_side = 0;
      ok = true;
      for (std::size_t k = 0; k < cav.size() && ok && grow < 0; ++k) {
        const Tet& T = dt_.tet(cav[k]);
        for (int i = 0; i < 4 && ok && grow < 0; ++i) {
          const std::array<int, 3> fv = {T.v[kTetFace[i][0]], T.v[kTetFace[i][1]],
                                         T.v[kTetFace[i][2]]};
          if (fv[0] == s || fv[1] == s || fv[2] == s) continue;  // replaced by the caps
          const int nb = T.n[i];
          const int c = cav_side[k];
          // Inside the cavity unless the other side's (a surface face
          // both sides grew up to).
          const auto in = nb < 0 ? cav.end() : std::find(cav.begin(), cav.end(), nb >> 2);
          if (in != cav.end() && cav_side[in - cav.begin()] == c) continue;
          const FKey key = fkey(fv[0], fv[1], fv[2]);
          const auto it = std::find(cap_keys.begin(), cap_keys.end(), key);
          if (it != cap_keys.end() && !cap_used[2 * (it - cap_keys.begin()) + c]) {
            // The face is a new surface face already: the cavity's side
            // ends there, and the cap needs no tetrahedron on this side.
            cap_used[2 * (it - cap_keys.begin()) + c] = 1;
            continue;
          }
          if (orient3d(dt_.point(fv[0]), dt_.point(fv[1]), dt_.point(fv[2]), p[c]) > 0) {
            fresh.push_back({fv[0], fv[1], fv[2], -1 - c});
            fresh_side.push_back(c);
            continue;
          }
          if (nb < 0 || is_constraint_face(cav[k], i) || grown >= 512) {
            ok = false;
          } else {
            grow = nb >> 2;
            grow_side = c;
          }
        }
      }
      if (!ok) break;
      if (grow >= 0) {
        if (std::find(cav.begin(), cav.end(), grow) != cav.end()) {
          ok = false;
          break;
        }
        cav.push_back(grow);
        cav_side.push_back(grow_side);
        continue;
      }
      for (std::size_t k = 0; k < cap.size() && ok; ++k) {
        const Point3 &a = dt_.point(cap[k][0]), &b = dt_.point(cap[k][1]),
                     &e = dt_.point(cap[k][2]);
        if (!cap_used[2 * k]) {
          ok = orient3d(a, b, e, p[0]) > 0;
          fresh.push_back({cap[k][0], cap[k][1], cap[k][2], -1});
          fresh_side.push_back(0);
        }
        if (ok && !cap_used[2 * k + 1]) {
          ok = orient3d(a, e, b, p[1]) > 0;
          fresh.push_back({cap[k][0], cap[k][2], cap[k][1], -2});
          fresh_side.push_back(1);
        }
      }
      break;
    }
    if (ok) ok = tiles_cavity(cav, fresh, s);
  }
  if (!ok) return false;

  int tag[2] = {0, 0};
  for (std::size_t k = 0; k < cav.size(); ++k) tag[cav_side[k]] = dt_.tag(cav[k]);
  int id[2];
  for (int k = 0; k < 2; ++k) {
    id[k] = dt_.add_vertex(p[k]);
    h_.push_back(h_[s]);
    kind_.push_back(0);
  }
  std::vector<int> tags;
  for (std::size_t k = 0; k < fresh.size(); ++k) {
    fresh[k][3] = id[fresh_side[k]];
    tags.push_back(tag[fresh_side[k]]);
  }
  std::vector<int> old_vertices;
  for (const int t : cav)
    for (const int v : dt_.tet(t).v) old_vertices.push_back(v);
  dt_.replace_tets(cav, fresh, &tags);
  // A grown cavity may have swallowed an earlier split's point.
  for (const int v : old_vertices)
    if (dt_.vertex_tet(v) < 0) kind_[v] = -2;
  kind_[s] = -2;
  for (const auto& F : faces) cfaces_.erase(fkey(F.v[0], F.v[1], F.v[2]));
  for (std::size_t c = 0; c < cap.size(); ++c)
    cfaces_[fkey(cap[c][0], cap[c][1], cap[c][2])] = cap_facet[c];
  if (seg_a >= 0) {
    const auto it = segs_.find(ekey(seg_a, s));
    const std::vector<int> fs = it == segs_.end() ? std::vector<int>{} : it->second;
    segs_.erase(ekey(seg_a, s));
    segs_.erase(ekey(s, seg_b));
    segs_[ekey(seg_a, seg_b)] = fs;
  }
  return true;
}

bool Mesher::collapse_vertex(int v) {
  // v onto its nearest neighbour that leaves every tetrahedron positive:
  // those through the edge vanish, the others take the neighbour for v.
  dt_.vertex_star(v, star_);
  const std::vector<int> star = star_;
  const int tag = dt_.tag(star[0]);
  std::vector<int> nb;
  for (const int t : star) {
    if (dt_.tag(t) != tag) return false;
    for (const int w : dt_.tet(t).v)
      if (w != v && std::find(nb.begin(), nb.end(), w) == nb.end()) nb.push_back(w);
  }
  const Point3 pv = dt_.point(v);
  std::sort(nb.begin(), nb.end(),
            [&](int a, int b) { return dist2(dt_.point(a), pv) < dist2(dt_.point(b), pv); });
  std::vector<std::array<int, 4>> fresh;
  for (const int w : nb) {
    if (w < Delaunay3::kSuper) continue;
    fresh.clear();
    bool ok = true;
    for (const int t : star) {
      auto q = dt_.tet(t).v;
      if (std::find(q.begin(), q.end(), w) != q.end()) continue;
      for (int& u : q)
        if (u == v) u = w;
      if (orient3d(dt_.point(q[0]), dt_.point(q[1]), dt_.point(q[2]), dt_.point(q[3])) <= 0) {
        ok = false;
        break;
      }
      fresh.push_back(q);
    }
    if (!ok) continue;
    dt_.replace_tets(star, fresh);
    kind_[v] = -2;
    return true;
  }
  return false;
}

bool Mesher::relocate_vertex(int v) {
  // Towards the centroid of its neighbours, as far as the star stays
  // positive and its worst tetrahedron improves.
  dt_.vertex_star(v, star_);
  const std::vector<int> star = star_;
  Point3 c{0, 0, 0};
  int m = 0;
  for (const int t : star)
    for (const int w : dt_.tet(t).v)
      if (w != v) {
        for (int d = 0; d < 3; ++d) c[d] += dt_.point(w)[d];
        ++m;
      }
  for (int d = 0; d < 3; ++d) c[d] /= m;
  auto worst = [&](const Point3& at) {
    double q = 1;
    for (const int t : star) {
      Point3 x[4];
      for (int i = 0; i < 4; ++i) {
        const int w = dt_.tet(t).v[i];
        x[i] = w == v ? at : dt_.point(w);
      }
      if (orient3d(x[0], x[1], x[2], x[3]) <= 0) return -1.0;
      q = std::min(q, min_dihedral_sine(x[0], x[1], x[2], x[3]));
    }
    return q;
  };
  const Point3 p0 = dt_.point(v);
  const double q0 = worst(p0);
  for (double lambda = 1; lambda > 1e-3; lambda *= 0.5) {
    Point3 p;
    for (int d = 0; d < 3; ++d) p[d] = p0[d] + lambda * (c[d] - p0[d]);
    if (worst(p) > q0) {
      dt_.points()[v] = p;
      return true;
    }
  }
  return false;
}

void Mesher::make_constrained(TetMeshReport& rep) {
  // The surface's faces now: the facets' current triangulations.
  cfaces_.clear();
  const std::vector<std::pair<FKey, int>> all(subfacets_.begin(), subfacets_.end());
  for (const auto& [k, f] : all)
    if (subfacet(k) == f) cfaces_[k] = f;
  constrained_ = true;
  rep.steiner_conforming = 0;
  std::vector<char> on_seg(dt_.n_vertices(), 0);
  for (const auto& [k, fs] : segs_) {
    on_seg[k >> 32] = 1;
    on_seg[k & 0xffffffffu] = 1;
  }
  // Points inside facets first: their links then reach the segments'
  // points, which go next with the facets already clean.
  std::vector<int> steiner;
  for (int pass = 0; pass < 2; ++pass)
    for (int v = Delaunay3::kSuper; v < static_cast<int>(on_seg.size()); ++v)
      if (kind_[v] == 2 && on_seg[v] == pass) steiner.push_back(v);
  rep.steiner_conforming = static_cast<int>(steiner.size());
  SliverGuards g;
  g.constraint_face = [this](int t, int i) { return is_constraint_face(t, i); };
  g.segment = [this](int a, int b) { return on_surface(a) && on_surface(b) && is_segment(a, b); };
  g.movable = [](int) { return false; };
  g.outside_too = true;
  int left = 0;
  for (const int v : steiner) left += kind_[v] == 2 && !split_off_surface(v);
  if (left > 0)
    throw NumericalError(detail::concat("tetmesh: the constrained recovery could not move ", left,
                                        " of ", steiner.size(), " Steiner points off the surface"));
  dt_.blocked = [this](int t, int i) {
    const auto& v = dt_.tet(t).v;
    const int a = v[kTetFace[i][0]], b = v[kTetFace[i][1]], c = v[kTetFace[i][2]];
    return on_surface(a) && on_surface(b) && on_surface(c) && cfaces_.count(fkey(a, b, c)) > 0;
  };
  flood_regions();
  // Suppress the split points the regions do not need, then move the
  // others away from the surface.
  std::vector<int> added;
  for (int v = Delaunay3::kSuper; v < dt_.n_vertices(); ++v)
    if (kind_[v] == 0) added.push_back(v);
  for (bool changed = true; changed;) {
    changed = false;
    for (const int v : added)
      if (kind_[v] == 0 && collapse_vertex(v)) changed = true;
  }
  for (int round = 0; round < 8; ++round) {
    bool moved = false;
    for (const int v : added)
      if (kind_[v] == 0 && dt_.tag(dt_.vertex_tet(v)) > 0) moved |= relocate_vertex(v);
    if (!moved) break;
  }
  flip_to_delaunay(g);
  base_ = std::make_unique<Delaunay3>(dt_);
  base_n_ = dt_.n_vertices();
}

int Mesher::flip_to_delaunay(const SliverGuards& g) {
  // Lawson's flips: a face that is not locally Delaunay (the apex across
  // it inside the tetrahedron's circumsphere) and not on the surface is
  // removed by a 2-3 flip, or one of its edges by a 3-2 flip. Each flip
  // lowers the lifted triangulation, so the passes end; in 3D they can
  // stop short of the constrained Delaunay triangulation, which only
  // makes the result less round.
  int flips = 0;
  for (int pass = 0; pass < 32; ++pass) {
    int done = 0;
    for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t) {
      for (int i = 0; i < 4 && dt_.alive(t); ++i) {
        const int n = dt_.tet(t).n[i];
        if (n < 0 || is_constraint_face(t, i)) continue;
        const int apex = dt_.tet(n >> 2).v[n & 3];
        if (!dt_.in_conflict(t, dt_.point(apex))) continue;
        if (flip23(dt_, t, i, g, true)) {
          ++done;
          break;
        }
        const auto w = dt_.tet(t).v;
        const int f[3] = {w[kTetFace[i][0]], w[kTetFace[i][1]], w[kTetFace[i][2]]};
        bool flipped = false;
        for (int k = 0; k < 3 && !flipped; ++k)
          flipped = flip32(dt_, f[k], f[(k + 1) % 3], g, true, t);
        if (flipped) {
          ++done;
          break;
        }
      }
    }
    flips += done;
    if (done == 0) break;
  }
  return flips;
}

void Mesher::refine_constrained() {
  // Delaunay refinement inside the regions by constrained insertion. The
  // surface cannot be split, so a point that encroaches a surface face (in
  // its diametral ball) is replaced by the apex of the regular tetrahedron
  // on that face, and dropped if that one encroaches too: inserting it would
  // only start a cascade of ever smaller tetrahedra against the face. A big
  // tetrahedron whose circumcentre lies beyond the surface tries its
  // centroid. Points closer than kSkinnyEdge·h to a cavity vertex are not
  // inserted.
  std::deque<std::pair<int, std::array<int, 4>>> q;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t)
    if (dt_.alive(t) && dt_.tag(t) > 0) q.emplace_back(t, dt_.tet(t).v);
  const double B2 = o_.radius_edge * o_.radius_edge;
  std::vector<int> cav, bnd, star;
  // Tries p from tetrahedron t (region `tag`); on encroachment, `face`
  // gets the encroached face (4·tet + face) and nothing is inserted.
  auto try_insert = [&](const Point3& p, int t, double h, int& face) {
    face = -1;
    const int loc = dt_.locate(p, t);
    if (dt_.tag(loc) != dt_.tag(t) || !dt_.cavity(p, loc, cav, bnd)) return false;
    const double floor2 = kSkinnyEdge * kSkinnyEdge * h * h;
    for (const int b : bnd) {
      const auto& w = dt_.tet(b >> 2).v;
      const Point3 &a = dt_.point(w[kTetFace[b & 3][0]]), &e = dt_.point(w[kTetFace[b & 3][1]]),
                   &f = dt_.point(w[kTetFace[b & 3][2]]);
      if (dist2(a, p) < floor2 || dist2(e, p) < floor2 || dist2(f, p) < floor2) return false;
      if (!is_constraint_face(b >> 2, b & 3)) continue;
      const Point3 cc = triangle_circumcentre(a, e, f);
      if (dist2(cc, p) < dist2(cc, a)) {
        face = b;
        return false;
      }
    }
    const int vp = dt_.add_vertex(p);
    h_.push_back(size_at(p, h));
    kind_.push_back(0);
    dt_.fill_cavity(vp, cav, bnd);
    check_budget();
    dt_.vertex_star(vp, star);
    for (const int u : star) q.emplace_back(u, dt_.tet(u).v);
    return true;
  };
  while (!q.empty()) {
    const auto [t, v] = q.front();
    q.pop_front();
    if (!dt_.alive(t) || dt_.tet(t).v != v || dt_.tag(t) <= 0) continue;
    const Point3 x[4] = {dt_.point(v[0]), dt_.point(v[1]), dt_.point(v[2]), dt_.point(v[3])};
    const double h = 0.25 * (h_[v[0]] + h_[v[1]] + h_[v[2]] + h_[v[3]]);
    const auto [c, R2] = circumsphere(x[0], x[1], x[2], x[3]);
    double lmin2 = 1e300;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) lmin2 = std::min(lmin2, dist2(x[i], x[j]));
    const double floor2 = kSkinnyEdge * kSkinnyEdge * h * h;
    const bool big = R2 > 0.5625 * h * h;
    const bool skinny = R2 > B2 * lmin2 && lmin2 > floor2;
    const bool flat =
        !big && !skinny && lmin2 > floor2 && min_dihedral_sine(x[0], x[1], x[2], x[3]) < kFlatSine;
    if (!big && !skinny && !flat) continue;
    int face = -1;
    if (try_insert(c, t, h, face)) continue;
    if (face >= 0) {
      // The apex over the encroached face, on its inner side (the cavity
      // tetrahedron's: kTetFace orders the face so that it is positive).
      const auto& w = dt_.tet(face >> 2).v;
      const Point3 &a = dt_.point(w[kTetFace[face & 3][0]]),
                   &e = dt_.point(w[kTetFace[face & 3][1]]),
                   &f = dt_.point(w[kTetFace[face & 3][2]]);
      const Point3 nrm = unit(cross3(sub(e, a), sub(f, a)));
      const double l =
          (std::sqrt(dist2(a, e)) + std::sqrt(dist2(e, f)) + std::sqrt(dist2(f, a))) / 3;
      Point3 apex;
      for (int d = 0; d < 3; ++d)
        apex[d] = (a[d] + e[d] + f[d]) / 3 + std::sqrt(2.0 / 3.0) * l * nrm[d];
      int again = -1;
      try_insert(apex, face >> 2, h, again);
      continue;
    }
    if (big) {
      const Point3 g{(x[0][0] + x[1][0] + x[2][0] + x[3][0]) / 4,
                     (x[0][1] + x[1][1] + x[2][1] + x[3][1]) / 4,
                     (x[0][2] + x[1][2] + x[2][2] + x[3][2]) / 4};
      int again = -1;
      try_insert(g, t, h, again);
    }
  }
}

bool Mesher::encroaches_surface(int v, const Point3& p) {
  // Inside the diametral ball of a surface face v stands on: a Lloyd move
  // there would leave a flat tetrahedron the surface cannot be split for.
  dt_.vertex_star(v, star_);
  for (const int t : star_) {
    const auto& w = dt_.tet(t).v;
    for (int i = 0; i < 4; ++i) {
      if (w[i] != v || !is_constraint_face(t, i)) continue;
      const Point3 &a = dt_.point(w[kTetFace[i][0]]), &b = dt_.point(w[kTetFace[i][1]]),
                   &c = dt_.point(w[kTetFace[i][2]]);
      const Point3 cc = triangle_circumcentre(a, b, c);
      if (dist2(cc, p) < dist2(cc, a)) return true;
    }
  }
  return false;
}

void Mesher::reinsert_interior() {
  // One Lloyd rebuild in constrained mode: the boundary mesh again, and the
  // interior points (moved) inserted into it by constrained insertion.
  std::vector<Point3> pts = dt_.points();
  std::vector<int> ids;
  for (int v = base_n_; v < static_cast<int>(pts.size()); ++v)
    if (kind_[v] == 0) ids.push_back(v);
  dt_ = *base_;
  dt_.points() = std::move(pts);
  for (const int v : dt_.insert_vertices(ids)) kind_[v] = -2;
}

}  // namespace coadapt::detail
