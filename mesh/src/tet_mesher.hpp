#pragma once
// The tetrahedral mesher's state and phases (tetmesh.cpp: the conforming
// pipeline; tet_constrained.cpp: Du & Wang's constrained recovery on top of
// it). Private to the mesh library.
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Projection_traits_3.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "tet_delaunay.hpp"
#include "tet_optimize.hpp"

namespace coadapt::detail {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Proj = CGAL::Projection_traits_3<K>;
struct FaceInfo {
  bool in = false;  ///< inside the facet
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, Proj>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Proj>;
using Fb = CGAL::Constrained_triangulation_face_base_2<Proj, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<
    Proj, Tds, CGAL::No_constraint_intersection_requiring_constructions_tag>;

/// Tetrahedra with a dihedral angle below this (or above 180° minus it)
/// are worked on by the sliver removal.
constexpr double kSliverDegrees = 18;
/// sin 5°: the refinement splits flatter tetrahedra by their circumcentre.
constexpr double kFlatSine = 0.0872;
/// The radius–edge and flatness rules split tetrahedra whose shortest edge
/// is at least this fraction of the size: finer, near small input features,
/// they would cascade.
constexpr double kSkinnyEdge = 0.1;
/// Surface splits one tetrahedron's circumcentre may cause before the
/// refinement leaves that tetrahedron alone.
constexpr int kMaxSurfaceSplits = 4;

inline K::Point_3 P(const Point3& p) { return K::Point_3(p[0], p[1], p[2]); }
inline Point3 Q(const K::Point_3& p) { return {p.x(), p.y(), p.z()}; }
inline Point3 sub(const Point3& a, const Point3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline double dot(const Point3& a, const Point3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline double dist2(const Point3& a, const Point3& b) {
  const Point3 d = sub(a, b);
  return dot(d, d);
}

inline std::uint64_t ekey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

struct FKey {
  int a, b, c;
  bool operator==(const FKey& o) const { return a == o.a && b == o.b && c == o.c; }
};
struct FKeyHash {
  std::size_t operator()(const FKey& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.a) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(k.b) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(k.c) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};
inline FKey fkey(int a, int b, int c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return {a, b, c};
}

inline double triple(const Point3& a, const Point3& b, const Point3& c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}
inline Point3 cross3(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// Circumcentres in floating point (the CVDT's centroids need no exact
/// construction).
inline Point3 tet_circumcentre(const Point3& p0, const Point3& p1, const Point3& p2,
                               const Point3& p3) {
  const Point3 a = sub(p1, p0), b = sub(p2, p0), c = sub(p3, p0);
  const Point3 bc = cross3(b, c), ca = cross3(c, a), ab = cross3(a, b);
  const double aa = dot(a, a), bb = dot(b, b), cc = dot(c, c);
  const double d = 2 * dot(a, bc);
  return {p0[0] + (aa * bc[0] + bb * ca[0] + cc * ab[0]) / d,
          p0[1] + (aa * bc[1] + bb * ca[1] + cc * ab[1]) / d,
          p0[2] + (aa * bc[2] + bb * ca[2] + cc * ab[2]) / d};
}
inline Point3 triangle_circumcentre(const Point3& p0, const Point3& p1, const Point3& p2) {
  const Point3 a = sub(p1, p0), b = sub(p2, p0);
  const Point3 n = cross3(a, b);
  const double d = 2 * dot(n, n);
  const Point3 u = cross3(n, a), w = cross3(b, n);
  const double aa = dot(a, a), bb = dot(b, b);
  // c − p0 = (|b|² (n × a) + |a|² (b × n)) / (2 |n|²)
  return {p0[0] + (bb * u[0] + aa * w[0]) / d, p0[1] + (bb * u[1] + aa * w[1]) / d,
          p0[2] + (bb * u[2] + aa * w[2]) / d};
}

/// Circumcentre and squared circumradius of a tetrahedron.
inline std::pair<Point3, double> circumsphere(const Point3& p0, const Point3& p1, const Point3& p2,
                                              const Point3& p3) {
  const Point3 c = Q(CGAL::circumcenter(P(p0), P(p1), P(p2), P(p3)));
  return {c, dist2(c, p0)};
}

class Mesher {
 public:
  Mesher(const Surface& s, const TetMeshOptions& o, const Point3& lo, const Point3& hi)
      : s_(s), o_(o), dt_(lo, hi) {}

  VolumeMesh run(TetMeshReport& rep);

 private:
  struct Facet {
    std::unique_ptr<CDT> cdt;
    std::unordered_map<int, CDT::Vertex_handle> vh;
    int ref = 0;
  };

  using Clock = std::chrono::steady_clock;
  void phase(TetMeshReport& rep, const char* name, Clock::time_point& t) {
    const auto now = Clock::now();
    rep.times.emplace_back(name, std::chrono::duration<double>(now - t).count());
    t = now;
    if (o_.progress) o_.progress(name);
  }

  double size_at(const Point3& p, double interpolated) const {
    return o_.size ? o_.size(p) : interpolated;
  }
  bool on_surface(int v) const { return kind_[v] > 0; }

  void plan_facets();
  void build_facets();
  void mark_domain(Facet& F);
  void register_faces_around(int f, CDT::Vertex_handle v);
  int subfacet(const FKey& k);
  bool is_segment(int a, int b) const { return segs_.count(ekey(a, b)) > 0; }
  bool has_edge(int a, int b);
  bool has_face(int a, int b, int c);
  bool is_constraint_face(int t, int i);

  int insert_point(const Point3& p, int hint, double h, signed char kind);
  void queue_destroyed(const std::vector<int>& cavity);
  bool split_segment(std::uint64_t key);
  void recover_verified();
  void fix_subfacet(int f, const FKey& k);
  void split_facet_at(int f, const Point3& c, CDT::Face_handle hint, const FKey& missing);
  void recover();
  void refine_surface();
  void refine_volume();
  void flood_regions();
  double lloyd_step();
  VolumeMesh output() const;
  /// The facet a face belongs to (−1: not a surface face): the facets'
  /// triangulations in conforming mode, the face set once constrained.
  int face_facet(const FKey& k);
  void count_steiner(TetMeshReport& rep) const;

  // Constrained mode (tet_constrained.cpp).
  void make_constrained(TetMeshReport& rep);
  bool split_off_surface(int s);
  bool tiles_cavity(const std::vector<int>& cav, const std::vector<std::array<int, 4>>& fresh,
                    int s) const;
  bool collapse_vertex(int v);
  bool relocate_vertex(int v);
  void refine_constrained();
  void reinsert_interior();
  int flip_to_delaunay(const SliverGuards& g);
  bool encroaches_surface(int v, const Point3& p);
  double size_share() const;
  double mean_ratio_mean() const;
  void check_budget() const {
    if (dt_.n_vertices() - Delaunay3::kSuper > o_.max_vertices)
      throw NumericalError(detail::concat("tetmesh: more than ", o_.max_vertices,
                                          " vertices (the size asked is too fine, or the "
                                          "recovery of the surface does not end)"));
  }

  const Surface& s_;
  const TetMeshOptions& o_;
  Delaunay3 dt_;
  std::vector<double> h_;          // size at each vertex (kernel ids)
  std::vector<signed char> kind_;  // 0 interior, 1 input vertex, 2 Steiner point on the surface,
                                   // −2 removed
  std::vector<int> input_id_;      // surface vertex → kernel id (−1: inside a facet, dropped)
  std::vector<int> facet_of_;      // input triangle → facet
  std::vector<std::vector<int>> facet_tris_;                       // facet → input triangles
  std::unordered_map<std::uint64_t, std::vector<int>> edge_tris_;  // input edge → triangles
  std::vector<char> on_segment_;                                   // input vertex on a segment
  std::vector<Facet> facets_;
  std::unordered_map<std::uint64_t, std::vector<int>> segs_;  // subsegment → facets it bounds
  std::unordered_map<FKey, int, FKeyHash> subfacets_;         // → facet (checked on use)
  std::deque<std::uint64_t> seg_queue_;
  std::deque<std::pair<int, FKey>> face_queue_;
  std::vector<int> cav_, bnd_, star_;
  int regions_ = 0;
  // Constrained mode: once the Steiner points are off the surface its faces
  // are the input triangles, kept in `cfaces_` (→ facet) and protected by
  // the kernel's `blocked`; interior points are inserted into the boundary
  // mesh `base_` (vertices below `base_n_`) by constrained insertion.
  bool constrained_ = false;
  std::unordered_map<FKey, int, FKeyHash> cfaces_;
  std::unique_ptr<Delaunay3> base_;
  int base_n_ = 0;
  bool track_created_ = false;  // refinement: surface insertions report their tetrahedra
  std::vector<int> created_;
};

}  // namespace coadapt::detail
