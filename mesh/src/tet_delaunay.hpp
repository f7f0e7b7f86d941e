#pragma once
// The 3D Delaunay kernel of the tetrahedral mesher: Bowyer–Watson insertion
// into a triangulation of a box-enclosing super-tetrahedron, with exact
// predicates (CGAL's filtered kernel), symbolic perturbation for co-spherical
// points, a cavity made star-shaped with respect to the new point before it is
// re-triangulated (Du & Wang's robust insertion), and optional blocked faces
// the cavity may not cross (the constraints a recovered boundary protects).
#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "coadapt/mesh/volume_mesh.hpp"

namespace coadapt::detail {

/// Face i of tetrahedron (v0, v1, v2, v3) is the one opposite v_i, its
/// vertices ordered so that v_i lies on its positive side.
inline constexpr int kTetFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};

struct Tet {
  std::array<int, 4> v;  ///< vertices, positively oriented
  std::array<int, 4> n;  ///< n[i]: 4·(neighbour across face i) + its face index; −1 on the hull
};

/// +1 when p is strictly inside the circumsphere of the positively oriented
/// (a, b, c, d), −1 outside; co-spherical points are decided by the
/// symbolic perturbation of Devillers & Teillaud (points perturbed in
/// lexicographic order), as CGAL's Delaunay_triangulation_3 does, so the
/// triangulation is unique and never 0 is returned.
int insphere_perturbed(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                       const Point3& p);

/// The kernel's filtered predicates (exposed for the tests): the signs of
/// CGAL's orientation and side_of_oriented_sphere.
int orient_filtered(const Point3& a, const Point3& b, const Point3& c, const Point3& d);
int insphere_filtered(const Point3& a, const Point3& b, const Point3& c, const Point3& d,
                      const Point3& e);

class Delaunay3 {
 public:
  /// The super-tetrahedron's four vertices (ids 0–3) enclose `lo`–`hi` with a
  /// wide margin; real vertices get ids from 4.
  Delaunay3(const Point3& lo, const Point3& hi);

  static constexpr int kSuper = 4;

  /// Inserts p; returns its vertex id, or the id of an existing vertex at
  /// exactly p. `hint`: a tetrahedron to start the walk from (−1: the last
  /// one created).
  int insert(const Point3& p, int hint = -1);

  /// Inserts points in BRIO/Hilbert order (CGAL's spatial sort); returns
  /// their vertex ids in input order.
  std::vector<int> insert_all(const std::vector<Point3>& points);

  /// The tetrahedron containing p (on its closure), walking from `start`.
  int locate(const Point3& p, int start) const;

  /// The conflict cavity of p from tetrahedron `start` (which must contain
  /// p): the tetrahedra whose circumsphere contains p, reachable without
  /// crossing a blocked face, then shrunk until every boundary face sees p
  /// strictly (star-shaped). `tets` gets the cavity, `boundary` its faces as
  /// 4·tet + face. Returns false when no star-shaped cavity contains p
  /// (p lies on a blocked face or outside the reachable region).
  bool cavity(const Point3& p, int start, std::vector<int>& tets, std::vector<int>& boundary);

  /// Makes a given cavity star-shaped with respect to p by removing the
  /// tetrahedra behind faces that do not see p strictly (exposed for tests).
  /// `must_keep` is never removed; false when it would have to be.
  bool make_star_shaped(const Point3& p, int must_keep, std::vector<int>& tets,
                        std::vector<int>& boundary);

  /// make_star_shaped on a cavity given by hand (tests): marks it first.
  bool make_star_shaped_for_test(const Point3& p, int must_keep, std::vector<int>& tets,
                                 std::vector<int>& boundary);

  /// Replaces a star-shaped cavity by the tetrahedra joining p (new vertex
  /// id `vp`) to its boundary faces; returns one of them.
  int fill_cavity(int vp, const std::vector<int>& tets, const std::vector<int>& boundary);

  /// Adds a vertex without inserting it (its id); fill_cavity makes it live.
  int add_vertex(const Point3& p);

  bool in_conflict(int t, const Point3& p) const;
  int orient_face(int t, int face, const Point3& p) const;

  int n_tets_alive() const { return static_cast<int>(tets_.size() - free_.size()); }
  int n_vertices() const { return static_cast<int>(points_.size()); }
  bool alive(int t) const { return tets_[t].v[0] >= 0; }
  const Tet& tet(int t) const { return tets_[t]; }
  const std::vector<Tet>& tets() const { return tets_; }
  const Point3& point(int v) const { return points_[v]; }
  std::vector<Point3>& points() { return points_; }
  const std::vector<Point3>& points() const { return points_; }
  /// A live tetrahedron incident to vertex v.
  int vertex_tet(int v) const { return vertex_tet_[v]; }
  /// The tetrahedra incident to vertex v.
  void vertex_star(int v, std::vector<int>& out) const;
  bool has_super_vertex(int t) const {
    const auto& v = tets_[t].v;
    return v[0] < kSuper || v[1] < kSuper || v[2] < kSuper || v[3] < kSuper;
  }

  /// True while the triangulation is Delaunay (only Bowyer–Watson
  /// insertions since the last rebuild): a conflict cavity is then
  /// star-shaped by theorem (exact predicates, symbolic perturbation) and
  /// the correction's orientation tests are skipped. Flips and vertex
  /// moves clear it.
  bool delaunay = true;

  /// When set, the cavity never crosses face `face` of tetrahedron `t`
  /// when blocked(t, face) holds.
  std::function<bool(int t, int face)> blocked;

  /// Replaces the tetrahedra `old` (a connected set, one tag) by
  /// positively oriented `fresh` ones covering the same region: faces are
  /// matched by their vertices, the region's outer faces keep their
  /// neighbours. The caller has checked that `fresh` tiles the region
  /// (a flip). `tags`, when given, are the new tetrahedra's tags (the
  /// region may then span several). Returns the new tetrahedra's ids.
  std::vector<int> replace_tets(const std::vector<int>& old,
                                const std::vector<std::array<int, 4>>& fresh,
                                const std::vector<int>* tags = nullptr);

  /// Inserts vertices that already have points (ids into points()) but no
  /// tetrahedra, in Hilbert order, each into its cavity (blocked faces
  /// respected). Returns the ids that could not be inserted (on a blocked
  /// face, or at an existing vertex's point); they stay without
  /// tetrahedra.
  std::vector<int> insert_vertices(const std::vector<int>& ids);

  /// A tag per tetrahedron (the mesher's region): new tetrahedra take the
  /// tag of the cavity tetrahedron whose face they are built on.
  int tag(int t) const { return tag_[t]; }
  void set_tag(int t, int value) { tag_[t] = value; }

  /// Triangulates the current points again from scratch (same vertex ids),
  /// after vertices were moved: one Delaunay rebuild.
  void retriangulate();

  /// The Delaunay triangulation's tetrahedra without the super-vertices
  /// (the convex hull of the real points), ids shifted down by 4.
  VolumeMesh to_volume_mesh() const;

 private:
  int new_tet();
  void reset_super();
  void insert_existing(int v, int& hint);
  std::vector<Point3> points_;
  std::vector<Tet> tets_;
  std::vector<int> free_;
  std::vector<int> vertex_tet_;
  std::vector<int> tag_;
  mutable std::vector<std::uint32_t> mark_;
  mutable std::uint32_t stamp_ = 0;
  int last_ = 0;
  mutable std::uint32_t rng_ = 2463534242u;
  // Scratch of fill_cavity: local numbers of the cavity's vertices, and
  // the new tetrahedra's faces through p by local edge.
  std::vector<int> local_, locals_, edge_table_;
  std::vector<std::size_t> order_;  // insertion order of retriangulate()
  std::vector<int> outside_;
  std::vector<std::array<int, 4>> faces_;
};

}  // namespace coadapt::detail
