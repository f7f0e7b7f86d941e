#pragma once
// The remesher's working mesh: triangles with neighbour links, edge markers
// and per-vertex metrics, and the local operations (split, collapse, flip,
// move) that keep it valid. Private to coadapt::mesh.
//
// Conventions: triangle t has vertices v[t] = (v0, v1, v2) counter-clockwise;
// "edge i" of t is the edge opposite vertex i, (v[i+1], v[i+2]). nb[t][i]
// encodes the neighbour across edge i as 3·t' + j (edge j of t' is the same
// edge) or -1 at the boundary; mk[t][i] is its marker or kNone.

#include <array>
#include <climits>
#include <vector>

#include "boundary_reference.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/mesh/remesh.hpp"

namespace coadapt::detail {

constexpr int kNone = INT_MIN;  // "edge not marked"

/// The largest turn (degrees) a collapse may leave at a boundary curve's
/// vertex: half the ridge angle, so that coarsening never makes a curve
/// point look like a corner when the mesh is read back, and a circle keeps
/// at least 16 edges (its new points come from arcs through its vertices,
/// which must resolve it).
constexpr double kMaxCurveTurn = kRidgeAngle / 2;

struct OpStats {
  long splits = 0, collapses = 0, flips = 0, moves = 0;
};

/// The field's metric at a mesh's vertices with their point-location hints,
/// carried from one working mesh to the next instead of sampled again.
struct VertexMetric {
  std::vector<Tensor2> metric;
  std::vector<int> hint;
  /// Vertex a becomes new_index[a].
  void renumber(const std::vector<int>& new_index);
};

class WorkMesh {
 public:
  /// \pre mesh.check().ok; vertex metrics (and location hints) are
  /// `*carried` when given (one per vertex), else sampled from `field`.
  WorkMesh(const Mesh& mesh, const MetricField& field, const VertexMetric* carried = nullptr);

  /// Room for this many vertices (and twice as many triangles) without reallocation.
  void reserve(int n_vertices);
  /// The metrics (and hints) of the live vertices, in the vertex order of `to_mesh`.
  VertexMetric live_metric() const;
  /// The live part as a `Mesh` (vertices and triangles renumbered in order).
  Mesh to_mesh() const;

  // --- queries -----------------------------------------------------------
  int n_triangle_slots() const { return static_cast<int>(v.size()); }
  int n_vertex_slots() const { return static_cast<int>(p.size()); }
  int n_live_vertices() const { return live_vertices_; }
  int n_live_triangles() const { return live_triangles_; }
  bool alive(int t) const { return !tdead[t]; }
  double length(int a, int b) const { return edge_length(p[a], p[b], m[a], m[b]); }
  double quality(int t) const;
  /// Triangles around vertex a, counter-clockwise; for a boundary vertex the
  /// first one has the boundary edge (a, next) on its clockwise side.
  void ball(int a, std::vector<int>& tris) const;
  /// The triangle and edge index of the edge (a, b), or false when absent.
  bool find_edge(int a, int b, int& t, int& i) const;
  /// The two neighbours of boundary vertex a along its segment (the marked
  /// edges at a with a's marker); false when there are not two.
  bool segment_neighbours(int a, int& e1, int& e2) const;
  int local(int t, int a) const { return v[t][0] == a ? 0 : v[t][1] == a ? 1 : 2; }

  /// x (a point placed on the boundary curve of `marker` by the local rule,
  /// between vertices `length` apart) projected onto the reference geometry
  /// when there is one and it is within a quarter of `length`.
  Point2 on_reference(const Point2& x, int marker, double length) const {
    return reference ? reference->project(x, marker, 0.25 * length) : x;
  }
  /// Whether collapsing boundary vertex a onto b keeps the boundary curve
  /// turning by at most kMaxCurveTurn at the vertices beside the new edge.
  bool keeps_curve_resolved(int a, int b) const;
  /// The point at chord parameter s of the boundary curve between the ends
  /// a and b of a marked edge (`boundary_arc_point` with their segment
  /// neighbours beyond them).
  Point2 boundary_point(int a, int b, double s) const;

  // --- operations (each returns false and changes nothing when invalid) ---
  /// Splits edge i of t at its metric midpoint (on the boundary curve for a
  /// marked edge).
  bool split(int t, int i);
  /// Moves vertex a onto b and removes it (edge (a, b) must exist). Checks
  /// kinds (corners stay, boundary vertices only along their segment), the
  /// link condition, exact orientation, the longest new edge (≤ max_length)
  /// and the quality (new minimum ≥ min_quality_ratio × old minimum).
  bool collapse(int a, int b, double max_length, double min_quality_ratio);
  /// Flips edge i of t when the metric Delaunay criterion asks for it (or
  /// unconditionally with `force`), never a marked edge, never into an
  /// inverted or degenerate pair (exact orientation).
  bool flip_if_better(int t, int i);
  /// Metric Delaunay flips to a fixed point (at most `max_sweeps`): the first
  /// sweep tests every edge once (only those of triangles with a vertex
  /// touched at or after epoch `since`, when since > 0), later ones only the
  /// triangles changed by the previous sweep. Returns the number of flips.
  long flip_sweeps(int max_sweeps, int since = 0);
  /// Moves vertex a to x when every triangle of its ball stays positively
  /// oriented (exact) and, if `min_quality` ≥ 0, the ball's minimum metric
  /// quality with the new metric is at least `min_quality`; then the new
  /// qualities of the ball's triangles are in `new_quality` (when not null).
  bool move(int a, const Point2& x, const std::vector<int>& ball_tris, double min_quality,
            std::vector<double>* new_quality = nullptr);
  /// Whether vertex a (or, for an edge or triangle, one of its vertices)
  /// changed at or after epoch `since`: moved, or its ball changed.
  bool touched_since(int a, int since) const { return touched[a] >= since; }
  /// The metric field value at x, with vertex a's location hint.
  Tensor2 metric_at(const Point2& x, int a) const { return field_.at(x, hint[a]); }

  // --- data --------------------------------------------------------------
  std::vector<Point2> p;
  std::vector<Tensor2> m;
  std::vector<VertexKind> kind;
  std::vector<int> vmark;
  mutable std::vector<int> hint;
  std::vector<int> vtri;
  std::vector<char> vdead;
  std::vector<std::array<int, 3>> v, nb, mk;
  std::vector<int> region;
  std::vector<char> tdead;
  /// Change epochs: every operation stamps the vertices whose ball it
  /// changes with `epoch` (the caller advances it), so that passes can
  /// revisit only what changed. All vertices start at epoch 1.
  std::vector<int> touched;
  int epoch = 1;
  OpStats stats;
  /// The boundary geometry new boundary points are projected onto (null: the
  /// arcs through the working mesh's own boundary vertices).
  const BoundaryReference* reference = nullptr;

 private:
  int new_triangle();
  int new_vertex(const Point2& x, const Tensor2& metric, int hint_from);
  void touch(int a) { touched[a] = epoch; }
  void link(int enc, int other) {
    if (enc >= 0) nb[enc / 3][enc % 3] = other;
  }
  const MetricField& field_;
  int live_vertices_ = 0, live_triangles_ = 0;
  std::vector<int> free_t_, free_v_;
  mutable std::vector<int> scratch_;
  std::vector<int> ball_a_, ball_b_, ring_a_, ring_b_;
  std::vector<int> stamp_;
  std::vector<int> active_, next_;  ///< flip_sweeps' work lists
  int stamp_counter_ = 0;
};

/// Where boundary vertex a, between its segment neighbours e1 and e2, lands
/// when moved to x along the chord e1 → e2: the point of the circle through
/// e1, a, e2 (the line, when they are collinear) at x's chord parameter.
/// On a circular or straight boundary the vertex stays on it to rounding.
inline Point2 curve_point(const Point2& e1, const Point2& a, const Point2& e2, const Point2& x) {
  const double ex = e2[0] - e1[0], ey = e2[1] - e1[1];
  const double u = ((x[0] - e1[0]) * ex + (x[1] - e1[1]) * ey) / (ex * ex + ey * ey);
  return arc_point(e1, e2, circle_curvature(e1, a, e2), u);
}

/// `optimize_acvt` without validating its input and output (the remesher's
/// mesh is valid by construction and checked once at the end). With
/// `carried`, the field's metric at the vertices is taken from it (when it
/// has one per vertex) and left in it for the optimised positions.
AcvtReport optimize_acvt_unchecked(Mesh& mesh, const MetricField& field, const AcvtOptions& options,
                                   VertexMetric* carried = nullptr,
                                   const BoundaryReference* reference = nullptr);

/// Metric Delaunay predicate (floating point, with a relative tolerance): true
/// when d lies strictly inside the circumellipse of the counter-clockwise
/// triangle (a, b, c) measured in the metric mbar.
bool in_circumellipse(const Point2& a, const Point2& b, const Point2& c, const Point2& d,
                      const Tensor2& mbar);

}  // namespace coadapt::detail
