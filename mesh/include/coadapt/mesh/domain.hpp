#pragma once
/// \file domain.hpp
/// `Domain`: a planar straight-line graph (PSLG) with holes and regions.

#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

/// A straight segment between two PSLG vertices, with a boundary marker.
struct Segment {
  int a = 0, b = 0;  ///< vertex indices (0-based)
  int marker = 1;    ///< boundary marker (> 0 for boundaries; interfaces too)
};

/// A region seed: the connected part of the domain containing `seed` gets
/// `attribute` as its triangle region.
struct RegionSeed {
  Point2 seed{};
  int attribute = 0;
  double max_area = -1;  ///< area bound of the region, <= 0: none
};

/// A boundary curve known exactly: the segments of `marker` are chords of
/// the circle of `centre` and `radius`, and points placed on them are
/// projected onto it.
struct BoundaryCircle {
  Point2 centre{};
  double radius = 1;
  int marker = 1;
};

/// A planar straight-line graph describing a meshing domain.
///
/// The boundary is the union of `segments`; segments with the domain on both
/// sides are interfaces (they stay edges of the mesh, e.g. coefficient jumps).
/// `holes` are points inside holes (the connected part containing one is not
/// meshed).
struct Domain {
  std::vector<Point2> vertices;
  std::vector<Segment> segments;
  std::vector<Point2> holes;
  std::vector<RegionSeed> regions;
  /// Segments of these markers lie on circles (the built-in disc and annulus).
  std::vector<BoundaryCircle> circles;
  /// The number of the first vertex, segment, hole and region in messages:
  /// the source file's own numbering (a .poly file numbers from 0 or 1).
  int first_number = 0;

  /// Checks the graph: index ranges, finite coordinates, duplicate points,
  /// zero-length or duplicate segments, segments that cross or overlap (exact
  /// predicates), dangling segments (a vertex on one segment), unclosed
  /// boundaries (odd segment degree), and holes or region seeds outside the
  /// domain. Throws `coadapt::InputError` naming the fault; `what` names the
  /// domain (a file name) in the message, which numbers from `first_number`.
  /// Also refused: a vertex on no segment lying on a segment's interior.
  void validate(const std::string& what = "domain") const;

  /// Axis-aligned rectangle [x0,x1]×[y0,y1]. Markers: 1 bottom, 2 right, 3 top, 4 left.
  static Domain rectangle(double x0, double x1, double y0, double y1);
  /// (−1,1)² minus [0,1]×[−1,0]. Markers 1..6 counter-clockwise from the
  /// re-entrant corner at the origin: 1 on y=0 (0<x<1), 2 on x=1, 3 on y=1,
  /// 4 on x=−1, 5 on y=−1, 6 on x=0 (−1<y<0).
  static Domain lshape();
  /// The disc of `centre` and `radius`, as a 16-gon inscribed in its circle
  /// (marker 1, a `BoundaryCircle`); meshing subdivides it on the circle.
  static Domain disc(const Point2& centre, double radius);
  /// The annulus r_inner < |x − centre| < r_outer: outer circle marker 1,
  /// inner circle marker 2 (both `BoundaryCircle`s).
  static Domain annulus(const Point2& centre, double r_inner, double r_outer);
  /// Rectangle (markers 1..4 as `rectangle`) minus the rectangular hole
  /// [hx0,hx1]×[hy0,hy1] (marker 5).
  static Domain rectangle_with_hole(double x0, double x1, double y0, double y1, double hx0,
                                    double hx1, double hy0, double hy1);
};

/// Reads a Triangle `.poly` file (vertices from the `.node` file beside it when
/// the vertex count is 0): vertices, segments with markers, holes, regional
/// attributes. 0- or 1-based numbering. Throws `InputError` naming the file and line.
Domain read_poly(const std::string& path);

/// Parses a domain specification of the problem file: `square(x0,x1,y0,y1)`,
/// `lshape`, `square_with_hole(x0,x1,y0,y1,hx0,hx1,hy0,hy1)`, `disc(cx,cy,r)`,
/// `annulus(cx,cy,r_inner,r_outer)` or a `.poly` file (relative paths are
/// taken from `base_dir`). The result is validated.
Domain parse_domain(const std::string& spec, const std::string& base_dir = ".");

namespace detail {
/// The numbers of a domain specification's argument list `inner` (the text
/// between its parentheses), exactly `expected` of them. \throws InputError
/// naming `spec` and the token that is not a number, or the count.
std::vector<double> domain_arguments(const std::string& spec, const std::string& inner,
                                     std::size_t expected);
}  // namespace detail

/// The exact circles of a domain specification (`disc`, `annulus`; none for
/// the others), without reading any file: what the finite elements need to
/// map curved boundary faces.
std::vector<BoundaryCircle> boundary_circles(const std::string& spec);

/// Options of the initial quality mesh.
struct TriangulateOptions {
  double max_edge = 0.1;       ///< upper bound of the edge length (> 0)
  double shape_bound = 0.125;  ///< CGAL's B = sin²(min angle)/... bound: 0.125 ⇔ 20.7°
  /// An input vertex where the boundary turns by more (degrees), or where
  /// markers meet, is a `Corner`; the others are points of a smooth curve.
  double ridge_angle = kRidgeAngle;
};

/// Structured mesh of [x0,x1]×[y0,y1]: nx × ny squares, each cut into two
/// triangles along alternating diagonals. Markers as `Domain::rectangle`.
Mesh structured_rectangle(int nx, int ny, double x0 = 0, double x1 = 1, double y0 = 0,
                          double y1 = 1);

/// Quality mesh of a domain: CGAL constrained Delaunay triangulation and
/// Delaunay refinement (`refine_Delaunay_mesh_2`). Input vertices become
/// `Corner`s where markers meet or the boundary turns by more than the
/// ridge angle, `Boundary` vertices elsewhere; vertices added on a segment
/// are `Boundary` vertices of its marker, placed on the boundary curve: the
/// circle of a `BoundaryCircle`, else the arcs through the smooth input
/// vertices (`boundary_arc_point`), else the straight segment. Curved
/// segments are subdivided on their curve to `max_edge` before CGAL sees
/// them. Interface segments stay marked edges; regions come from the seeds.
/// The result satisfies `check().ok`.
Mesh triangulate(const Domain& domain, const TriangulateOptions& options = {});

}  // namespace coadapt
