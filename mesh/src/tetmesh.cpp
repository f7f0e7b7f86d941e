// The tetrahedral mesher: Delaunay tetrahedralization of the surface's
// vertices, conforming recovery of the surface, refinement to the size,
// CVDT (Lloyd) optimisation, regions by flood fill. The whole mesh stays a
// Delaunay triangulation (the kernel's unconstrained insertion): a
// constraint face or edge that an insertion destroys is queued and
// recovered again by points on it, as in Delaunay refinement. The surface is
// a set of planar facets, each with its own 2D constrained Delaunay
// triangulation (CGAL) that says which faces ought to exist.
#include "tet_mesher.hpp"

namespace coadapt {

namespace detail {

void Mesher::mark_domain(Facet& F) {
  // Nesting level from the infinite face; odd levels are inside.
  CDT& cdt = *F.cdt;
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info().in = false;
  std::unordered_map<CDT::Face_handle, int> level;
  std::deque<CDT::Face_handle> q{cdt.infinite_face()};
  level[cdt.infinite_face()] = 0;
  std::deque<std::pair<CDT::Face_handle, int>> next;
  while (!q.empty() || !next.empty()) {
    if (q.empty()) {
      auto [f, l] = next.front();
      next.pop_front();
      if (level.count(f)) continue;
      level[f] = l;
      q.push_back(f);
    }
    const auto f = q.front();
    q.pop_front();
    const int l = level[f];
    for (int i = 0; i < 3; ++i) {
      const auto g = f->neighbor(i);
      if (level.count(g)) continue;
      if (f->is_constrained(i)) {
        next.emplace_back(g, l + 1);
      } else {
        level[g] = l;
        q.push_back(g);
      }
    }
  }
  for (const auto& [f, l] : level)
    if (!cdt.is_infinite(f)) f->info().in = (l % 2) == 1;
}

void Mesher::plan_facets() {
  const int nt = static_cast<int>(s_.triangles.size());
  // Adjacent coplanar triangles of one reference form a facet (conforming
  // mode): their shared edge is no constraint.
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      edge_tris_[ekey(s_.triangles[t][k], s_.triangles[t][(k + 1) % 3])].push_back(t);
  auto coplanar_neighbours = [&](int t, int u) {
    if (s_.refs[t] != s_.refs[u]) return false;
    const auto& T = s_.triangles[t];
    for (const int v : s_.triangles[u])
      if (orient3d(s_.points[T[0]], s_.points[T[1]], s_.points[T[2]], s_.points[v]) != 0)
        return false;
    return true;
  };
  if (o_.recovery == Recovery::Conforming)
    for (const auto& [e, ts] : edge_tris_)
      if (ts.size() == 2 && coplanar_neighbours(ts[0], ts[1])) parent[find(ts[0])] = find(ts[1]);
  std::unordered_map<int, int> facet_of_root;
  facet_of_.resize(nt);
  for (int t = 0; t < nt; ++t) {
    const auto [it, fresh] = facet_of_root.emplace(find(t), static_cast<int>(facet_tris_.size()));
    if (fresh) facet_tris_.emplace_back();
    facet_tris_[it->second].push_back(t);
    facet_of_[t] = it->second;
  }
  // A vertex inside a facet (no segment at it) is not needed: the facet is
  // planar and is recovered from its boundary. Dropping it removes the
  // feature a nearly collinear CAD triangle puts there.
  on_segment_.assign(s_.points.size(), 0);
  for (const auto& [e, ts] : edge_tris_)
    if (facet_of_[ts[0]] != facet_of_[ts[1]]) {
      on_segment_[e >> 32] = 1;
      on_segment_[e & 0xffffffffu] = 1;
    }
}

void Mesher::build_facets() {
  const auto& tris = facet_tris_;
  const auto& facet_of = facet_of_;
  auto& edge_tris = edge_tris_;
  facets_.resize(tris.size());
  for (std::size_t f = 0; f < tris.size(); ++f) {
    Facet& F = facets_[f];
    const auto& T0 = s_.triangles[tris[f][0]];
    const K::Vector_3 n = CGAL::cross_product(P(s_.points[T0[1]]) - P(s_.points[T0[0]]),
                                              P(s_.points[T0[2]]) - P(s_.points[T0[0]]));
    F.cdt = std::make_unique<CDT>(Proj(n));
    F.ref = s_.refs[tris[f][0]];
    for (const int t : tris[f])
      for (const int sv : s_.triangles[t]) {
        const int v = input_id_[sv];
        if (v < 0 || F.vh.count(v)) continue;
        const auto h = F.cdt->insert(P(dt_.point(v)));
        h->info() = v;
        F.vh[v] = h;
      }
    for (const int t : tris[f])
      for (int k = 0; k < 3; ++k) {
        const int a = s_.triangles[t][k], b = s_.triangles[t][(k + 1) % 3];
        const auto& ts = edge_tris[ekey(a, b)];
        const int other = ts[0] == t ? ts[1] : ts[0];
        if (facet_of[other] == static_cast<int>(f)) continue;
        const int va = input_id_[a], vb = input_id_[b];
        F.cdt->insert_constraint(F.vh[va], F.vh[vb]);
        auto& fs = segs_[ekey(va, vb)];
        if (std::find(fs.begin(), fs.end(), static_cast<int>(f)) == fs.end())
          fs.push_back(static_cast<int>(f));
      }
    mark_domain(F);
    for (auto fh = F.cdt->finite_faces_begin(); fh != F.cdt->finite_faces_end(); ++fh)
      if (fh->info().in)
        subfacets_[fkey(fh->vertex(0)->info(), fh->vertex(1)->info(), fh->vertex(2)->info())] =
            static_cast<int>(f);
  }
}

int Mesher::subfacet(const FKey& k) {
  const auto it = subfacets_.find(k);
  if (it == subfacets_.end()) return -1;
  Facet& F = facets_[it->second];
  const auto a = F.vh.find(k.a), b = F.vh.find(k.b), c = F.vh.find(k.c);
  CDT::Face_handle fh;
  if (a != F.vh.end() && b != F.vh.end() && c != F.vh.end() &&
      F.cdt->is_face(a->second, b->second, c->second, fh) && fh->info().in)
    return it->second;
  subfacets_.erase(it);  // stale: the facet's triangulation changed
  return -1;
}

void Mesher::register_faces_around(int f, CDT::Vertex_handle v) {
  Facet& F = facets_[f];
  CDT& cdt = *F.cdt;
  auto fc = cdt.incident_faces(v), done = fc;
  do {
    if (cdt.is_infinite(fc)) continue;
    const int i = fc->index(v);
    const auto g = fc->neighbor(i);
    const bool g_in = !cdt.is_infinite(g) && g->info().in;
    fc->info().in = fc->is_constrained(i) ? !g_in : g_in;
    if (fc->info().in) {
      const FKey k = fkey(fc->vertex(0)->info(), fc->vertex(1)->info(), fc->vertex(2)->info());
      subfacets_[k] = f;
      face_queue_.emplace_back(f, k);
    }
  } while (++fc != done);
}

bool Mesher::has_edge(int a, int b) {
  dt_.vertex_star(a, star_);
  for (const int t : star_)
    for (const int v : dt_.tet(t).v)
      if (v == b) return true;
  return false;
}

bool Mesher::has_face(int a, int b, int c) {
  dt_.vertex_star(a, star_);
  for (const int t : star_) {
    int found = 0;
    for (const int v : dt_.tet(t).v) found += (v == b) + (v == c);
    if (found == 2) return true;
  }
  return false;
}

bool Mesher::is_constraint_face(int t, int i) {
  const auto& v = dt_.tet(t).v;
  const int a = v[kTetFace[i][0]], b = v[kTetFace[i][1]], c = v[kTetFace[i][2]];
  if (!on_surface(a) || !on_surface(b) || !on_surface(c)) return false;
  return face_facet(fkey(a, b, c)) >= 0;
}

int Mesher::face_facet(const FKey& k) {
  if (!constrained_) return subfacet(k);
  const auto it = cfaces_.find(k);
  return it == cfaces_.end() ? -1 : it->second;
}

void Mesher::count_steiner(TetMeshReport& rep) const {
  // Points the recovery added that the meshed regions use.
  std::vector<char> seen(dt_.n_vertices(), 0);
  rep.steiner_surface = rep.steiner_interior = 0;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    for (const int v : dt_.tet(t).v) {
      if (seen[v]) continue;
      seen[v] = 1;
      rep.steiner_surface += kind_[v] == 2;
      rep.steiner_interior += kind_[v] == 0;
    }
  }
}

void Mesher::queue_destroyed(const std::vector<int>& cavity) {
  // Constraint faces and edges inside a cavity are gone after the
  // insertion: queue them to be checked and recovered.
  for (const int t : cavity) {
    const auto& v = dt_.tet(t).v;
    const int ns = on_surface(v[0]) + on_surface(v[1]) + on_surface(v[2]) + on_surface(v[3]);
    if (ns < 2) continue;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        if (on_surface(v[i]) && on_surface(v[j]) && is_segment(v[i], v[j]))
          seg_queue_.push_back(ekey(v[i], v[j]));
    if (ns < 3) continue;
    for (int i = 0; i < 4; ++i) {
      const int a = v[kTetFace[i][0]], b = v[kTetFace[i][1]], c = v[kTetFace[i][2]];
      if (!on_surface(a) || !on_surface(b) || !on_surface(c)) continue;
      const FKey k = fkey(a, b, c);
      const auto it = subfacets_.find(k);
      if (it != subfacets_.end()) face_queue_.emplace_back(it->second, k);
    }
  }
}

int Mesher::insert_point(const Point3& p, int hint, double h, signed char kind) {
  const int t = dt_.locate(p, hint);
  for (const int v : dt_.tet(t).v)
    if (dt_.point(v) == p) return -1;
  if (!dt_.cavity(p, t, cav_, bnd_))
    throw NumericalError("tetmesh: a point has no star-shaped cavity");
  queue_destroyed(cav_);
  const int vp = dt_.add_vertex(p);
  h_.push_back(h);
  kind_.push_back(kind);
  dt_.fill_cavity(vp, cav_, bnd_);
  check_budget();
  if (track_created_) {
    dt_.vertex_star(vp, star_);
    created_.insert(created_.end(), star_.begin(), star_.end());
  }
  return vp;
}

bool Mesher::split_segment(std::uint64_t key) {
  const auto it = segs_.find(key);
  if (it == segs_.end()) return false;
  const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
  const Point3 &pa = dt_.point(a), &pb = dt_.point(b);
  const Point3 m{0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])};
  const int vm = insert_point(m, dt_.vertex_tet(a), size_at(m, 0.5 * (h_[a] + h_[b])), 2);
  if (vm < 0)
    throw NumericalError(detail::concat("tetmesh: the midpoint of the surface edge (", pa[0], ", ",
                                        pa[1], ", ", pa[2], ")–(", pb[0], ", ", pb[1], ", ", pb[2],
                                        ") is a vertex already"));
  const std::vector<int> fs = it->second;
  segs_.erase(it);
  segs_[ekey(a, vm)] = fs;
  segs_[ekey(vm, b)] = fs;
  seg_queue_.push_back(ekey(a, vm));
  seg_queue_.push_back(ekey(vm, b));
  for (const int f : fs) {
    Facet& F = facets_[f];
    CDT::Face_handle fh;
    int i = 0;
    const bool edge = F.cdt->is_edge(F.vh.at(a), F.vh.at(b), fh, i);
    if (!edge) throw InternalError("tetmesh: a facet lost one of its boundary edges");
    const auto v = F.cdt->insert(P(m), CDT::EDGE, fh, i);
    v->info() = vm;
    F.vh[vm] = v;
    register_faces_around(f, v);
  }
  return true;
}

void Mesher::split_facet_at(int f, const Point3& c, CDT::Face_handle hint, const FKey& missing) {
  Facet& F = facets_[f];
  CDT& cdt = *F.cdt;
  CDT::Locate_type lt;
  int li = 0;
  const auto loc = cdt.locate(P(c), lt, li, hint);
  const bool inside = (lt == CDT::FACE || lt == CDT::EDGE) && !cdt.is_infinite(loc) &&
                      loc->info().in && !(lt == CDT::EDGE && loc->is_constrained(li));
  // Subsegments the point encroaches (in their diametral ball) are split
  // instead: the point would otherwise land too close to them.
  std::vector<std::uint64_t> encroached;
  if (inside) {
    std::vector<CDT::Face_handle> faces;
    std::vector<CDT::Edge> edges;
    cdt.get_conflicts_and_boundary(P(c), std::back_inserter(faces), std::back_inserter(edges), loc);
    for (const auto& [g, i] : edges) {
      if (!g->is_constrained(i)) continue;
      const int a = g->vertex(CDT::cw(i))->info(), b = g->vertex(CDT::ccw(i))->info();
      if (dot(sub(dt_.point(a), c), sub(dt_.point(b), c)) < 0) encroached.push_back(ekey(a, b));
    }
  }
  if (!encroached.empty()) {
    bool split = false;
    for (const auto k : encroached) split |= split_segment(k);
    if (split) return;
  }
  if (!inside) {
    // Outside the facet or on its boundary: split the missing face's
    // longest edge instead (a segment, or a point inside the facet).
    const int v[3] = {missing.a, missing.b, missing.c};
    int best = 0;
    double lbest = -1;
    for (int k = 0; k < 3; ++k) {
      const double l = dist2(dt_.point(v[k]), dt_.point(v[(k + 1) % 3]));
      if (l > lbest) lbest = l, best = k;
    }
    const int a = v[best], b = v[(best + 1) % 3];
    if (is_segment(a, b) && split_segment(ekey(a, b))) return;
    const Point3 &pa = dt_.point(a), &pb = dt_.point(b);
    const Point3 m{0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])};
    CDT::Face_handle fh;
    if (!cdt.is_face(F.vh.at(missing.a), F.vh.at(missing.b), F.vh.at(missing.c), fh))
      throw InternalError("tetmesh: lost a facet face");
    split_facet_at(f, m, fh, missing);
    return;
  }
  const double h = (h_[missing.a] + h_[missing.b] + h_[missing.c]) / 3;
  const int vc = insert_point(c, dt_.vertex_tet(missing.a), size_at(c, h), 2);
  if (vc < 0) throw NumericalError("tetmesh: a facet point coincides with a vertex");
  const auto v = cdt.insert(P(c), lt, loc, li);
  v->info() = vc;
  F.vh[vc] = v;
  register_faces_around(f, v);
}

void Mesher::fix_subfacet(int f, const FKey& k) {
  Facet& F = facets_[f];
  CDT& cdt = *F.cdt;
  CDT::Face_handle fh;
  if (!cdt.is_face(F.vh.at(k.a), F.vh.at(k.b), F.vh.at(k.c), fh)) return;
  // Co-circular points: the facet's triangulation may have chosen the other
  // diagonal than the tetrahedra (both Delaunay); flip to theirs.
  for (int i = 0; i < 3; ++i) {
    if (fh->is_constrained(i)) continue;
    const auto g = fh->neighbor(i);
    if (cdt.is_infinite(g) || !g->info().in) continue;
    const auto d = cdt.mirror_vertex(fh, i);
    if (cdt.geom_traits().side_of_oriented_circle_2_object()(
            fh->vertex(0)->point(), fh->vertex(1)->point(), fh->vertex(2)->point(), d->point()) !=
        CGAL::ON_ORIENTED_BOUNDARY)
      continue;
    const int vi = fh->vertex(i)->info(), vd = d->info();
    const int v1 = fh->vertex(CDT::ccw(i))->info(), v2 = fh->vertex(CDT::cw(i))->info();
    if (!has_face(vi, v1, vd) || !has_face(vi, vd, v2)) continue;
    cdt.flip(fh, i);
    subfacets_[fkey(vi, v1, vd)] = f;
    subfacets_[fkey(vi, vd, v2)] = f;
    return;
  }
  const Point3 c = Q(CGAL::circumcenter(P(dt_.point(k.a)), P(dt_.point(k.b)), P(dt_.point(k.c))));
  split_facet_at(f, c, fh, k);
}

void Mesher::recover() {
  for (;;) {
    if (!seg_queue_.empty()) {
      const auto key = seg_queue_.front();
      seg_queue_.pop_front();
      if (!segs_.count(key)) continue;
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      if (!has_edge(a, b)) split_segment(key);
      continue;
    }
    if (!face_queue_.empty()) {
      const auto [f, k] = face_queue_.front();
      face_queue_.pop_front();
      if (subfacet(k) != f) continue;
      if (!has_face(k.a, k.b, k.c)) fix_subfacet(f, k);
      continue;
    }
    return;
  }
}

void Mesher::recover_verified() {
  // recover() works from the queue of what insertions destroyed; a full
  // check at the end of each phase catches anything that queue missed.
  for (int round = 0;; ++round) {
    recover();
    for (const auto& [k, fs] : segs_) {
      const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
      if (!has_edge(a, b)) seg_queue_.push_back(k);
    }
    const std::vector<std::pair<FKey, int>> all(subfacets_.begin(), subfacets_.end());
    for (const auto& [k, f] : all)
      if (subfacet(k) == f && !has_face(k.a, k.b, k.c)) face_queue_.emplace_back(f, k);
    if (seg_queue_.empty() && face_queue_.empty()) return;
    if (round >= 8)
      throw NumericalError(detail::concat("tetmesh: the surface recovery did not converge (",
                                          seg_queue_.size(), " edges and ", face_queue_.size(),
                                          " faces still missing)"));
  }
}

void Mesher::refine_surface() {
  // Subsegments longer than √2·h and facet faces whose circumradius exceeds
  // 0.8·h (an equilateral triangle of side h has 0.577·h) are split.
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<std::uint64_t> long_segs;
    for (const auto& [key, fs] : segs_) {
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      const double h = 0.5 * (h_[a] + h_[b]);
      if (dist2(dt_.point(a), dt_.point(b)) > 2 * h * h) long_segs.push_back(key);
    }
    for (const auto k : long_segs) {
      if (!segs_.count(k)) continue;
      split_segment(k);
      changed = true;
    }
    recover();
    std::vector<std::pair<int, FKey>> big;
    for (const auto& [k, f] : subfacets_) {
      const double h = (h_[k.a] + h_[k.b] + h_[k.c]) / 3;
      const Point3 c =
          Q(CGAL::circumcenter(P(dt_.point(k.a)), P(dt_.point(k.b)), P(dt_.point(k.c))));
      if (dist2(c, dt_.point(k.a)) > 0.64 * h * h) big.emplace_back(f, k);
    }
    for (const auto& [f, k] : big) {
      if (subfacet(k) != f) continue;
      Facet& F = facets_[f];
      CDT::Face_handle fh;
      if (!F.cdt->is_face(F.vh.at(k.a), F.vh.at(k.b), F.vh.at(k.c), fh)) continue;
      const Point3 c =
          Q(CGAL::circumcenter(P(dt_.point(k.a)), P(dt_.point(k.b)), P(dt_.point(k.c))));
      split_facet_at(f, c, fh, k);
      changed = true;
      recover();
    }
  }
}

void Mesher::refine_volume() {
  // Tetrahedra whose circumradius exceeds 0.75·h (the regular one of edge h
  // has 0.61·h) or whose radius–edge ratio exceeds the bound get their
  // circumcentre, unless it encroaches the surface: then the surface is
  // split there first.
  // Entries carry the tetrahedron's vertices (to skip dead ones) and how
  // often its point was refused for the surface: after kMaxSurfaceSplits
  // such splits the tetrahedron is left to the optimisation, so that a
  // circumcentre near a fine surface feature cannot refine it without end.
  struct Entry {
    int t;
    std::array<int, 4> v;
    int tries;
  };
  std::deque<Entry> q;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t)
    if (dt_.alive(t) && dt_.tag(t) > 0) q.push_back({t, dt_.tet(t).v, 0});
  const double B2 = o_.radius_edge * o_.radius_edge;
  std::vector<int> cav, bnd, star;
  track_created_ = true;
  created_.clear();
  while (!q.empty()) {
    const auto [t, verts, tries] = q.front();
    q.pop_front();
    if (!dt_.alive(t) || dt_.tet(t).v != verts || dt_.tag(t) <= 0) continue;
    const auto& v = verts;
    const double h = 0.25 * (h_[v[0]] + h_[v[1]] + h_[v[2]] + h_[v[3]]);
    const auto [c, R2] =
        circumsphere(dt_.point(v[0]), dt_.point(v[1]), dt_.point(v[2]), dt_.point(v[3]));
    double lmin2 = 1e300;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        lmin2 = std::min(lmin2, dist2(dt_.point(v[i]), dt_.point(v[j])));
    const bool big = R2 > 0.5625 * h * h;
    const bool skinny = R2 > B2 * lmin2 && lmin2 > kSkinnyEdge * kSkinnyEdge * h * h;
    // Flat tetrahedra whatever their size: the sliver removal cannot fix
    // those with all corners on the surface.
    const bool flat = !big && !skinny && lmin2 > kSkinnyEdge * kSkinnyEdge * h * h &&
                      detail::min_dihedral_sine(dt_.point(v[0]), dt_.point(v[1]), dt_.point(v[2]),
                                                dt_.point(v[3])) < kFlatSine;
    if (!big && !skinny && !flat) continue;
    const int loc = dt_.locate(c, t);
    if (!dt_.cavity(c, loc, cav, bnd)) continue;
    // Constraints the point encroaches (inside their diametral or
    // equatorial sphere), or that its insertion would destroy (inside the
    // cavity: the circumcentre of a tetrahedron near the surface may lie
    // beyond it), are split instead.
    std::uint64_t seg = 0;
    bool seg_found = false;
    int face_f = -1;
    FKey face_k{};
    std::sort(cav.begin(), cav.end());
    auto in_cavity = [&](int u) { return std::binary_search(cav.begin(), cav.end(), u); };
    for (const int u : cav) {
      const auto& w = dt_.tet(u).v;
      for (int i = 0; i < 4 && !seg_found; ++i)
        for (int j = i + 1; j < 4 && !seg_found; ++j)
          if (on_surface(w[i]) && on_surface(w[j]) && is_segment(w[i], w[j]) &&
              dot(sub(dt_.point(w[i]), c), sub(dt_.point(w[j]), c)) < 0) {
            seg = ekey(w[i], w[j]);
            seg_found = true;
          }
      if (seg_found) break;
      if (face_f >= 0) continue;
      for (int i = 0; i < 4; ++i) {
        const int a = w[kTetFace[i][0]], b = w[kTetFace[i][1]], d = w[kTetFace[i][2]];
        if (!on_surface(a) || !on_surface(b) || !on_surface(d)) continue;
        const FKey k = fkey(a, b, d);
        const int f = subfacet(k);
        if (f < 0) continue;
        const Point3 cc = Q(CGAL::circumcenter(P(dt_.point(a)), P(dt_.point(b)), P(dt_.point(d))));
        const int n = dt_.tet(u).n[i];
        if (dist2(c, cc) < dist2(cc, dt_.point(a)) || (n >= 0 && in_cavity(n >> 2))) {
          face_f = f;
          face_k = k;
          break;
        }
      }
    }
    if (seg_found || face_f >= 0) {
      if (seg_found) {
        split_segment(seg);
      } else {
        Facet& F = facets_[face_f];
        CDT::Face_handle fh;
        if (F.cdt->is_face(F.vh.at(face_k.a), F.vh.at(face_k.b), F.vh.at(face_k.c), fh)) {
          const Point3 cc = Q(CGAL::circumcenter(P(dt_.point(face_k.a)), P(dt_.point(face_k.b)),
                                                 P(dt_.point(face_k.c))));
          split_facet_at(face_f, cc, fh, face_k);
        }
      }
      recover();
      if (dt_.alive(t) && dt_.tet(t).v == verts && tries + 1 < kMaxSurfaceSplits)
        q.push_back({t, verts, tries + 1});
      for (const int u : created_)
        if (dt_.alive(u)) q.push_back({u, dt_.tet(u).v, 0});
      created_.clear();
      continue;
    }
    if (dt_.tag(loc) != dt_.tag(t)) continue;  // beyond the surface without encroaching it
    const int vc = dt_.add_vertex(c);
    h_.push_back(size_at(c, h));
    kind_.push_back(0);
    dt_.fill_cavity(vc, cav, bnd);
    check_budget();
    dt_.vertex_star(vc, star);
    for (const int u : star) q.push_back({u, dt_.tet(u).v, 0});
  }
  track_created_ = false;
}

void Mesher::flood_regions() {
  const int nt = static_cast<int>(dt_.tets().size());
  std::vector<int> comp(nt, -1);
  std::vector<int> stack, seeds;
  // Component 0: the outside, from the super-tetrahedron's corners.
  for (int t = 0; t < nt; ++t)
    if (dt_.alive(t) && dt_.has_super_vertex(t)) {
      comp[t] = 0;
      stack.push_back(t);
    }
  int ncomp = 1;
  std::vector<int> frontier;  // tetrahedra across constraint faces, in discovery order
  std::size_t head = 0;       // its next entry
  for (;;) {
    while (!stack.empty()) {
      const int t = stack.back();
      stack.pop_back();
      for (int i = 0; i < 4; ++i) {
        const int n = dt_.tet(t).n[i];
        if (n < 0) continue;
        const int u = n >> 2;
        if (comp[u] >= 0) continue;
        if (is_constraint_face(t, i)) {
          frontier.push_back(u);
          continue;
        }
        comp[u] = comp[t];
        stack.push_back(u);
      }
    }
    int next = -1;
    while (head < frontier.size() && next < 0) {
      const int u = frontier[head++];
      if (comp[u] < 0) next = u;
    }
    if (next < 0) break;
    comp[next] = ncomp++;
    stack.push_back(next);
  }
  // Component → region reference: seeds and holes, else 1, 2, … outside in.
  std::vector<int> ref(ncomp);
  for (int c = 0; c < ncomp; ++c) ref[c] = c;
  auto comp_at = [&](const Point3& p) {
    const int t = dt_.locate(p, -1);
    return comp[t];
  };
  for (const auto& [p, r] : o_.region_seeds) {
    const int c = comp_at(p);
    COADAPT_CHECK(c > 0, "tetmesh: the region seed (", p[0], ", ", p[1], ", ", p[2],
                  ") lies outside the surface");
    ref[c] = r;
  }
  for (const auto& p : o_.holes) {
    const int c = comp_at(p);
    COADAPT_CHECK(c > 0, "tetmesh: the hole seed (", p[0], ", ", p[1], ", ", p[2],
                  ") lies outside the surface");
    ref[c] = 0;
  }
  regions_ = 0;
  std::vector<char> counted(ncomp, 0);
  for (int t = 0; t < nt; ++t) {
    if (!dt_.alive(t)) continue;
    dt_.set_tag(t, comp[t] < 0 ? 0 : ref[comp[t]]);
    if (comp[t] > 0 && ref[comp[t]] > 0 && !counted[comp[t]]) counted[comp[t]] = 1, ++regions_;
  }
}

double Mesher::lloyd_step() {
  // The centroid of each interior vertex's Voronoi cell under the density
  // ρ = 1/h⁵, the cell split into the signed tetrahedra (v, edge midpoint,
  // face circumcentre, tetrahedron circumcentre) of each incident
  // tetrahedron. Surface vertices stay.
  const int nv = dt_.n_vertices();
  std::vector<Point3> moment(nv, Point3{0, 0, 0});
  std::vector<double> mass(nv, 0);
  double energy = 0;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    const auto& v = dt_.tet(t).v;
    if (kind_[v[0]] && kind_[v[1]] && kind_[v[2]] && kind_[v[3]]) continue;
    const Point3 p[4] = {dt_.point(v[0]), dt_.point(v[1]), dt_.point(v[2]), dt_.point(v[3])};
    const Point3 ct = tet_circumcentre(p[0], p[1], p[2], p[3]);
    Point3 cf[4];  // circumcentre of the face opposite each vertex
    for (int k = 0; k < 4; ++k)
      cf[k] = triangle_circumcentre(p[(k + 1) & 3], p[(k + 2) & 3], p[(k + 3) & 3]);
    const double h = 0.25 * (h_[v[0]] + h_[v[1]] + h_[v[2]] + h_[v[3]]);
    const double rho = 1 / (h * h * h * h * h);
    for (int i = 0; i < 4; ++i) {
      if (kind_[v[i]] != 0) continue;
      for (int j = 0; j < 4; ++j) {
        if (j == i) continue;
        const Point3 m{0.5 * (p[i][0] + p[j][0]), 0.5 * (p[i][1] + p[j][1]),
                       0.5 * (p[i][2] + p[j][2])};
        for (int k = 0; k < 4; ++k) {
          if (k == i || k == j) continue;
          // The face (i, j, k) is the one opposite l; the sub-tetrahedron's
          // sign follows the orientation of (i, j, k, l).
          const int l = 6 - i - j - k;
          const Point3& f = cf[l];
          double vol = triple(sub(m, p[i]), sub(f, p[i]), sub(ct, p[i])) / 6;
          if (triple(sub(p[j], p[i]), sub(p[k], p[i]), sub(p[l], p[i])) < 0) vol = -vol;
          const double w = rho * vol;
          const Point3 g{(p[i][0] + m[0] + f[0] + ct[0]) / 4, (p[i][1] + m[1] + f[1] + ct[1]) / 4,
                         (p[i][2] + m[2] + f[2] + ct[2]) / 4};
          for (int d = 0; d < 3; ++d) moment[v[i]][d] += w * g[d];
          mass[v[i]] += w;
          // Second moment about the vertex (the CVT energy), by the
          // centroid rule: enough to watch it fall.
          energy += w * dist2(g, p[i]);
        }
      }
    }
  }
  for (int v = constrained_ ? base_n_ : Delaunay3::kSuper; v < nv; ++v) {
    if (kind_[v] != 0 || !(mass[v] > 0)) continue;
    const Point3 c{moment[v][0] / mass[v], moment[v][1] / mass[v], moment[v][2] / mass[v]};
    // Stay in the region: the new position must lie in a tetrahedron of the
    // vertex's own region.
    const int t0 = dt_.vertex_tet(v);
    const int t = dt_.locate(c, t0);
    if (dt_.tag(t) != dt_.tag(t0)) continue;
    if (constrained_ && encroaches_surface(v, c)) continue;
    dt_.points()[v] = c;
  }
  if (constrained_) {
    reinsert_interior();
    return energy;
  }
  dt_.retriangulate();
  for (const auto& [k, fs] : segs_) seg_queue_.push_back(k);
  for (const auto& [k, f] : subfacets_) face_queue_.emplace_back(f, k);
  recover_verified();
  flood_regions();
  return energy;
}

VolumeMesh Mesher::output() const {
  VolumeMesh m;
  std::vector<int> id(dt_.n_vertices(), -1);
  const auto& tets = dt_.tets();
  for (int t = 0; t < static_cast<int>(tets.size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    std::array<int, 4> q{};
    for (int k = 0; k < 4; ++k) {
      const int v = tets[t].v[k];
      if (id[v] < 0) {
        id[v] = m.n_vertices();
        m.points.push_back(dt_.point(v));
        m.vertex_refs.push_back(0);
      }
      q[k] = id[v];
    }
    m.tetrahedra.push_back(q);
    m.tetrahedron_regions.push_back(dt_.tag(t));
  }
  for (int t = 0; t < static_cast<int>(tets.size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    for (int i = 0; i < 4; ++i) {
      const int n = tets[t].n[i];
      const int other = n < 0 ? 0 : dt_.tag(n >> 2);
      if (other == dt_.tag(t) || (other > 0 && other < dt_.tag(t))) continue;
      const auto& v = tets[t].v;
      const int a = v[kTetFace[i][0]], b = v[kTetFace[i][1]], c = v[kTetFace[i][2]];
      const auto& faces = constrained_ ? cfaces_ : subfacets_;
      const auto it = faces.find(fkey(a, b, c));
      m.triangles.push_back({id[a], id[b], id[c]});
      m.triangle_markers.push_back(it == faces.end() ? 0 : facets_[it->second].ref);
    }
  }
  return m;
}

double Mesher::mean_ratio_mean() const {
  double sum = 0;
  long n = 0;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    const auto& v = dt_.tet(t).v;
    const Point3 p[4] = {dt_.point(v[0]), dt_.point(v[1]), dt_.point(v[2]), dt_.point(v[3])};
    const double V = triple(sub(p[1], p[0]), sub(p[2], p[0]), sub(p[3], p[0])) / 6;
    double l2 = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) l2 += dist2(p[i], p[j]);
    sum += V > 0 ? 12 * std::cbrt(9 * V * V) / l2 : 0;
    ++n;
  }
  return n ? sum / static_cast<double>(n) : 0;
}

double Mesher::size_share() const {
  // Edges of the meshed regions against the size at their midpoint (the
  // size function, or the vertices' interpolated sizes).
  std::vector<std::uint64_t> edges;
  for (int t = 0; t < static_cast<int>(dt_.tets().size()); ++t) {
    if (!dt_.alive(t) || dt_.tag(t) <= 0) continue;
    const auto& v = dt_.tet(t).v;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) edges.push_back(ekey(v[i], v[j]));
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  long long in = 0;
  for (const auto e : edges) {
    const int a = static_cast<int>(e >> 32), b = static_cast<int>(e & 0xffffffffu);
    const Point3 &pa = dt_.point(a), &pb = dt_.point(b);
    const Point3 m{0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])};
    const double l = std::sqrt(dist2(pa, pb)) / size_at(m, 0.5 * (h_[a] + h_[b]));
    in += l >= std::sqrt(0.5) && l <= std::sqrt(2.0);
  }
  return edges.empty() ? 0 : static_cast<double>(in) / static_cast<double>(edges.size());
}

VolumeMesh Mesher::run(TetMeshReport& rep) {
  auto t = Clock::now();
  const int nsv = static_cast<int>(s_.points.size());
  h_.assign(Delaunay3::kSuper, 0);
  kind_.assign(Delaunay3::kSuper, -1);
  plan_facets();
  std::vector<Point3> kept;
  std::vector<int> kept_of;
  for (int v = 0; v < nsv; ++v)
    if (on_segment_[v]) kept.push_back(s_.points[v]), kept_of.push_back(v);
  input_id_.assign(nsv, -1);
  const std::vector<int> ids = dt_.insert_all(kept);
  for (std::size_t k = 0; k < kept.size(); ++k) input_id_[kept_of[k]] = ids[k];
  // Ids follow insertion order: size and kind by id.
  h_.resize(dt_.n_vertices(), 0);
  kind_.resize(dt_.n_vertices(), 1);
  {
    std::vector<double> sum(nsv, 0);
    std::vector<int> cnt(nsv, 0);
    for (const auto& T : s_.triangles)
      for (int k = 0; k < 3; ++k) {
        const double l = std::sqrt(dist2(s_.points[T[k]], s_.points[T[(k + 1) % 3]]));
        sum[T[k]] += l, sum[T[(k + 1) % 3]] += l;
        cnt[T[k]] += 1, cnt[T[(k + 1) % 3]] += 1;
      }
    for (int v = 0; v < nsv; ++v)
      if (input_id_[v] >= 0) h_[input_id_[v]] = size_at(s_.points[v], sum[v] / std::max(1, cnt[v]));
  }
  phase(rep, "delaunay", t);
  build_facets();
  rep.facets = static_cast<int>(facets_.size());
  for (const auto& [k, fs] : segs_) seg_queue_.push_back(k);
  for (const auto& [k, f] : subfacets_) face_queue_.emplace_back(f, k);
  recover_verified();
  flood_regions();
  if (o_.recovery == Recovery::Constrained) make_constrained(rep);
  count_steiner(rep);
  phase(rep, "recovery", t);
  if (o_.refine && constrained_) {
    refine_constrained();
    phase(rep, "refinement", t);
  } else if (o_.refine) {
    refine_surface();
    recover_verified();
    flood_regions();
    refine_volume();
    recover_verified();
    flood_regions();
    phase(rep, "refinement", t);
  }
  // Lloyd until the mean quality reaches the target: the first iterations
  // gain the most, and a mesh that is there already gains little per
  // rebuild.
  for (int it = 0; it < o_.cvdt_iterations; ++it) {
    rep.cvdt_energy.push_back(lloyd_step());
    rep.cvdt_mean_ratio.push_back(mean_ratio_mean());
    rep.cvdt_iterations = it + 1;
    if (o_.cvdt_mean_ratio > 0 && rep.cvdt_mean_ratio.back() >= o_.cvdt_mean_ratio) break;
  }
  if (o_.cvdt_iterations > 0) phase(rep, "cvdt", t);
  if (o_.refine) {
    // The surface is final from here on: its faces in a plain set (one
    // lookup each, no check against the facet triangulations).
    std::unordered_set<FKey, FKeyHash> surface;
    const auto& faces = constrained_ ? cfaces_ : subfacets_;
    const std::vector<std::pair<FKey, int>> all(faces.begin(), faces.end());
    for (const auto& [k, f] : all)
      if (face_facet(k) == f) surface.insert(k);
    detail::SliverGuards g;
    g.constraint_face = [this, &surface](int tt, int i) {
      const auto& v = dt_.tet(tt).v;
      const int a = v[kTetFace[i][0]], b = v[kTetFace[i][1]], c = v[kTetFace[i][2]];
      return on_surface(a) && on_surface(b) && on_surface(c) && surface.count(fkey(a, b, c)) > 0;
    };
    g.segment = [this](int a, int b) { return on_surface(a) && on_surface(b) && is_segment(a, b); };
    g.movable = [this](int v) { return kind_[v] == 0; };
    g.added = [this](int v) {
      // Its size: the mean of its neighbours'.
      dt_.vertex_star(v, star_);
      double h = 0;
      int n = 0;
      for (const int u : star_)
        for (const int w : dt_.tet(u).v)
          if (w != v) h += h_[w], ++n;
      h_.push_back(n ? h / n : 0);
      kind_.push_back(0);
    };
    const auto st = detail::remove_slivers(dt_, g, kSliverDegrees, 12);
    rep.flips = st.flips23 + st.flips32 + st.flips44;
    rep.moves = st.moves;
    rep.sliver_insertions = st.insertions;
    phase(rep, "slivers", t);
  }
  VolumeMesh m = output();
  rep.regions = regions_;
  rep.size_share = size_share();
  phase(rep, "output", t);
  return m;
}

}  // namespace detail

using detail::Delaunay3;
using detail::Mesher;

VolumeMesh tetmesh(const Surface& surface, const TetMeshOptions& options, TetMeshReport* report) {
  check_surface(surface, "tetmesh");
  TetMeshReport local;
  TetMeshReport& rep = report ? *report : local;
  rep = TetMeshReport{};
  rep.input_vertices = static_cast<int>(surface.points.size());
  rep.input_triangles = static_cast<int>(surface.triangles.size());
  Point3 lo = surface.points[0], hi = lo;
  for (const auto& p : surface.points)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  Mesher mesher(surface, options, lo, hi);
  VolumeMesh m = mesher.run(rep);
  if (m.tetrahedra.empty())
    throw NumericalError("tetmesh: no tetrahedron lies inside the surface (its recovery failed)");
  if (const MeshCheck c = m.check(); !c.ok)
    throw InternalError("tetmesh: the output is invalid: " + c.message);
  rep.vertices = m.n_vertices();
  rep.tetrahedra = m.n_tetrahedra();
  rep.boundary_triangles = m.n_triangles();
  rep.quality = tet_quality(m);
  return m;
}

VolumeMesh delaunay_tetrahedralization(const std::vector<Point3>& points) {
  COADAPT_CHECK(points.size() >= 4, "delaunay: ", points.size(), " points (at least 4 needed)");
  Point3 lo = points[0], hi = lo;
  for (const auto& p : points)
    for (int k = 0; k < 3; ++k) {
      COADAPT_CHECK(std::isfinite(p[k]), "delaunay: a point has a non-finite coordinate");
      lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
    }
  Delaunay3 dt(lo, hi);
  dt.insert_all(points);
  return dt.to_volume_mesh();
}

}  // namespace coadapt
