// Mesh drawings. Small meshes are SVG polygons; large ones a raster (libpng)
// inside the SVG: a polygon costs ≈ 90 bytes, so 10^5 triangles already
// made a 9.7 MB file that browsers render slowly, while a 1600² palette PNG
// stays near a megabyte at any mesh size.
#include "coadapt/mesh/mesh_svg.hpp"

#include <png.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <sstream>

#include "coadapt/common/error.hpp"

namespace coadapt {

namespace {

std::string f(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Palette: 0 white, 1 dark edge grey, 2 the fill without values, 3.. 123 the
// hues 0..120 (red to green) of hsl(h, 70 %, 60 %), as in the vector drawing.
constexpr int kWhite = 0, kEdge = 1, kPlain = 2, kHue0 = 3, kHues = 121;

std::array<unsigned char, 3> hsl_rgb(double h, double s, double l) {
  const double c = (1 - std::abs(2 * l - 1)) * s, hp = h / 60,
               x = c * (1 - std::abs(std::fmod(hp, 2) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1)
    r = c, g = x;
  else if (hp < 2)
    r = x, g = c;
  else
    r = 0, g = c, b = x;
  const double m = l - c / 2;
  auto byte = [](double v) {
    return static_cast<unsigned char>(std::lround(255 * std::clamp(v, 0.0, 1.0)));
  };
  return {byte(r + m), byte(g + m), byte(b + m)};
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (i + 1 < in.size() ? static_cast<unsigned char>(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? static_cast<unsigned char>(in[i + 2]) : 0);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[v & 63] : '=';
  }
  return out;
}

std::string encode_png(const std::vector<unsigned char>& pixels, int w, int h) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  COADAPT_VERIFY(png && info, "libpng: cannot create a writer");
  std::string out;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    COADAPT_VERIFY(false, "libpng failed to encode the mesh picture");
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
        static_cast<std::string*>(png_get_io_ptr(p))
            ->append(reinterpret_cast<const char*>(data), n);
      },
      nullptr);
  png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  std::vector<png_color> palette(kHue0 + kHues);
  palette[kWhite] = {255, 255, 255};
  palette[kEdge] = {34, 34, 34};
  palette[kPlain] = {0xee, 0xee, 0xff};
  for (int i = 0; i < kHues; ++i) {
    const auto c = hsl_rgb(i, 0.7, 0.6);
    palette[kHue0 + i] = {c[0], c[1], c[2]};
  }
  png_set_PLTE(png, info, palette.data(), static_cast<int>(palette.size()));
  png_write_info(png, info);
  for (int y = 0; y < h; ++y)
    png_write_row(png, const_cast<png_bytep>(&pixels[static_cast<std::size_t>(y) * w]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

/// Triangles filled by colour index, their edges drawn where a triangle is
/// large enough on screen for an edge to leave its interior visible.
std::vector<unsigned char> rasterise(
    const Mesh& mesh, const std::vector<double>& values, int w, int h,
    const std::function<std::array<double, 2>(const Point2&)>& to_px) {
  std::vector<unsigned char> px(static_cast<std::size_t>(w) * h, kWhite);
  const bool coloured = static_cast<int>(values.size()) == mesh.n_triangles();
  double area = 0;
  for (int t = 0; t < mesh.n_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    const auto a = to_px(mesh.points[tri[0]]), b = to_px(mesh.points[tri[1]]),
               c = to_px(mesh.points[tri[2]]);
    const double det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    area += std::abs(det) / 2;
    const unsigned char colour =
        coloured
            ? static_cast<unsigned char>(kHue0 + std::lround(120 * std::clamp(values[t], 0.0, 1.0)))
            : kPlain;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a[0], b[0], c[0]}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({a[0], b[0], c[0]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a[1], b[1], c[1]}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({a[1], b[1], c[1]}))));
    if (det == 0) continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px_x = x + 0.5, px_y = y + 0.5;
        const double l0 = ((b[0] - px_x) * (c[1] - px_y) - (b[1] - px_y) * (c[0] - px_x)) / det;
        const double l1 = ((c[0] - px_x) * (a[1] - px_y) - (c[1] - px_y) * (a[0] - px_x)) / det;
        if (l0 >= 0 && l1 >= 0 && l0 + l1 <= 1) px[static_cast<std::size_t>(y) * w + x] = colour;
      }
  }
  // Edges only where a triangle covers ≥ 8 pixels on average (below that
  // they would paint the whole picture grey).
  if (mesh.n_triangles() > 0 && area / mesh.n_triangles() >= 8) {
    for (const auto& tri : mesh.triangles)
      for (int i = 0; i < 3; ++i) {
        const auto p = to_px(mesh.points[tri[i]]), q = to_px(mesh.points[tri[(i + 1) % 3]]);
        const int n =
            static_cast<int>(std::ceil(std::max(std::abs(q[0] - p[0]), std::abs(q[1] - p[1])))) + 1;
        for (int s = 0; s <= n; ++s) {
          const int x = static_cast<int>(p[0] + (q[0] - p[0]) * s / n),
                    y = static_cast<int>(p[1] + (q[1] - p[1]) * s / n);
          if (x >= 0 && x < w && y >= 0 && y < h) px[static_cast<std::size_t>(y) * w + x] = kEdge;
        }
      }
  }
  return px;
}

}  // namespace

std::string mesh_svg(const Mesh& mesh, const std::vector<double>& values,
                     int max_vector_triangles) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& p : mesh.points) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  const bool vector = mesh.n_triangles() <= max_vector_triangles;
  // Vector drawings are 800 units across; rasters keep 1600 pixels across
  // in the same 800-unit frame (two pixels a unit).
  const double size = 800, scale = size / std::max(x1 - x0, y1 - y0);
  const double w = (x1 - x0) * scale + 20, h = (y1 - y0) * scale + 20;
  auto X = [&](double x) { return 10 + (x - x0) * scale; };
  auto Y = [&](double y) { return 10 + (y1 - y) * scale; };
  std::ostringstream o;
  o << "<svg xmlns='http://www.w3.org/2000/svg' xmlns:xlink='http://www.w3.org/1999/xlink' width='"
    << f(w) << "' height='" << f(h) << "'>\n<rect width='100%' height='100%' fill='white'/>\n";
  if (vector) {
    const double stroke = std::min(0.6, 400.0 / std::sqrt(std::max(1, mesh.n_triangles())));
    o << "<g stroke='#222' stroke-width='" << f(stroke) << "'>\n";
    for (int t = 0; t < mesh.n_triangles(); ++t) {
      const auto& tri = mesh.triangles[t];
      std::string fill = "#eef";
      if (static_cast<int>(values.size()) == mesh.n_triangles()) {
        const double v = std::clamp(values[t], 0.0, 1.0);
        char buf[32];
        std::snprintf(buf, sizeof buf, "hsl(%d,70%%,60%%)", static_cast<int>(120 * v));
        fill = buf;
      }
      o << "<polygon fill='" << fill << "' points='";
      for (const int v : tri) o << f(X(mesh.points[v][0])) << ',' << f(Y(mesh.points[v][1])) << ' ';
      o << "'/>\n";
    }
    o << "</g>\n";
  } else {
    const int pw = static_cast<int>(std::ceil(2 * w)), ph = static_cast<int>(std::ceil(2 * h));
    const auto pixels = rasterise(mesh, values, pw, ph, [&](const Point2& p) {
      return std::array<double, 2>{2 * X(p[0]), 2 * Y(p[1])};
    });
    o << "<image x='0' y='0' width='" << f(pw / 2.0) << "' height='" << f(ph / 2.0)
      << "' xlink:href='data:image/png;base64," << base64(encode_png(pixels, pw, ph)) << "'/>\n";
    o << "<text x='20' y='30' font-size='14'>" << mesh.n_triangles()
      << " triangles (rasterised)</text>\n";
  }
  o << "<g stroke='black' stroke-width='1.5'>\n";
  for (const auto& e : mesh.edges)
    o << "<line x1='" << f(X(mesh.points[e[0]][0])) << "' y1='" << f(Y(mesh.points[e[0]][1]))
      << "' x2='" << f(X(mesh.points[e[1]][0])) << "' y2='" << f(Y(mesh.points[e[1]][1]))
      << "'/>\n";
  o << "</g>\n</svg>\n";
  return o.str();
}

Mesh volume_cut(const VolumeMesh& m, int axis, double at, const std::vector<double>& cell_values,
                std::vector<double>* cut_values) {
  COADAPT_CHECK(axis >= 0 && axis < 3, "volume_cut: axis ", axis, " (0, 1 or 2)");
  const int u = (axis + 1) % 3, w = (axis + 2) % 3;
  const int iu = std::min(u, w), iw = std::max(u, w);
  Mesh out;
  std::map<std::pair<int, int>, int> point_of;
  const auto above = [&](int v) { return m.points[v][axis] >= at; };
  const auto cut_point = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = point_of.find(key);
    if (it != point_of.end()) return it->second;
    const Point3& p = m.points[key.first];
    const Point3& q = m.points[key.second];
    const double t = (at - p[axis]) / (q[axis] - p[axis]);
    out.points.push_back({p[iu] + t * (q[iu] - p[iu]), p[iw] + t * (q[iw] - p[iw])});
    return point_of[key] = out.n_vertices() - 1;
  };
  if (cut_values) cut_values->clear();
  for (int t = 0; t < m.n_tetrahedra(); ++t) {
    std::vector<int> up, down;
    for (const int v : m.tetrahedra[t]) (above(v) ? up : down).push_back(v);
    if (up.empty() || down.empty()) continue;
    std::vector<int> poly;
    if (up.size() == 1 || down.size() == 1) {
      const auto& lone = up.size() == 1 ? up : down;
      const auto& rest = up.size() == 1 ? down : up;
      for (const int v : rest) poly.push_back(cut_point(lone[0], v));
    } else {  // 2 + 2: a quadrilateral, in cyclic order
      poly = {cut_point(up[0], down[0]), cut_point(up[0], down[1]), cut_point(up[1], down[1]),
              cut_point(up[1], down[0])};
    }
    const double value =
        static_cast<int>(cell_values.size()) == m.n_tetrahedra() ? cell_values[t] : 0.0;
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      std::array<int, 3> tri{poly[0], poly[k], poly[k + 1]};
      // Counter-clockwise in the plane's coordinates, as a planar mesh's.
      if (signed_area(out.points[tri[0]], out.points[tri[1]], out.points[tri[2]]) < 0)
        std::swap(tri[1], tri[2]);
      out.triangles.push_back(tri);
      if (cut_values) cut_values->push_back(value);
    }
  }
  for (int f = 0; f < m.n_triangles(); ++f) {
    std::vector<int> up, down;
    for (const int v : m.triangles[f]) (above(v) ? up : down).push_back(v);
    if (up.empty() || down.empty()) continue;
    const auto& lone = up.size() == 1 ? up : down;
    const auto& rest = up.size() == 1 ? down : up;
    out.edges.push_back({cut_point(lone[0], rest[0]), cut_point(lone[0], rest[1])});
    out.edge_markers.push_back(m.triangle_markers[f]);
  }
  out.vertex_kinds.assign(out.points.size(), VertexKind::Interior);
  return out;
}

std::string volume_cut_svg(const VolumeMesh& mesh, const std::vector<double>& cell_values) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& p : mesh.points) {
    lo = std::min(lo, p[2]);
    hi = std::max(hi, p[2]);
  }
  const double at = 0.5 * (lo + hi) + 1e-6 * (hi - lo);
  std::vector<double> values;
  const Mesh cut = volume_cut(mesh, 2, at, cell_values, &values);
  return mesh_svg(cut, cell_values.empty() ? std::vector<double>{} : values);
}

}  // namespace coadapt
