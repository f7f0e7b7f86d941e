// The surface mesher on small random cases: the input bytes choose a shape
// (sphere, torus, ellipsoid, saddle) and its proportions, a metric (sizes in
// [0.15, 0.5], anisotropy up to 4, any frame, a size varying along x), the
// optimisation (Lloyd or L-BFGS, 0 to 6 iterations) and possibly an exact
// count. The result must be manifold and oriented, closed unless it is the
// saddle, of the shape's genus, and every triangle must face along the
// geometry's normals at its corners.
#include <cmath>
#include <sstream>

#include "coadapt/mesh/surfmesh.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::size_t k = 0;
  const auto byte = [&] { return k < size ? data[k++] : std::uint8_t(0); };
  const auto unit = [&] { return byte() / 255.0; };
  const int shape = byte() % 4;
  std::ostringstream spec;
  if (shape == 0) spec << "sphere(1)";
  if (shape == 1) spec << "torus(1," << 0.25 + 0.35 * unit() << ")";
  if (shape == 2) spec << "ellipsoid(1," << 0.3 + 0.7 * unit() << "," << 0.2 + 0.8 * unit() << ")";
  if (shape == 3) spec << "saddle(1)";
  const double h1 = 0.15 + 0.35 * unit(), h2 = std::min(0.5, h1 * (1 + 3 * unit()));
  const double a = M_PI * unit(), b = M_PI * unit(), grade = 0.8 * unit();
  const Point3 u{std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b)};
  const Point3 v{-std::sin(a), std::cos(a), 0};
  const Point3 w{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const MetricFunction3 metric = [=](const Point3& p) {
    const double s = 1 + grade * p[0] / 1.6;  // within [0.2, 1.8] on every shape
    return from_sizes3({h1 * s, h2 * s, h2 * s}, {u, v, w});
  };
  SurfMeshOptions o;
  o.method = byte() % 2 ? SurfMeshOptions::Method::Lloyd : SurfMeshOptions::Method::Lbfgs;
  o.acvt_iterations = byte() % 7;
  if (byte() % 3 == 0) o.vertices = 100 + 2 * byte();
  fuzz::expect_clean([&] {
    const auto g = shape_geometry(spec.str());
    SurfMeshReport r;
    const Surface s = surfmesh(*g, metric, o, &r);
    const auto& q = r.quality;
    fuzz::require(q.manifold && q.oriented, "manifold and oriented");
    fuzz::require(q.closed == (shape != 3), "closed unless the saddle");
    fuzz::require(q.genus == (shape == 1 ? 1 : 0) && q.components == 1, "the shape's topology");
    for (const auto& t : s.triangles) {
      const Point3 &p0 = s.points[t[0]], &p1 = s.points[t[1]], &p2 = s.points[t[2]];
      const Point3 e1{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
      const Point3 e2{p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
      // The mean of the geometry's normals at the corners: the centroid of a
      // coarse triangle can lie past a thin part's medial axis.
      const Point3 n0 = g->normal(p0), n1 = g->normal(p1), n2 = g->normal(p2);
      const Point3 n{n0[0] + n1[0] + n2[0], n0[1] + n1[1] + n2[1], n0[2] + n1[2] + n2[2]};
      const double d = (e1[1] * e2[2] - e1[2] * e2[1]) * n[0] +
                       (e1[2] * e2[0] - e1[0] * e2[2]) * n[1] +
                       (e1[0] * e2[1] - e1[1] * e2[0]) * n[2];
      fuzz::require(d > 0, "every triangle faces along the normal");
    }
  });
  return 0;
}
