// Errors of P1 solutions against a reference P1 solution on a much finer mesh,
// for problems without an exact solution (dmp-aniso):
//
//   reference_error REF.mesh REF.sol A.mesh A.sol [B.mesh B.sol ...]
//
// prints, for each solution, ‖u_ref − u_h‖_L² and |u_ref − u_h|_H¹ integrated
// over the reference mesh: per reference triangle a 6-point rule exact to
// degree 4 (Dunavant), each point located in the coarse mesh (a walk from the
// previous point's triangle), so a reference triangle cut by coarse edges
// takes the right coarse gradient at each point. The reference's own error
// adds to both columns: keep it ≥ 16× finer than the meshes compared.
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "coadapt/mesh/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh.hpp"

using namespace coadapt;

namespace {

struct P1Field {
  Mesh mesh;
  std::vector<double> u;
};

P1Field read_field(const std::string& mesh_path, const std::string& sol_path) {
  P1Field f{read_mesh(mesh_path), {}};
  const VertexField s = read_medit_sol(sol_path);
  if (s.type != 1 || s.n_vertices() != f.mesh.n_vertices())
    throw InputError(detail::concat(sol_path, ": expected one scalar per vertex of ", mesh_path, " (",
                                    f.mesh.n_vertices(), "), got ", s.n_vertices(), " of type ", s.type));
  f.u = s.values;
  return f;
}

// Gradient of the P1 function on triangle t (constant).
std::array<double, 2> gradient(const P1Field& f, int t) {
  const auto& tri = f.mesh.triangles[t];
  const Point2 &a = f.mesh.points[tri[0]], &b = f.mesh.points[tri[1]], &c = f.mesh.points[tri[2]];
  const double det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
  const double du1 = f.u[tri[1]] - f.u[tri[0]], du2 = f.u[tri[2]] - f.u[tri[0]];
  return {(du1 * (c[1] - a[1]) - du2 * (b[1] - a[1])) / det, (du2 * (b[0] - a[0]) - du1 * (c[0] - a[0])) / det};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5 || (argc - 1) % 2 != 0) {
    std::fprintf(stderr, "usage: reference_error REF.mesh REF.sol A.mesh A.sol [B.mesh B.sol ...]\n");
    return 1;
  }
  try {
    const P1Field ref = read_field(argv[1], argv[2]);
    // Dunavant's 6-point rule (degree 4) in barycentric coordinates.
    const double a1 = 0.445948490915965, b1 = 0.091576213509771;
    const double w1 = 0.223381589678011, w2 = 0.109951743655322;
    const std::array<std::array<double, 4>, 6> rule{{{1 - 2 * a1, a1, a1, w1},
                                                      {a1, 1 - 2 * a1, a1, w1},
                                                      {a1, a1, 1 - 2 * a1, w1},
                                                      {1 - 2 * b1, b1, b1, w2},
                                                      {b1, 1 - 2 * b1, b1, w2},
                                                      {b1, b1, 1 - 2 * b1, w2}}};
    std::printf("reference %s: %d vertices\n", argv[1], ref.mesh.n_vertices());
    for (int k = 3; k + 1 < argc; k += 2) {
      const P1Field h = read_field(argv[k], argv[k + 1]);
      const PointLocator locator(h.mesh);
      double l2 = 0, h1 = 0, ref_h1 = 0;
      int hint = -1;
      for (int t = 0; t < ref.mesh.n_triangles(); ++t) {
        const auto& tri = ref.mesh.triangles[t];
        const Point2 &a = ref.mesh.points[tri[0]], &b = ref.mesh.points[tri[1]], &c = ref.mesh.points[tri[2]];
        const double area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
        const auto gr = gradient(ref, t);
        ref_h1 += area * (gr[0] * gr[0] + gr[1] * gr[1]);
        for (const auto& q : rule) {
          const Point2 x{q[0] * a[0] + q[1] * b[0] + q[2] * c[0], q[0] * a[1] + q[1] * b[1] + q[2] * c[1]};
          const double ur = q[0] * ref.u[tri[0]] + q[1] * ref.u[tri[1]] + q[2] * ref.u[tri[2]];
          const PointLocation loc = locator.locate(x, hint);
          hint = loc.triangle;
          const auto& ht = h.mesh.triangles[loc.triangle];
          const double uh =
              loc.weights[0] * h.u[ht[0]] + loc.weights[1] * h.u[ht[1]] + loc.weights[2] * h.u[ht[2]];
          const auto gh = gradient(h, loc.triangle);
          l2 += q[3] * area * (ur - uh) * (ur - uh);
          h1 += q[3] * area * ((gr[0] - gh[0]) * (gr[0] - gh[0]) + (gr[1] - gh[1]) * (gr[1] - gh[1]));
        }
      }
      std::printf("%s: %d vertices  L2 %.4e  H1 %.4e  (|u_ref|_H1 %.4e)\n", argv[k], h.mesh.n_vertices(),
                  std::sqrt(l2), std::sqrt(h1), std::sqrt(ref_h1));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reference_error: %s\n", e.what());
    return 1;
  }
  return 0;
}
