#include "tet_delaunay.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numeric>

#include "coadapt/common/error.hpp"

namespace coadapt::detail {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
inline K::Point_3 P(const Point3& p) { return K::Point_3(p[0], p[1], p[2]); }

// Floating-point evaluation with Shewchuk's static error bounds: the sign
// is returned when the bound proves it, else CGAL decides exactly. The
// kernel's hot loops then pay no interval arithmetic (the sign is the
// same; the bounds are those of Shewchuk's "Robust adaptive floating-point
// geometric predicates", 1997).
constexpr double kEps = 1.1102230246251565e-16;  // 2^-53
constexpr double kO3dBound = (7.0 + 56.0 * kEps) * kEps;
constexpr double kInsphereBound = (16.0 + 224.0 * kEps) * kEps;
// Shewchuk's bounds assume no underflow. With coordinate differences at
// most kMaxDiff, the products underflow by at most 2^-1074 · kMaxDiff^(k−1)
// each: an absolute term above that keeps the filter sound; larger
// differences go to CGAL.
constexpr double kMaxDiff = 1e60;
constexpr double kO3dUnderflow = 1e-140;
constexpr double kInsphereUnderflow = 1e-80;
inline double max_abs(std::initializer_list<double> v) {
  double m = 0;
  for (const double x : v) m = std::max(m, std::abs(x));
  return m;
}

inline int orient(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
  const double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
  const double adz = a[2] - d[2], bdz = b[2] - d[2], cdz = c[2] - d[2];
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * std::abs(adz) +
                           (std::abs(cdxady) + std::abs(adxcdy)) * std::abs(bdz) +
                           (std::abs(adxbdy) + std::abs(bdxady)) * std::abs(cdz);
  const double bound = kO3dBound * permanent + kO3dUnderflow;
  if (max_abs({adx, bdx, cdx, ady, bdy, cdy, adz, bdz, cdz}) > kMaxDiff)
    return static_cast<int>(CGAL::orientation(P(a), P(b), P(c), P(d)));
  // Shewchuk's orient3d is positive when d lies below (a, b, c): the
  // opposite of CGAL's orientation(a, b, c, d).
  if (det > bound) return -1;
  if (-det > bound) return 1;
  return static_cast<int>(CGAL::orientation(P(a), P(b), P(c), P(d)));
}

/// Sign of CGAL's side_of_oriented_sphere(a, b, c, d, e): +1 inside for a
/// positively oriented (a, b, c, d).
inline int insphere(const Point3& pa, const Point3& pb, const Point3& pc, const Point3& pd,
                    const Point3& pe) {
  const double aex = pa[0] - pe[0], bex = pb[0] - pe[0], cex = pc[0] - pe[0], dex = pd[0] - pe[0];
  const double aey = pa[1] - pe[1], bey = pb[1] - pe[1], cey = pc[1] - pe[1], dey = pd[1] - pe[1];
  const double aez = pa[2] - pe[2], bez = pb[2] - pe[2], cez = pc[2] - pe[2], dez = pd[2] - pe[2];
  const double aexbey = aex * bey, bexaey = bex * aey, ab = aexbey - bexaey;
  const double bexcey = bex * cey, cexbey = cex * bey, bc = bexcey - cexbey;
  const double cexdey = cex * dey, dexcey = dex * cey, cd = cexdey - dexcey;
  const double dexaey = dex * aey, aexdey = aex * dey, da = dexaey - aexdey;
  const double aexcey = aex * cey, cexaey = cex * aey, ac = aexcey - cexaey;
  const double bexdey = bex * dey, dexbey = dex * bey, bd = bexdey - dexbey;
  const double abc = aez * bc - bez * ac + cez * ab;
  const double bcd = bez * cd - cez * bd + dez * bc;
  const double cda = cez * da + dez * ac + aez * cd;
  const double dab = dez * ab + aez * bd + bez * da;
  const double alift = aex * aex + aey * aey + aez * aez;
  const double blift = bex * bex + bey * bey + bez * bez;
  const double clift = cex * cex + cey * cey + cez * cez;
  const double dlift = dex * dex + dey * dey + dez * dez;
  const double det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
  const double aezp = std::abs(aez), bezp = std::abs(bez), cezp = std::abs(cez),
               dezp = std::abs(dez);
  const double abp = std::abs(aexbey) + std::abs(bexaey), bcp = std::abs(bexcey) + std::abs(cexbey),
               cdp = std::abs(cexdey) + std::abs(dexcey), dap = std::abs(dexaey) + std::abs(aexdey),
               acp = std::abs(aexcey) + std::abs(cexaey), bdp = std::abs(bexdey) + std::abs(dexbey);
  const double permanent = (cdp * bezp + bdp * cezp + bcp * dezp) * alift +
                           (dap * cezp + acp * dezp + cdp * aezp) * blift +
                           (abp * dezp + bdp * aezp + dap * bezp) * clift +
                           (bcp * aezp + acp * bezp + abp * cezp) * dlift;
  const double bound = kInsphereBound * permanent + kInsphereUnderflow;
  if (max_abs({aex, bex, cex, dex, aey, bey, cey, dey, aez, bez, cez, dez}) > kMaxDiff)
    return static_cast<int>(CGAL::side_of_oriented_sphere(P(pa), P(pb), P(pc), P(pd), P(pe)));
  // Shewchuk's insphere is positive inside for his positive orientation,
  // which is CGAL's negative one: the sign flips.
  if (det > bound) return -1;
  if (-det > bound) return 1;
  return static_cast<int>(CGAL::side_of_oriented_sphere(P(pa), P(pb), P(pc), P(pd), P(pe)));
}

bool lex_less(const Point3* a, const Point3* b) { return *a < *b; }

/// Indices of `points[first…]` in BRIO/Hilbert order (CGAL's spatial sort).
std::vector<std::size_t> hilbert_order(const std::vector<Point3>& points, std::size_t first = 0) {
  const std::size_t n = points.size() - first;
  std::vector<K::Point_3> kp(n);
  for (std::size_t i = 0; i < n; ++i) kp[i] = P(points[first + i]);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  using Pmap = CGAL::Pointer_property_map<K::Point_3>::type;
  using Traits = CGAL::Spatial_sort_traits_adapter_3<K, Pmap>;
  CGAL::spatial_sort(order.begin(), order.end(), Traits(CGAL::make_property_map(kp)),
                     CGAL::Hilbert_sort_middle_policy());
  return order;
}

}  // namespace

int orient_filtered(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  return orient(a, b, c, d);
}
int insphere_filtered(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                      const Point3& e) {
  return insphere(a, b, c, d, e);
}

int insphere_perturbed(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                       const Point3& p) {
  const int s = insphere(a, b, c, d, p);
  if (s != 0) return s;
  // Co-spherical: perturb the points symbolically in lexicographic order; the
  // first non-vanishing monomial decides (two steps suffice, Devillers &
  // Teillaud).
  const Point3* pts[5] = {&a, &b, &c, &d, &p};
  std::sort(pts, pts + 5, lex_less);
  for (int i = 4; i > 2; --i) {
    if (pts[i] == &p) return -1;
    int o = 0;
    if (pts[i] == &d && (o = orient(a, b, c, p)) != 0) return o;
    if (pts[i] == &c && (o = orient(a, b, p, d)) != 0) return o;
    if (pts[i] == &b && (o = orient(a, p, c, d)) != 0) return o;
    if (pts[i] == &a && (o = orient(p, b, c, d)) != 0) return o;
  }
  return -1;
}

Delaunay3::Delaunay3(const Point3& lo, const Point3& hi) {
  Point3 c;
  double d = 0;
  for (int k = 0; k < 3; ++k) {
    c[k] = 0.5 * (lo[k] + hi[k]);
    d = std::max(d, hi[k] - lo[k]);
  }
  if (!(d > 0)) d = 1;
  // A regular tetrahedron whose inscribed sphere is ~500 box sizes: the hull
  // of the real points then has no sliver against the super-vertices.
  const double L = 1000 * d;
  const double s[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  for (const auto& v : s) points_.push_back({c[0] + L * v[0], c[1] + L * v[1], c[2] + L * v[2]});
  if (orient(points_[0], points_[1], points_[2], points_[3]) < 0) std::swap(points_[2], points_[3]);
  vertex_tet_.assign(4, 0);
  local_.assign(4, -1);
  reset_super();
}

void Delaunay3::reset_super() {
  tets_.assign(1, Tet{{0, 1, 2, 3}, {-1, -1, -1, -1}});
  tag_.assign(1, 0);
  mark_.assign(1, 0);
  free_.clear();
  stamp_ = 0;
  last_ = 0;
  std::fill(vertex_tet_.begin(), vertex_tet_.end(), -1);
  for (int v = 0; v < kSuper; ++v) vertex_tet_[v] = 0;
}

int Delaunay3::add_vertex(const Point3& p) {
  points_.push_back(p);
  vertex_tet_.push_back(-1);
  local_.push_back(-1);
  return static_cast<int>(points_.size()) - 1;
}

int Delaunay3::new_tet() {
  if (!free_.empty()) {
    const int t = free_.back();
    free_.pop_back();
    return t;
  }
  tets_.push_back(Tet{{-1, -1, -1, -1}, {-1, -1, -1, -1}});
  mark_.push_back(0);
  tag_.push_back(0);
  return static_cast<int>(tets_.size()) - 1;
}

int Delaunay3::orient_face(int t, int face, const Point3& p) const {
  const auto& v = tets_[t].v;
  const auto& f = kTetFace[face];
  return orient(points_[v[f[0]]], points_[v[f[1]]], points_[v[f[2]]], p);
}

bool Delaunay3::in_conflict(int t, const Point3& p) const {
  const auto& v = tets_[t].v;
  return insphere_perturbed(points_[v[0]], points_[v[1]], points_[v[2]], points_[v[3]], p) > 0;
}

int Delaunay3::locate(const Point3& p, int start) const {
  int t = (start >= 0 && start < static_cast<int>(tets_.size()) && alive(start)) ? start : last_;
  if (!alive(t))
    for (t = 0; !alive(t); ++t) {
    }
  // Visibility walk; the random first face breaks the cycles a fixed order
  // can fall into on degenerate configurations.
  for (std::size_t steps = 0;; ++steps) {
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 17;
    rng_ ^= rng_ << 5;
    const int r = static_cast<int>(rng_ & 3);
    int next = -1;
    for (int k = 0; k < 4; ++k) {
      const int i = (k + r) & 3;
      if (orient_face(t, i, p) < 0) {
        next = tets_[t].n[i];
        break;
      }
    }
    if (next < 0) return t;
    t = next >> 2;
    if (steps > 50 * tets_.size() + 1000) {
      // A visibility walk can cycle in a triangulation that is not
      // Delaunay (after flips or blocked insertions): scan instead.
      for (int u = 0; u < static_cast<int>(tets_.size()); ++u) {
        if (!alive(u)) continue;
        bool inside = true;
        for (int i = 0; i < 4 && inside; ++i) inside = orient_face(u, i, p) >= 0;
        if (inside) return u;
      }
      throw NumericalError("the 3D point location found no tetrahedron");
    }
  }
}

bool Delaunay3::make_star_shaped(const Point3& p, int must_keep, std::vector<int>& tets,
                                 std::vector<int>& boundary) {
  for (;;) {
    bool removed = false;
    for (const int bf : boundary) {
      const int t = bf >> 2;
      if (mark_[t] != stamp_) continue;  // already removed in this pass
      if (orient_face(t, bf & 3, p) > 0) continue;
      if (t == must_keep) return false;
      mark_[t] = stamp_ + 1;
      removed = true;
    }
    if (!removed) return true;
    tets.erase(std::remove_if(tets.begin(), tets.end(), [&](int t) { return mark_[t] != stamp_; }),
               tets.end());
    boundary.clear();
    for (const int t : tets)
      for (int i = 0; i < 4; ++i) {
        const int n = tets_[t].n[i];
        if (n < 0 || mark_[n >> 2] != stamp_) boundary.push_back(4 * t + i);
      }
  }
}

bool Delaunay3::make_star_shaped_for_test(const Point3& p, int must_keep, std::vector<int>& tets,
                                          std::vector<int>& boundary) {
  stamp_ += 2;
  for (const int t : tets) mark_[t] = stamp_;
  return make_star_shaped(p, must_keep, tets, boundary);
}

bool Delaunay3::cavity(const Point3& p, int start, std::vector<int>& tets,
                       std::vector<int>& boundary) {
  stamp_ += 2;  // stamp_: in the cavity; stamp_ + 1: tested, not in it
  if (stamp_ >= 0xfffffff0u) {
    std::fill(mark_.begin(), mark_.end(), 0);
    stamp_ = 2;
  }
  tets.clear();
  boundary.clear();
  tets.push_back(start);
  mark_[start] = stamp_;
  for (std::size_t k = 0; k < tets.size(); ++k) {
    const int t = tets[k];
    for (int i = 0; i < 4; ++i) {
      const int n = tets_[t].n[i];
      if (n < 0) {
        boundary.push_back(4 * t + i);
        continue;
      }
      const int u = n >> 2;
      if (mark_[u] == stamp_) continue;
      if (mark_[u] == stamp_ + 1 || (blocked && blocked(t, i))) {
        boundary.push_back(4 * t + i);
        continue;
      }
      if (!in_conflict(u, p)) {
        mark_[u] = stamp_ + 1;
        boundary.push_back(4 * t + i);
        continue;
      }
      mark_[u] = stamp_;
      tets.push_back(u);
    }
  }
  if (delaunay && !blocked) return true;
  return make_star_shaped(p, start, tets, boundary);
}

int Delaunay3::fill_cavity(int vp, const std::vector<int>& tets, const std::vector<int>& boundary) {
  const int nb = static_cast<int>(boundary.size());
  faces_.resize(nb);
  outside_.resize(nb);
  auto& outside = outside_;
  for (int k = 0; k < nb; ++k) {
    const int t = boundary[k] >> 2, i = boundary[k] & 3;
    const auto& v = tets_[t].v;
    faces_[k] = {v[kTetFace[i][0]], v[kTetFace[i][1]], v[kTetFace[i][2]], tag_[t]};
    outside[k] = tets_[t].n[i];
  }
  for (const int t : tets) {
    tets_[t].v = {-1, -1, -1, -1};
    free_.push_back(t);
  }
  // Neighbours among the new tetrahedra: each face through p is named by
  // the ordered edge (a, b) of its base; the face across it is the one of
  // edge (b, a). The cavity's vertices get small local numbers and the
  // edges a local k × k table (Marot, Pellerin & Remacle's scheme): no
  // hashing.
  int k = 0;
  for (int f = 0; f < nb; ++f)
    for (int i = 0; i < 3; ++i) {
      const int v = faces_[f][i];
      if (local_[v] < 0) {
        local_[v] = k++;
        locals_.push_back(v);
      }
    }
  if (static_cast<std::size_t>(k) * k > edge_table_.size())
    edge_table_.resize(static_cast<std::size_t>(k) * k);
  int any = -1;
  for (int f = 0; f < nb; ++f) {
    const int t = new_tet();
    const auto& fv = faces_[f];
    Tet& T = tets_[t];
    T.v = {fv[0], fv[1], fv[2], vp};
    tag_[t] = fv[3];
    T.n[3] = outside[f];
    if (outside[f] >= 0) tets_[outside[f] >> 2].n[outside[f] & 3] = 4 * t + 3;
    for (int i = 0; i < 3; ++i) {
      // Face i (opposite fv[i]) goes through p and the edge (a, b) of the
      // base, oriented as the base's boundary runs; the neighbour's base
      // runs the edge the other way.
      const int a = fv[(i + 1) % 3], b = fv[(i + 2) % 3];
      edge_table_[static_cast<std::size_t>(local_[a]) * k + local_[b]] = 4 * t + i;
    }
    vertex_tet_[fv[0]] = t;
    vertex_tet_[fv[1]] = t;
    vertex_tet_[fv[2]] = t;
    any = t;
  }
  // Second pass: link each face to the one of the reversed edge.
  for (int f = 0; f < nb; ++f) {
    const auto& fv = faces_[f];
    for (int i = 0; i < 3; ++i) {
      const int a = fv[(i + 1) % 3], b = fv[(i + 2) % 3];
      const int mine = edge_table_[static_cast<std::size_t>(local_[a]) * k + local_[b]];
      const int other = edge_table_[static_cast<std::size_t>(local_[b]) * k + local_[a]];
      tets_[mine >> 2].n[mine & 3] = other;
    }
  }
  for (const int v : locals_) local_[v] = -1;
  locals_.clear();
  vertex_tet_[vp] = any;
  last_ = any;
  return any;
}

int Delaunay3::insert(const Point3& p, int hint) {
  const int t = locate(p, hint);
  for (const int v : tets_[t].v)
    if (points_[v] == p) return v;
  static thread_local std::vector<int> cav, bnd;
  if (!cavity(p, t, cav, bnd)) return -1;
  const int vp = add_vertex(p);
  fill_cavity(vp, cav, bnd);
  return vp;
}

void Delaunay3::insert_existing(int v, int& hint) {
  const Point3 p = points_[v];
  const int t = locate(p, hint);
  for (const int w : tets_[t].v)
    if (points_[w] == p)
      throw NumericalError(concat("vertices ", v, " and ", w, " moved to the same point"));
  static thread_local std::vector<int> cav, bnd;
  if (!cavity(p, t, cav, bnd)) throw NumericalError(concat("cannot re-insert vertex ", v));
  hint = fill_cavity(v, cav, bnd);
}

void Delaunay3::retriangulate() {
  reset_super();
  delaunay = true;
  const int n = n_vertices() - kSuper;
  // The vertices moved little since the last order was made (Lloyd steps):
  // it is kept while their number is the same.
  if (static_cast<int>(order_.size()) != n) order_ = hilbert_order(points_, kSuper);
  int hint = 0;
  for (const std::size_t i : order_) insert_existing(kSuper + static_cast<int>(i), hint);
}

std::vector<int> Delaunay3::insert_all(const std::vector<Point3>& points) {
  const std::size_t n = points.size();
  const std::vector<std::size_t> order = hilbert_order(points);
  points_.reserve(points_.size() + n);
  vertex_tet_.reserve(points_.size() + n);
  local_.reserve(points_.size() + n);
  tets_.reserve(tets_.size() + 7 * n);
  mark_.reserve(tets_.size() + 7 * n);
  std::vector<int> ids(n, -1);
  int hint = last_;
  for (const std::size_t i : order) {
    ids[i] = insert(points[i], hint);
    if (ids[i] < 0) throw NumericalError(concat("the Delaunay kernel could not insert point ", i));
    hint = vertex_tet_[ids[i]];
  }
  return ids;
}

std::vector<int> Delaunay3::insert_vertices(const std::vector<int>& ids) {
  vertex_tet_.resize(points_.size(), -1);
  local_.resize(points_.size(), -1);
  if (ids.empty()) return {};
  std::vector<Point3> pts;
  pts.reserve(ids.size());
  for (const int v : ids) pts.push_back(points_[v]);
  std::vector<int> failed;
  static thread_local std::vector<int> cav, bnd;
  int hint = last_;
  for (const std::size_t i : hilbert_order(pts)) {
    const int v = ids[i];
    const Point3 p = points_[v];
    const int t = locate(p, hint);
    bool dup = false;
    for (const int w : tets_[t].v) dup |= points_[w] == p;
    if (dup || !cavity(p, t, cav, bnd)) {
      failed.push_back(v);
      vertex_tet_[v] = -1;
      continue;
    }
    hint = fill_cavity(v, cav, bnd);
  }
  return failed;
}

std::vector<int> Delaunay3::replace_tets(const std::vector<int>& old,
                                         const std::vector<std::array<int, 4>>& fresh,
                                         const std::vector<int>* tags) {
  auto key = [](int a, int b, int c) {
    if (a > b) std::swap(a, b);
    if (b > c) std::swap(b, c);
    if (a > b) std::swap(a, b);
    return std::array<int, 3>{a, b, c};
  };
  // The region's outer faces and their neighbours across.
  std::vector<std::pair<std::array<int, 3>, int>> outer;
  const int tag = tag_[old[0]];
  for (const int t : old) {
    for (int i = 0; i < 4; ++i) {
      const int n = tets_[t].n[i];
      if (n >= 0 && std::find(old.begin(), old.end(), n >> 2) != old.end()) continue;
      const auto& v = tets_[t].v;
      outer.emplace_back(key(v[kTetFace[i][0]], v[kTetFace[i][1]], v[kTetFace[i][2]]), n);
    }
  }
  for (const int t : old) {
    for (const int v : tets_[t].v) vertex_tet_[v] = -1;  // set again below unless removed
    tets_[t].v = {-1, -1, -1, -1};
    free_.push_back(t);
  }
  std::vector<int> ids;
  std::vector<std::pair<std::array<int, 3>, int>> inner;
  for (std::size_t f = 0; f < fresh.size(); ++f) {
    const auto& q = fresh[f];
    const int t = new_tet();
    ids.push_back(t);
    tets_[t].v = q;
    tag_[t] = tags ? (*tags)[f] : tag;
    for (int i = 0; i < 4; ++i) {
      const auto k = key(q[kTetFace[i][0]], q[kTetFace[i][1]], q[kTetFace[i][2]]);
      tets_[t].n[i] = -1;
      bool linked = false;
      for (auto it = inner.begin(); it != inner.end(); ++it)
        if (it->first == k) {
          tets_[t].n[i] = it->second;
          tets_[it->second >> 2].n[it->second & 3] = 4 * t + i;
          inner.erase(it);
          linked = true;
          break;
        }
      if (linked) continue;
      bool out = false;
      for (const auto& [ok, n] : outer)
        if (ok == k) {
          tets_[t].n[i] = n;
          if (n >= 0) tets_[n >> 2].n[n & 3] = 4 * t + i;
          out = true;
          break;
        }
      if (!out) inner.emplace_back(k, 4 * t + i);
    }
    for (const int v : q) vertex_tet_[v] = t;
  }
  if (!inner.empty())
    throw InternalError("replace_tets: the new tetrahedra do not tile the region");
  delaunay = false;
  last_ = ids.back();
  return ids;
}

void Delaunay3::vertex_star(int v, std::vector<int>& out) const {
  out.clear();
  const int t0 = vertex_tet_[v];
  if (t0 < 0) return;
  stamp_ += 2;
  out.push_back(t0);
  mark_[t0] = stamp_;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Tet& T = tets_[out[k]];
    for (int i = 0; i < 4; ++i) {
      if (T.v[i] == v || T.n[i] < 0) continue;
      const int u = T.n[i] >> 2;
      if (mark_[u] == stamp_) continue;
      mark_[u] = stamp_;
      out.push_back(u);
    }
  }
}

VolumeMesh Delaunay3::to_volume_mesh() const {
  VolumeMesh m;
  m.points.assign(points_.begin() + kSuper, points_.end());
  m.vertex_refs.assign(m.points.size(), 0);
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    if (!alive(static_cast<int>(t)) || has_super_vertex(static_cast<int>(t))) continue;
    const auto& v = tets_[t].v;
    m.tetrahedra.push_back({v[0] - kSuper, v[1] - kSuper, v[2] - kSuper, v[3] - kSuper});
    m.tetrahedron_regions.push_back(1);
  }
  return m;
}

}  // namespace coadapt::detail
