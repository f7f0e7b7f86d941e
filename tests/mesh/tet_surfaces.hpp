#pragma once
// Closed test surfaces for the tetrahedral mesher and its benchmark: a box
// on a regular grid (many co-spherical points), an icosphere, a torus, a
// slab, Schönhardt's twisted prism and Chazelle's notched polyhedron.
#include <cmath>
#include <map>
#include <utility>

#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_domain.hpp"

namespace coadapt::test {

/// Appends `other` (its vertices renumbered after those of `s`).
inline void append(Surface& s, const Surface& other) {
  const int off = static_cast<int>(s.points.size());
  s.points.insert(s.points.end(), other.points.begin(), other.points.end());
  for (std::size_t t = 0; t < other.triangles.size(); ++t) {
    const auto& T = other.triangles[t];
    s.triangles.push_back({T[0] + off, T[1] + off, T[2] + off});
    s.refs.push_back(other.refs[t]);
  }
}

/// The box [x0,x1]×[y0,y1]×[z0,z1], each face an n×n grid split into
/// triangles; outward orientation; references 1–6 by face.
inline Surface box_surface(Point3 lo, Point3 hi, int n) {
  Surface s;
  std::map<std::array<long, 3>, int> index;
  auto vertex = [&](long i, long j, long k) {
    const auto [it, fresh] = index.emplace(std::array<long, 3>{i, j, k}, (int)s.points.size());
    if (fresh)
      s.points.push_back({lo[0] + (hi[0] - lo[0]) * i / n, lo[1] + (hi[1] - lo[1]) * j / n,
                          lo[2] + (hi[2] - lo[2]) * k / n});
    return it->second;
  };
  // Face (axis, side): grid in the two other axes.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          auto at = [&](int da, int db) {
            std::array<long, 3> ijk{};
            ijk[axis] = side * n;
            ijk[u] = a + da;
            ijk[w] = b + db;
            return vertex(ijk[0], ijk[1], ijk[2]);
          };
          const int p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          if (side == 1) {
            s.triangles.push_back({p00, p10, p11});
            s.triangles.push_back({p00, p11, p01});
          } else {
            s.triangles.push_back({p00, p11, p10});
            s.triangles.push_back({p00, p01, p11});
          }
          s.refs.push_back(1 + 2 * axis + side);
          s.refs.push_back(1 + 2 * axis + side);
        }
    }
  return s;
}

/// An icosphere: the icosahedron subdivided `level` times, on the sphere.
inline Surface sphere_surface(Point3 c, double r, int level, int ref = 1) {
  return icosphere(c, r, level, ref);
}

/// A CAD coin of radius 1 and height `height` about the z axis: each face a
/// fan of n needles from its centre, the side n strips (as CAD exports write
/// round faces).
inline Surface needle_coin(int n, double height) {
  Surface s;
  s.points = {{0, 0, 0}, {0, 0, height}};
  for (const double z : {0.0, height})
    for (int i = 0; i < n; ++i)
      s.points.push_back({std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), z});
  for (int i = 0; i < n; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % n, c = a + n, d = b + n;
    for (const std::array<int, 3>& t :
         {std::array<int, 3>{0, b, a}, {1, c, d}, {a, b, d}, {a, d, c}})
      s.triangles.push_back(t);
  }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

/// A CAD cone: n needles from the tip (0, 0, 1) (vertex 0) to the unit base
/// circle, the base a fan of n from its centre (vertex 1).
inline Surface needle_cone(int n) {
  Surface s;
  s.points = {{0, 0, 1}, {0, 0, 0}};
  for (int i = 0; i < n; ++i)
    s.points.push_back({std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0});
  for (int i = 0; i < n; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % n;
    s.triangles.push_back({0, a, b});
    s.triangles.push_back({1, b, a});
  }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

/// The seed paper's composite material: the unit cube (faces split 2 × 2)
/// with eight spherical inclusions of radius 0.15 (reference 7): 9 regions.
inline Surface cube_with_inclusions() {
  Surface s = box_surface({0, 0, 0}, {1, 1, 1}, 2);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        append(s, sphere_surface({0.25 + 0.5 * i, 0.25 + 0.5 * j, 0.25 + 0.5 * k}, 0.15, 2, 7));
  return s;
}

/// The torus of radii R, r about the z axis, n × m quads split in two.
inline Surface torus_surface(double R, double r, int n, int m) {
  Surface s;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * pi * i / n, v = 2 * pi * j / m;
      s.points.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                          r * std::sin(v)});
    }
  auto id = [&](int i, int j) { return ((i + n) % n) * m + (j + m) % m; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

/// Schönhardt's twisted prism: two triangles, the top one turned by 30°,
/// joined by three quadrilaterals each split along the diagonal that makes
/// the prism impossible to tetrahedralize without an interior point.
inline Surface schoenhardt_surface() {
  const double pi = 3.14159265358979323846;
  Surface s;
  for (int k = 0; k < 3; ++k)
    s.points.push_back({std::cos(2 * pi * k / 3), std::sin(2 * pi * k / 3), 0});
  for (int k = 0; k < 3; ++k)
    s.points.push_back({std::cos(2 * pi * k / 3 + pi / 6), std::sin(2 * pi * k / 3 + pi / 6), 1});
  s.triangles = {{0, 2, 1}, {3, 4, 5}};
  for (int k = 0; k < 3; ++k) {
    const int a = k, b = (k + 1) % 3, A = 3 + k, B = 3 + (k + 1) % 3;
    s.triangles.push_back({a, b, B});
    s.triangles.push_back({a, B, A});
  }
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

/// Chazelle's polyhedron: a box with n notches cut into its bottom
/// (along x) and n into its top (along y), the two families of wedges
/// almost meeting in the middle: Θ(n²) Steiner points are needed.
inline Surface chazelle_surface(int n) {
  // Built as a height field: the bottom surface z = lower(x, y), the top
  // z = upper(x, y), on a grid whose lines are the notch edges; side walls
  // close it. lower has ridges (notches) along y at x = x_i, upper along x
  // at y = y_j, with depth so that they nearly touch at z = 0.5.
  std::vector<double> xs, ys;
  const double w = 0.3 / (n + 1);  // half width of a notch
  xs.push_back(0);
  ys.push_back(0);
  for (int i = 1; i <= n; ++i) {
    const double c = static_cast<double>(i) / (n + 1);
    xs.insert(xs.end(), {c - w, c, c + w});
    ys.insert(ys.end(), {c - w, c, c + w});
  }
  xs.push_back(1);
  ys.push_back(1);
  const int nx = static_cast<int>(xs.size()), ny = static_cast<int>(ys.size());
  auto lower = [&](int i) {  // notch apex at x index 3k+2 (1-based groups)
    return (i >= 1 && i < nx - 1 && (i - 1) % 3 == 1) ? 0.48 : 0.0;
  };
  auto upper = [&](int j) { return (j >= 1 && j < ny - 1 && (j - 1) % 3 == 1) ? 0.52 : 1.0; };
  Surface s;
  std::vector<int> bot(nx * ny), top(nx * ny);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      bot[i * ny + j] = static_cast<int>(s.points.size());
      s.points.push_back({xs[i], ys[j], lower(i)});
      top[i * ny + j] = static_cast<int>(s.points.size());
      s.points.push_back({xs[i], ys[j], upper(j)});
    }
  for (int i = 0; i + 1 < nx; ++i)
    for (int j = 0; j + 1 < ny; ++j) {
      const int b00 = bot[i * ny + j], b10 = bot[(i + 1) * ny + j], b11 = bot[(i + 1) * ny + j + 1],
                b01 = bot[i * ny + j + 1];
      s.triangles.push_back({b00, b11, b10});
      s.triangles.push_back({b00, b01, b11});
      const int t00 = top[i * ny + j], t10 = top[(i + 1) * ny + j], t11 = top[(i + 1) * ny + j + 1],
                t01 = top[i * ny + j + 1];
      s.triangles.push_back({t00, t10, t11});
      s.triangles.push_back({t00, t11, t01});
    }
  // Side walls: between the bottom and top polylines of each side.
  auto wall = [&](std::vector<int> b, std::vector<int> t, bool flip) {
    for (std::size_t k = 0; k + 1 < b.size(); ++k) {
      std::array<int, 3> A{b[k], b[k + 1], t[k + 1]}, B{b[k], t[k + 1], t[k]};
      if (flip) std::swap(A[1], A[2]), std::swap(B[1], B[2]);
      s.triangles.push_back(A);
      s.triangles.push_back(B);
    }
  };
  std::vector<int> b, t;
  for (int i = 0; i < nx; ++i) b.push_back(bot[i * ny]), t.push_back(top[i * ny]);
  wall(b, t, false);
  b.clear(), t.clear();
  for (int i = 0; i < nx; ++i) b.push_back(bot[i * ny + ny - 1]), t.push_back(top[i * ny + ny - 1]);
  wall(b, t, true);
  b.clear(), t.clear();
  for (int j = 0; j < ny; ++j) b.push_back(bot[j]), t.push_back(top[j]);
  wall(b, t, true);
  b.clear(), t.clear();
  for (int j = 0; j < ny; ++j)
    b.push_back(bot[(nx - 1) * ny + j]), t.push_back(top[(nx - 1) * ny + j]);
  wall(b, t, false);
  s.refs.assign(s.triangles.size(), 1);
  return s;
}

}  // namespace coadapt::test
