// The tetrahedral remesher on small random metrics: the input bytes define a
// structured box (1..3 cubes a side, interior vertices jittered) and one
// tensor per vertex (sizes in [0.1, 1], anisotropy up to 20, any frame),
// interpolated in the box. The result must be a valid mesh (exact
// orientation, manifold, every listed face a face) with the box's volume.
#include <cmath>

#include "coadapt/mesh/metric3.hpp"
#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  std::size_t k = 0;
  const auto byte = [&] { return k < size ? data[k++] : std::uint8_t(0); };
  const int nx = 1 + byte() % 3, ny = 1 + byte() % 3, nz = 1 + byte() % 3;
  VolumeMesh mesh = structured_box(nx, ny, nz, {0, 1, 0, 1, 0, 1});
  // Jitter interior vertices by up to a fifth of a cube: still valid.
  for (auto& p : mesh.points) {
    bool interior = true;
    for (const double x : p) interior = interior && x > 0 && x < 1;
    if (!interior) continue;
    p[0] += 0.2 / nx * (byte() / 255.0 - 0.5);
    p[1] += 0.2 / ny * (byte() / 255.0 - 0.5);
    p[2] += 0.2 / nz * (byte() / 255.0 - 0.5);
  }
  if (!mesh.check().ok) return 0;
  Metric3 m;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const double h1 = std::pow(10.0, -1.0 * byte() / 255);  // [0.1, 1]
    const double h2 = std::min(1.0, h1 * std::pow(20.0, byte() / 255.0));
    const double h3 = std::min(1.0, h1 * std::pow(20.0, byte() / 255.0));
    const double a = 3.14159 * byte() / 256, b = 3.14159 * byte() / 256;
    const Point3 u{std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b)};
    const Point3 w0{-std::sin(a), std::cos(a), 0};
    const Point3 w1{u[1] * w0[2] - u[2] * w0[1], u[2] * w0[0] - u[0] * w0[2],
                    u[0] * w0[1] - u[1] * w0[0]};
    m.tensors.push_back(from_sizes3({h1, h2, h3}, {u, w0, w1}));
  }
  fuzz::expect_clean([&] {
    const BackgroundMetric3 field(mesh, m);
    Remesh3Options o;
    o.passes = 2 + byte() % 6;
    o.max_vertices = 10000;
    const VolumeMesh out = remesh3(
        mesh, [&](const Point3& p) { return field(p); }, o);
    fuzz::require(out.check().ok, "remeshed mesh is valid");
    fuzz::require(std::abs(out.volume() - 1) < 1e-9, "the box's volume is kept");
  });
  return 0;
}
