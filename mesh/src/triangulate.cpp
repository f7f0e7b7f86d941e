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

}  // namespace

Mesh triangulate(const Domain& domain, const TriangulateOptions& options) {
  COADAPT_CHECK(options.max_edge > 0 && std::isfinite(options.max_edge),
                "initial mesh size must be positive and finite, got ", options.max_edge);
  COADAPT_CHECK(options.shape_bound > 0 && options.shape_bound <= 0.25,
                "mesh shape bound must lie in (0, 0.25], got ", options.shape_bound);
  domain.validate();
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
      for (std::size_t i = 0; i + 1 < chain.size(); ++i) {
        edge_marker[key(chain[i], chain[i + 1])] = s.marker;
        const int id = chain[i + 1]->info().id;
        if (chain[i + 1]->info().input < 0 && id >= 0) steiner_marker[id] = s.marker;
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
    if (v->info().input >= 0) {
      mesh.vertex_kinds[id] = VertexKind::Corner;
    } else if (steiner_marker[id] != 0) {
      mesh.vertex_kinds[id] = VertexKind::Boundary;
      mesh.vertex_markers[id] = steiner_marker[id];
    }
  }
  for (int e = 0; e < mesh.n_edges(); ++e)
    for (const int v : mesh.edges[e])
      if (mesh.vertex_kinds[v] == VertexKind::Corner && mesh.vertex_markers[v] == 0)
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

  reorder_for_locality(mesh);
  const auto c = mesh.check();
  COADAPT_VERIFY(c.ok, "triangulate produced an invalid mesh: ", c.message);
  return mesh;
}

}  // namespace coadapt
