// Initial quality mesh of a PSLG: CGAL constrained Delaunay triangulation and
// Delaunay refinement. The only coadapt code here is the bookkeeping that turns
// CGAL's triangulation into a `Mesh` with boundary markers and regions.
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <queue>
#include <unordered_map>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"

namespace coadapt {

namespace {

struct VertexInfo {
  int input = -1;  ///< index of the PSLG vertex, -1 for Steiner points
  int id = -1;     ///< index in the output mesh, -1 when unused
  int scratch = -1;
};
struct FaceInfo {
  int id = -1;  ///< index in the output mesh
  int region = 0;
  bool outer = false;  ///< reachable from infinity without crossing a constraint
};

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vbb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, K>;
using Vb = CGAL::Delaunay_mesh_vertex_base_2<K, Vbb>;
using Fbbb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fbb = CGAL::Constrained_triangulation_face_base_2<K, Fbbb>;
using Fb = CGAL::Delaunay_mesh_face_base_2<K, Fbb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<
    K, Tds, CGAL::No_constraint_intersection_requiring_constructions_tag>;
using Criteria = CGAL::Delaunay_mesh_size_criteria_2<CDT>;
using VH = CDT::Vertex_handle;
using FH = CDT::Face_handle;

/// Marks the faces reachable from the infinite vertex without crossing a constraint.
void mark_outer(CDT& cdt) {
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info().outer = false;
  std::queue<FH> queue;
  auto circ = cdt.incident_faces(cdt.infinite_vertex()), done = circ;
  do {
    circ->info().outer = true;
    queue.push(circ);
  } while (++circ != done);
  while (!queue.empty()) {
    const FH f = queue.front();
    queue.pop();
    for (int i = 0; i < 3; ++i) {
      const FH n = f->neighbor(i);
      if (n->info().outer || cdt.is_constrained(CDT::Edge(f, i))) continue;
      n->info().outer = true;
      queue.push(n);
    }
  }
}

std::string pt(const Point2& p) { return detail::concat("(", p[0], ", ", p[1], ")"); }

/// The domain's boundary curves: which input vertices are smooth points of a
/// curve (two segments of one marker turning by at most the ridge angle),
/// their neighbours along it, and the circles of the markers.
struct Curves {
  std::vector<char> smooth;
  std::vector<std::array<int, 2>> along;  ///< a smooth vertex's two neighbours
  const Domain& domain;

  /// With `keep`, the smooth vertices are those it flags and every vertex
  /// beyond it (those a subdivision added); else the angle test decides.
  Curves(const Domain& d, double ridge_angle, const std::vector<char>* keep = nullptr) : domain(d) {
    const int n = static_cast<int>(d.vertices.size());
    std::vector<std::vector<int>> at(n);
    for (int k = 0; k < static_cast<int>(d.segments.size()); ++k) {
      at[d.segments[k].a].push_back(k);
      at[d.segments[k].b].push_back(k);
    }
    smooth.assign(n, 0);
    along.assign(n, {-1, -1});
    for (int v = 0; v < n; ++v) {
      if (at[v].size() != 2) continue;
      const Segment &s0 = d.segments[at[v][0]], &s1 = d.segments[at[v][1]];
      if (s0.marker != s1.marker) continue;
      const int a = s0.a == v ? s0.b : s0.a, b = s1.a == v ? s1.b : s1.a;
      if (keep ? v < static_cast<int>(keep->size()) && !(*keep)[v]
               : turning_angle(d.vertices[a], d.vertices[v], d.vertices[b]) > ridge_angle)
        continue;
      smooth[v] = 1;
      along[v] = {a, b};
    }
  }

  const BoundaryCircle* circle(int marker) const {
    for (const auto& c : domain.circles)
      if (c.marker == marker) return &c;
    return nullptr;
  }
  /// Whether the segment (a, b) of `marker` is curved.
  bool curved(int a, int b, int marker) const { return circle(marker) || smooth[a] || smooth[b]; }
  /// The point at chord parameter t of the curve over the segment (a, b).
  Point2 at(int a, int b, int marker, double t) const {
    const auto& p = domain.vertices;
    const Point2 x{p[a][0] + t * (p[b][0] - p[a][0]), p[a][1] + t * (p[b][1] - p[a][1])};
    if (const auto* c = circle(marker)) return onto(*c, x);
    const auto beyond = [&](int v, int from) -> const Point2* {
      if (!smooth[v]) return nullptr;
      return &p[along[v][0] == from ? along[v][1] : along[v][0]];
    };
    return boundary_arc_point(beyond(a, b), p[a], p[b], beyond(b, a), t);
  }
  static Point2 onto(const BoundaryCircle& c, const Point2& x) {
    const double dx = x[0] - c.centre[0], dy = x[1] - c.centre[1], r = std::hypot(dx, dy);
    return {c.centre[0] + c.radius * dx / r, c.centre[1] + c.radius * dy / r};
  }
};

/// The domain with its curved segments subdivided on their curve into
/// pieces of at most `max_edge` (CGAL then splits chords that are already
/// close to the curve, and the projection of its points stays small).
Domain subdivide_curves(const Domain& d, const Curves& curves, double max_edge) {
  Domain out = d;
  out.segments.clear();
  for (const auto& sg : d.segments) {
    const auto& p = d.vertices;
    const double len = std::hypot(p[sg.b][0] - p[sg.a][0], p[sg.b][1] - p[sg.a][1]);
    const int k = curves.curved(sg.a, sg.b, sg.marker)
                      ? static_cast<int>(std::min(1e5, std::ceil(len / max_edge)))
                      : 1;
    int from = sg.a;
    for (int i = 1; i < k; ++i) {
      out.vertices.push_back(curves.at(sg.a, sg.b, sg.marker, static_cast<double>(i) / k));
      const int v = static_cast<int>(out.vertices.size()) - 1;
      out.segments.push_back({from, v, sg.marker});
      from = v;
    }
    out.segments.push_back({from, sg.b, sg.marker});
  }
  return out;
}

}  // namespace

Mesh triangulate(const Domain& input_domain, const TriangulateOptions& options) {
  COADAPT_CHECK(options.max_edge > 0 && std::isfinite(options.max_edge),
                "initial mesh size must be positive and finite, got ", options.max_edge);
  COADAPT_CHECK(options.shape_bound > 0 && options.shape_bound <= 0.25,
                "mesh shape bound must lie in (0, 0.25], got ", options.shape_bound);
  input_domain.validate();
  COADAPT_CHECK(options.ridge_angle >= 0 && options.ridge_angle <= 180,
                "ridge angle must lie in [0, 180] degrees, got ", options.ridge_angle);
  const Curves input_curves(input_domain, options.ridge_angle);
  // An arc through a coarse polygon's smooth vertices can bulge across
  // another segment (a hole close to a side): then the polygon as given,
  // its segments straight.
  bool follow_curves = true;
  Domain domain = subdivide_curves(input_domain, input_curves, options.max_edge);
  try {
    domain.validate();
  } catch (const InputError&) {
    domain = input_domain;
    follow_curves = false;
  }
  const Curves curves(domain, 0, &input_curves.smooth);
  {
    double x0 = domain.vertices[0][0], x1 = x0, y0 = domain.vertices[0][1], y1 = y0;
    for (const auto& p : domain.vertices) {
      x0 = std::min(x0, p[0]);
      x1 = std::max(x1, p[0]);
      y0 = std::min(y0, p[1]);
      y1 = std::max(y1, p[1]);
    }
    // An equilateral triangle of side h has area 0.433 h²; refinement makes
    // edges shorter than the bound, so this estimate is low by a small factor.
    const double estimate = (x1 - x0) * (y1 - y0) / (0.433 * options.max_edge * options.max_edge);
    COADAPT_CHECK(estimate < 2e8, "initial mesh size ", options.max_edge, " would give about ",
                  estimate, " triangles (limit 2e8)");
  }

  CDT cdt;
  std::vector<VH> handles(domain.vertices.size());
  VH hint;
  for (std::size_t i = 0; i < domain.vertices.size(); ++i) {
    const auto& p = domain.vertices[i];
    handles[i] = cdt.insert(K::Point_2(p[0], p[1]), hint == VH() ? FH() : hint->face());
    handles[i]->info().input = static_cast<int>(i);
    hint = handles[i];
  }
  for (const auto& s : domain.segments) cdt.insert_constraint(handles[s.a], handles[s.b]);

  // Seeds must lie in a bounded part of the domain (CGAL's semantics).
  mark_outer(cdt);
  std::vector<K::Point_2> seeds;
  for (std::size_t h = 0; h < domain.holes.size(); ++h) {
    const auto& p = domain.holes[h];
    const FH f = cdt.locate(K::Point_2(p[0], p[1]));
    COADAPT_CHECK(f != FH() && !cdt.is_infinite(f) && !f->info().outer, "hole ",
                  static_cast<int>(h) + domain.first_number, " seed ", pt(p),
                  " lies outside the domain");
    seeds.emplace_back(p[0], p[1]);
  }
  for (std::size_t r = 0; r < domain.regions.size(); ++r) {
    const auto& p = domain.regions[r].seed;
    const FH f = cdt.locate(K::Point_2(p[0], p[1]));
    COADAPT_CHECK(f != FH() && !cdt.is_infinite(f) && !f->info().outer, "region ",
                  static_cast<int>(r) + domain.first_number, " seed ", pt(p),
                  " lies outside the domain");
  }

  CGAL::refine_Delaunay_mesh_2(cdt, seeds.begin(), seeds.end(),
                               Criteria(options.shape_bound, options.max_edge), false);

  // Number the faces in the domain and the vertices they use.
  Mesh mesh;
  int n_faces = 0, n_vertices = 0;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    f->info().id = f->is_in_domain() ? n_faces++ : -1;
  }
  COADAPT_CHECK(n_faces > 0, "the domain encloses no area to mesh");
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) v->info().id = -1;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().id < 0) continue;
    for (int i = 0; i < 3; ++i) {
      const VH v = f->vertex(i);
      if (v->info().id < 0) v->info().id = -2;  // used; numbered below in vertex order
    }
  }
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    if (v->info().id == -2) {
      v->info().id = n_vertices++;
      mesh.points.push_back({v->point().x(), v->point().y()});
    }
  }
  mesh.triangles.resize(n_faces);
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().id < 0) continue;
    mesh.triangles[f->info().id] = {f->vertex(0)->info().id, f->vertex(1)->info().id,
                                    f->vertex(2)->info().id};
  }

  // Boundary markers: every segment is a chain of constrained edges whose inner
  // vertices are Steiner points of constrained degree 2. Walk each chain.
  std::unordered_map<std::uint64_t, int> edge_marker;
  auto key = [](VH a, VH b) {
    const auto x = static_cast<std::uint64_t>(std::min(a->info().scratch, b->info().scratch));
    const auto y = static_cast<std::uint64_t>(std::max(a->info().scratch, b->info().scratch));
    return (x << 32) | y;
  };
  {
    int counter = 0;
    for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v)
      v->info().scratch = counter++;
  }
  std::unordered_map<int, std::vector<VH>> constrained_nbrs;
  for (auto e = cdt.finite_edges_begin(); e != cdt.finite_edges_end(); ++e) {
    if (!cdt.is_constrained(*e)) continue;
    const VH a = e->first->vertex(CDT::cw(e->second));
    const VH b = e->first->vertex(CDT::ccw(e->second));
    constrained_nbrs[a->info().scratch].push_back(b);
    constrained_nbrs[b->info().scratch].push_back(a);
  }
  std::vector<int> steiner_marker(static_cast<std::size_t>(n_vertices), 0);
  std::vector<std::pair<int, Point2>> chord_points;  // Steiner points moved onto a curve
  for (const auto& s : domain.segments) {
    const VH start = handles[s.a], goal = handles[s.b];
    bool found = false;
    for (const VH first : constrained_nbrs[start->info().scratch]) {
      std::vector<VH> chain{start, first};
      while (chain.back()->info().input < 0) {
        const auto& nb = constrained_nbrs[chain.back()->info().scratch];
        COADAPT_VERIFY(nb.size() == 2, "Steiner point on a constraint with ", nb.size(),
                       " constrained edges");
        chain.push_back(nb[0] == chain[chain.size() - 2] ? nb[1] : nb[0]);
      }
      if (chain.back() != goal) continue;
      const bool curved = follow_curves && curves.curved(s.a, s.b, s.marker);
      const Point2 &pa = domain.vertices[s.a], &pb = domain.vertices[s.b];
      const double ex = pb[0] - pa[0], ey = pb[1] - pa[1];
      for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
        edge_marker[key(chain[i], chain[i + 1])] = s.marker;
        const int id = chain[i + 1]->info().id;
        if (chain[i + 1]->info().input < 0 && id >= 0) {
          steiner_marker[id] = s.marker;
          if (curved) {
            // CGAL split the chord: the point goes onto the curve.
            Point2& x = mesh.points[id];
            const double t = ((x[0] - pa[0]) * ex + (x[1] - pa[1]) * ey) / (ex * ex + ey * ey);
            chord_points.emplace_back(id, x);
            x = curves.at(s.a, s.b, s.marker, t);
          }
        }
      }
      found = true;
      break;
    }
    COADAPT_VERIFY(found, "segment chain not found in the triangulation");
  }

  // Marked edges: the domain boundary and interfaces, once each.
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().id < 0) continue;
    for (int i = 0; i < 3; ++i) {
      const FH n = f->neighbor(i);
      const bool n_in = !cdt.is_infinite(n) && n->info().id >= 0;
      const bool constrained = cdt.is_constrained(CDT::Edge(f, i));
      if (n_in && (!constrained || n->info().id < f->info().id)) continue;
      COADAPT_VERIFY(constrained, "domain boundary edge is not a constraint");
      const VH a = f->vertex(CDT::ccw(i)), b = f->vertex(CDT::cw(i));
      const auto it = edge_marker.find(key(a, b));
      COADAPT_VERIFY(it != edge_marker.end(), "constrained edge without a segment");
      mesh.edges.push_back({a->info().id, b->info().id});
      mesh.edge_markers.push_back(it->second);
    }
  }

  // Vertex classification.
  mesh.vertex_kinds.assign(n_vertices, VertexKind::Interior);
  mesh.vertex_markers.assign(n_vertices, 0);
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    const int id = v->info().id;
    if (id < 0) continue;
    const int input = v->info().input;
    if (input >= 0 && curves.smooth[input]) {
      mesh.vertex_kinds[id] = VertexKind::Boundary;
    } else if (input >= 0) {
      mesh.vertex_kinds[id] = VertexKind::Corner;
    } else if (steiner_marker[id] != 0) {
      mesh.vertex_kinds[id] = VertexKind::Boundary;
      mesh.vertex_markers[id] = steiner_marker[id];
    }
  }
  for (int e = 0; e < mesh.n_edges(); ++e)
    for (const int v : mesh.edges[e])
      if (mesh.vertex_kinds[v] != VertexKind::Interior && mesh.vertex_markers[v] == 0)
        mesh.vertex_markers[v] = mesh.edge_markers[e];

  // Regions: flood fill from each seed without crossing constraints.
  mesh.triangle_regions.assign(n_faces, 0);
  for (const auto& r : domain.regions) {
    FH f = cdt.locate(K::Point_2(r.seed[0], r.seed[1]));
    if (f == FH() || cdt.is_infinite(f) || f->info().id < 0) continue;  // seed in a hole
    std::vector<char> seen(n_faces, 0);
    std::queue<FH> queue;
    queue.push(f);
    seen[f->info().id] = 1;
    while (!queue.empty()) {
      const FH g = queue.front();
      queue.pop();
      mesh.triangle_regions[g->info().id] = r.attribute;
      for (int i = 0; i < 3; ++i) {
        const FH n = g->neighbor(i);
        if (cdt.is_infinite(n) || n->info().id < 0 || seen[n->info().id] ||
            cdt.is_constrained(CDT::Edge(g, i)))
          continue;
        seen[n->info().id] = 1;
        queue.push(n);
      }
    }
  }

  // A point moved onto a concave curve can invert a thin triangle beside it
  // (the subdivision makes that rare): those go back onto their chord.
  if (!chord_points.empty() && !mesh.check().ok)
    for (const auto& [id, x] : chord_points) mesh.points[id] = x;
  reorder_for_locality(mesh);
  const auto c = mesh.check();
  COADAPT_VERIFY(c.ok, "triangulate produced an invalid mesh: ", c.message);
  return mesh;
}

}  // namespace coadapt
