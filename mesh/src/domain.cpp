#include "coadapt/mesh/domain.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>

#include "coadapt/common/error.hpp"
#include "token_reader.hpp"

namespace coadapt {

namespace {

std::string pt(const Point2& p) { return detail::concat("(", p[0], ", ", p[1], ")"); }

/// True when c lies on the closed segment [a, b], given that a, b, c are collinear.
bool on_collinear_segment(const Point2& a, const Point2& b, const Point2& c) {
  return std::min(a[0], b[0]) <= c[0] && c[0] <= std::max(a[0], b[0]) &&
         std::min(a[1], b[1]) <= c[1] && c[1] <= std::max(a[1], b[1]);
}

}  // namespace

void Domain::validate(const std::string& what) const {
  const int base = first_number;
  const int nv = static_cast<int>(vertices.size());
  const int ns = static_cast<int>(segments.size());
  COADAPT_CHECK(nv >= 3, what, ": a domain needs at least 3 vertices, it has ", nv);
  COADAPT_CHECK(ns >= 3, what, ": a domain needs at least 3 segments, it has ", ns);
  for (int v = 0; v < nv; ++v)
    COADAPT_CHECK(std::isfinite(vertices[v][0]) && std::isfinite(vertices[v][1]), what, ": vertex ",
                  v + base, " has a non-finite coordinate");
  for (int s = 0; s < ns; ++s) {
    const auto& sg = segments[s];
    COADAPT_CHECK(sg.a >= 0 && sg.a < nv && sg.b >= 0 && sg.b < nv, what, ": segment ", s + base,
                  " references vertex ", ((sg.a >= 0 && sg.a < nv) ? sg.b : sg.a) + base,
                  " outside [", base, ", ", nv + base, ")");
    COADAPT_CHECK(sg.a != sg.b, what, ": segment ", s + base, " has zero length (both ends vertex ",
                  sg.a + base, ")");
  }
  // Duplicate points.
  {
    std::vector<int> order(nv);
    for (int i = 0; i < nv; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int i, int j) {
      return vertices[i] < vertices[j] || (vertices[i] == vertices[j] && i < j);
    });
    for (int i = 1; i < nv; ++i)
      COADAPT_CHECK(vertices[order[i]] != vertices[order[i - 1]], what, ": vertices ",
                    order[i - 1] + base, " and ", order[i] + base, " coincide at ",
                    pt(vertices[order[i]]));
  }
  // Duplicate segments.
  {
    std::vector<std::pair<std::pair<int, int>, int>> keys(ns);
    for (int s = 0; s < ns; ++s)
      keys[s] = {{std::min(segments[s].a, segments[s].b), std::max(segments[s].a, segments[s].b)},
                 s};
    std::sort(keys.begin(), keys.end());
    for (int i = 1; i < ns; ++i)
      COADAPT_CHECK(keys[i].first != keys[i - 1].first, what, ": segments ",
                    keys[i - 1].second + base, " and ", keys[i].second + base,
                    " are duplicates (vertices ", keys[i].first.first + base, ", ",
                    keys[i].first.second + base, ")");
  }
  // Dangling segments / unclosed boundary.
  {
    std::vector<int> degree(nv, 0), last(nv, -1);
    for (int s = 0; s < ns; ++s) {
      ++degree[segments[s].a];
      ++degree[segments[s].b];
      last[segments[s].a] = last[segments[s].b] = s;
    }
    for (int v = 0; v < nv; ++v)
      COADAPT_CHECK(degree[v] != 1, what, ": segment ", last[v] + base, " ends at vertex ",
                    v + base, " ", pt(vertices[v]),
                    " where no other segment continues it (dangling segment: the boundary "
                    "is not closed)");
  }
  // Crossing or overlapping segments: x-sorted sweep, exact predicates.
  {
    std::vector<int> order(ns);
    for (int s = 0; s < ns; ++s) order[s] = s;
    auto xmin = [&](int s) {
      return std::min(vertices[segments[s].a][0], vertices[segments[s].b][0]);
    };
    auto xmax = [&](int s) {
      return std::max(vertices[segments[s].a][0], vertices[segments[s].b][0]);
    };
    std::sort(order.begin(), order.end(),
              [&](int i, int j) { return xmin(i) < xmin(j) || (xmin(i) == xmin(j) && i < j); });
    for (int ii = 0; ii < ns; ++ii) {
      const int s = order[ii];
      const Point2& p = vertices[segments[s].a];
      const Point2& q = vertices[segments[s].b];
      const double ymin = std::min(p[1], q[1]), ymax = std::max(p[1], q[1]);
      for (int jj = ii + 1; jj < ns && xmin(order[jj]) <= xmax(s); ++jj) {
        const int t = order[jj];
        const Point2& r = vertices[segments[t].a];
        const Point2& u = vertices[segments[t].b];
        if (std::max(r[1], u[1]) < ymin || std::min(r[1], u[1]) > ymax) continue;
        const auto fail = [&](const char* how) {
          throw InputError(detail::concat(what, ": segments ", std::min(s, t) + base, " and ",
                                          std::max(s, t) + base, " ", how, " (", pt(p), "-", pt(q),
                                          " and ", pt(r), "-", pt(u), ")"));
        };
        const int sa = segments[s].a, sb = segments[s].b, ta = segments[t].a, tb = segments[t].b;
        const bool shared = sa == ta || sa == tb || sb == ta || sb == tb;
        if (shared) {
          // Overlap: collinear with the far ends on the same side of the shared vertex.
          const int c = (sa == ta || sa == tb) ? sa : sb;
          const int s_other = c == sa ? sb : sa;
          const int t_other = c == ta ? tb : ta;
          const Point2& pc = vertices[c];
          const Point2& ps = vertices[s_other];
          const Point2& pu = vertices[t_other];
          if (orient2d(pc, ps, pu) == 0 &&
              (ps[0] - pc[0]) * (pu[0] - pc[0]) + (ps[1] - pc[1]) * (pu[1] - pc[1]) > 0)
            fail("overlap");
          continue;
        }
        const int o1 = orient2d(p, q, r), o2 = orient2d(p, q, u);
        const int o3 = orient2d(r, u, p), o4 = orient2d(r, u, q);
        if (o1 * o2 < 0 && o3 * o4 < 0) fail("cross");
        if ((o1 == 0 && on_collinear_segment(p, q, r)) ||
            (o2 == 0 && on_collinear_segment(p, q, u)) ||
            (o3 == 0 && on_collinear_segment(r, u, p)) ||
            (o4 == 0 && on_collinear_segment(r, u, q)))
          fail("touch or overlap away from a shared vertex (split the segment at the contact)");
      }
    }
  }
  // Free vertices (on no segment) lying on a segment: the triangulation would
  // split the segment there, and the segment would not be one boundary edge
  // chain any more. Refused like a touching segment.
  {
    std::vector<char> used(nv, 0);
    for (const auto& sg : segments) used[sg.a] = used[sg.b] = 1;
    std::vector<int> free_vertices;
    for (int v = 0; v < nv; ++v)
      if (!used[v]) free_vertices.push_back(v);
    std::sort(free_vertices.begin(), free_vertices.end(), [&](int i, int j) {
      return vertices[i][0] < vertices[j][0] || (vertices[i][0] == vertices[j][0] && i < j);
    });
    for (int s = 0; s < ns; ++s) {
      const Point2& p = vertices[segments[s].a];
      const Point2& q = vertices[segments[s].b];
      const double x0 = std::min(p[0], q[0]), x1 = std::max(p[0], q[0]);
      auto it = std::lower_bound(free_vertices.begin(), free_vertices.end(), x0,
                                 [&](int v, double x) { return vertices[v][0] < x; });
      for (; it != free_vertices.end() && vertices[*it][0] <= x1; ++it) {
        const Point2& r = vertices[*it];
        COADAPT_CHECK(!(orient2d(p, q, r) == 0 && on_collinear_segment(p, q, r)), what, ": vertex ",
                      *it + base, " ", pt(r), " lies on segment ", s + base, " (", pt(p), "-",
                      pt(q), ") but is not one of its ends (split the segment at the vertex)");
      }
    }
  }
  for (std::size_t h = 0; h < holes.size(); ++h)
    COADAPT_CHECK(std::isfinite(holes[h][0]) && std::isfinite(holes[h][1]), what, ": hole ",
                  h + base, " has a non-finite coordinate");
}

Domain Domain::rectangle(double x0, double x1, double y0, double y1) {
  COADAPT_CHECK(x0 < x1 && y0 < y1, "square(", x0, ",", x1, ",", y0, ",", y1,
                "): need x0 < x1 and y0 < y1");
  Domain d;
  d.vertices = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  d.segments = {{0, 1, 1}, {1, 2, 2}, {2, 3, 3}, {3, 0, 4}};
  return d;
}

Domain Domain::lshape() {
  Domain d;
  d.vertices = {{0, 0}, {1, 0}, {1, 1}, {-1, 1}, {-1, -1}, {0, -1}};
  for (int i = 0; i < 6; ++i) d.segments.push_back({i, (i + 1) % 6, i + 1});
  return d;
}

Domain Domain::rectangle_with_hole(double x0, double x1, double y0, double y1, double hx0,
                                   double hx1, double hy0, double hy1) {
  Domain d = rectangle(x0, x1, y0, y1);
  COADAPT_CHECK(x0 < hx0 && hx0 < hx1 && hx1 < x1 && y0 < hy0 && hy0 < hy1 && hy1 < y1,
                "square_with_hole: the hole [", hx0, ",", hx1, "]x[", hy0, ",", hy1,
                "] must lie strictly inside [", x0, ",", x1, "]x[", y0, ",", y1, "]");
  d.vertices.insert(d.vertices.end(), {{hx0, hy0}, {hx1, hy0}, {hx1, hy1}, {hx0, hy1}});
  for (int i = 0; i < 4; ++i) d.segments.push_back({4 + i, 4 + (i + 1) % 4, 5});
  d.holes.push_back({0.5 * (hx0 + hx1), 0.5 * (hy0 + hy1)});
  return d;
}

Domain Domain::disc(const Point2& centre, double radius) {
  COADAPT_CHECK(
      radius > 0 && std::isfinite(radius) && std::isfinite(centre[0]) && std::isfinite(centre[1]),
      "disc: the radius must be positive and finite, got ", radius);
  Domain d;
  constexpr int n = 16;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    d.vertices.push_back({centre[0] + radius * std::cos(t), centre[1] + radius * std::sin(t)});
    d.segments.push_back({i, (i + 1) % n, 1});
  }
  d.circles.push_back({centre, radius, 1});
  return d;
}

Domain Domain::annulus(const Point2& centre, double r_inner, double r_outer) {
  COADAPT_CHECK(r_inner > 0 && r_inner < r_outer && std::isfinite(r_outer),
                "annulus: need 0 < r_inner < r_outer, got ", r_inner, " and ", r_outer);
  Domain d = disc(centre, r_outer);
  const Domain inner = disc(centre, r_inner);
  const int n = static_cast<int>(d.vertices.size());
  d.vertices.insert(d.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (const auto& sgm : inner.segments) d.segments.push_back({n + sgm.a, n + sgm.b, 2});
  d.circles.push_back({centre, r_inner, 2});
  d.holes.push_back(centre);
  return d;
}

Mesh structured_rectangle(int nx, int ny, double x0, double x1, double y0, double y1) {
  COADAPT_CHECK(nx >= 1 && ny >= 1 && static_cast<double>(nx) * ny <= 1e8,
                "structured mesh: need 1 <= nx, ny and nx*ny <= 1e8, got ", nx, " x ", ny);
  COADAPT_CHECK(x0 < x1 && y0 < y1, "structured mesh: empty box");
  Mesh m;
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      m.points.push_back(
          {i == nx ? x1 : x0 + (x1 - x0) * i / nx, j == ny ? y1 : y0 + (y1 - y0) * j / ny});
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        m.triangles.push_back({a, b, c});
        m.triangles.push_back({a, c, d});
      } else {
        m.triangles.push_back({a, b, d});
        m.triangles.push_back({b, c, d});
      }
    }
  for (int i = 0; i < nx; ++i) {
    m.edges.push_back({id(i, 0), id(i + 1, 0)});
    m.edge_markers.push_back(1);
    m.edges.push_back({id(i + 1, ny), id(i, ny)});
    m.edge_markers.push_back(3);
  }
  for (int j = 0; j < ny; ++j) {
    m.edges.push_back({id(nx, j), id(nx, j + 1)});
    m.edge_markers.push_back(2);
    m.edges.push_back({id(0, j + 1), id(0, j)});
    m.edge_markers.push_back(4);
  }
  m.classify_vertices();
  m.ensure_regions();
  return m;
}

namespace {

/// Checks that `n` entries of `tokens_each` tokens fit in what is left of
/// the file (a corrupt count fails here instead of allocating; fuzzing:
/// 99999998 vertices announced, 8 given); `line` is the count's line.
void check_announced(const detail::TokenReader& in, long long n, long long tokens_each, int line,
                     const char* what) {
  COADAPT_CHECK(
      static_cast<std::size_t>(n) * static_cast<std::size_t>(tokens_each) <= in.remaining(),
      in.path(), ":", line, ": ", n, " ", what, " announced, but the file ends before them");
}

/// Reads the vertex block of a .node or .poly file.
void read_vertex_block(detail::TokenReader& in, long long n, int count_line, Domain& d, int& base) {
  const long long dim = in.next_int_in("dimension", 2, 2);
  (void)dim;
  const long long n_attr = in.next_int_in("attribute count", 0, 1000);
  const long long n_mark = in.next_int_in("boundary marker flag", 0, 1);
  check_announced(in, n, 3 + n_attr + n_mark, count_line, "vertices");
  d.vertices.resize(static_cast<std::size_t>(n));
  for (long long i = 0; i < n; ++i) {
    const long long id = in.next_int("vertex number");
    if (i == 0) {
      COADAPT_CHECK(id == 0 || id == 1, in.where(),
                    "the first vertex must be numbered 0 or 1, found ", id);
      base = static_cast<int>(id);
    }
    COADAPT_CHECK(id == i + base, in.where(), "vertex number ", id, " out of sequence (expected ",
                  i + base, ")");
    d.vertices[i][0] = in.next_double("x");
    d.vertices[i][1] = in.next_double("y");
    for (long long a = 0; a < n_attr; ++a) in.next_double("vertex attribute");
    if (n_mark) in.next_int("vertex marker");
  }
}

}  // namespace

Domain read_poly(const std::string& path) {
  detail::TokenReader in(path);
  Domain d;
  int base = 0;
  const int nv_line = in.line();
  const long long nv = in.next_int_in("vertex count", 0, 100000000);
  if (nv == 0) {
    // Vertices live in the .node file of the same name.
    in.next_int_in("dimension", 2, 2);
    in.next_int("attribute count");
    in.next_int("boundary marker flag");
    const auto node = std::filesystem::path(path).replace_extension(".node").string();
    detail::TokenReader nin(node);
    const int n_line = nin.line();
    const long long n = nin.next_int_in("vertex count", 3, 100000000);
    read_vertex_block(nin, n, n_line, d, base);
  } else {
    read_vertex_block(in, nv, nv_line, d, base);
  }
  const int n_vertices = static_cast<int>(d.vertices.size());
  const int ns_line = in.line();
  const long long ns = in.next_int_in("segment count", 0, 100000000);
  const long long seg_marks = in.next_int_in("segment marker flag", 0, 1);
  check_announced(in, ns, 3 + seg_marks, ns_line, "segments");
  d.segments.resize(static_cast<std::size_t>(ns));
  for (long long s = 0; s < ns; ++s) {
    const long long id = in.next_int("segment number");
    COADAPT_CHECK(id == s + base, in.where(), "segment number ", id, " out of sequence (expected ",
                  s + base, ")");
    const long long a = in.next_int_in("segment endpoint", base, n_vertices - 1 + base);
    const long long b = in.next_int_in("segment endpoint", base, n_vertices - 1 + base);
    d.segments[s].a = static_cast<int>(a - base);
    d.segments[s].b = static_cast<int>(b - base);
    d.segments[s].marker = seg_marks ? in.next_int32("segment marker") : 1;
    // Triangle's convention: marker 0 means "no marker"; coadapt needs one.
    if (d.segments[s].marker == 0) d.segments[s].marker = 1;
  }
  const int nh_line = in.line();
  const long long nh = in.next_int_in("hole count", 0, 100000000);
  check_announced(in, nh, 3, nh_line, "holes");
  for (long long h = 0; h < nh; ++h) {
    in.next_int("hole number");
    const double x = in.next_double("hole x");
    const double y = in.next_double("hole y");
    d.holes.push_back({x, y});
  }
  if (!in.done()) {
    const int nr_line = in.line();
    const long long nr = in.next_int_in("region count", 0, 100000000);
    check_announced(in, nr, 5, nr_line, "regions");
    for (long long r = 0; r < nr; ++r) {
      in.next_int("region number");
      RegionSeed seed;
      seed.seed[0] = in.next_double("region x");
      seed.seed[1] = in.next_double("region y");
      seed.attribute = in.next_integral_double("regional attribute");
      seed.max_area = in.next_double("region maximum area");
      d.regions.push_back(seed);
    }
  }
  COADAPT_CHECK(in.done(), in.where(), "unexpected trailing data '", in.peek(), "'");
  d.first_number = base;
  d.validate(path);
  return d;
}

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

namespace detail {

std::vector<double> domain_arguments(const std::string& spec, const std::string& inner,
                                     std::size_t expected) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= inner.size()) {
    const auto comma = inner.find(',', start);
    const std::string tok =
        trim(inner.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    COADAPT_CHECK(!tok.empty() && end && *end == '\0' && std::isfinite(v), "domain '", spec, "': '",
                  tok, "' is not a number");
    out.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  COADAPT_CHECK(out.size() == expected, "domain '", spec, "': expected ", expected,
                " numbers, found ", out.size());
  return out;
}

}  // namespace detail

using detail::domain_arguments;

Domain parse_domain(const std::string& spec_in, const std::string& base_dir) {
  const std::string spec = trim(spec_in);
  COADAPT_CHECK(!spec.empty(), "the domain is empty");
  const auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    return spec.size() >= s.size() && spec.compare(spec.size() - s.size(), s.size(), s) == 0;
  };
  if (ends_with(".poly")) {
    std::filesystem::path p(spec);
    if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
    return read_poly(p.string());
  }
  const auto open = spec.find('(');
  const std::string name = trim(spec.substr(0, open));
  std::string inner;
  if (open != std::string::npos) {
    COADAPT_CHECK(spec.back() == ')', "domain '", spec, "': missing ')'");
    inner = spec.substr(open + 1, spec.size() - open - 2);
  }
  Domain d;
  if (name == "square" || name == "rectangle") {
    const auto a = open == std::string::npos ? std::vector<double>{0, 1, 0, 1}
                                             : domain_arguments(spec, inner, 4);
    d = Domain::rectangle(a[0], a[1], a[2], a[3]);
  } else if (name == "lshape") {
    COADAPT_CHECK(open == std::string::npos, "domain '", spec, "': lshape takes no arguments");
    d = Domain::lshape();
  } else if (name == "square_with_hole") {
    const auto a = domain_arguments(spec, inner, 8);
    d = Domain::rectangle_with_hole(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
  } else if (name == "disc") {
    const auto a = domain_arguments(spec, inner, 3);
    d = Domain::disc({a[0], a[1]}, a[2]);
  } else if (name == "annulus") {
    const auto a = domain_arguments(spec, inner, 4);
    d = Domain::annulus({a[0], a[1]}, a[2], a[3]);
  } else {
    throw InputError(
        detail::concat("unknown domain '", spec,
                       "' (expected square(x0,x1,y0,y1), lshape, square_with_hole(...), "
                       "disc(cx,cy,r), annulus(cx,cy,r1,r2), FILE.poly or FILE.mesh)"));
  }
  d.validate(spec);
  return d;
}

std::vector<BoundaryCircle> boundary_circles(const std::string& spec_in) {
  const std::string spec = trim(spec_in);
  const auto name = trim(spec.substr(0, spec.find('(')));
  if (name != "disc" && name != "annulus") return {};
  return parse_domain(spec).circles;
}

}  // namespace coadapt
