// Errors of P1 solutions against a reference P1 solution on a much finer mesh,
// for problems without an exact solution (dmp-aniso):
//
//   reference_error [--diffusion K11,K12,K22] REF.mesh REF.sol A.mesh A.sol [B.mesh B.sol ...]
//
// prints, for each solution, ‖u_ref − u_h‖_L² and |u_ref − u_h|_H¹ (with a
// constant diffusion tensor K also the energy norm (∫∇e·K∇e)^½) integrated
// over the reference mesh: per reference triangle the estimators' 7-point
// rule (Dunavant, degree 5), each point located in the coarse mesh (a walk from the
// previous point's triangle), so a reference triangle cut by coarse edges
// takes the right coarse gradient at each point. The reference's own error
// adds to both columns: keep it ≥ 16× finer than the meshes compared.
#include <cmath>
#include <cstdio>
#include <string>

#include "coadapt/adapt/estimators.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh.hpp"

using namespace coadapt;

namespace {

// A P1 solution read from medit files, with the topology the field
// evaluators want.
struct P1Solution {
  explicit P1Solution(const std::string& mesh_path, const std::string& sol_path)
      : mesh(read_mesh(mesh_path)), topo(mesh) {
    const VertexField s = read_medit_sol(sol_path);
    if (s.type != 1 || s.n_vertices() != mesh.n_vertices())
      throw InputError(detail::concat(sol_path, ": expected one scalar per vertex of ", mesh_path,
                                      " (", mesh.n_vertices(), "), got ", s.n_vertices(),
                                      " of type ", s.type));
    u.vertex_values = s.values;
  }
  Mesh mesh;
  MeshTopology topo;
  NodalField u;
};

}  // namespace

int main(int argc, char** argv) {
  double K[3] = {1, 0, 1};
  bool energy = false;
  if (argc > 2 && std::string(argv[1]) == "--diffusion") {
    if (std::sscanf(argv[2], "%lf,%lf,%lf", &K[0], &K[1], &K[2]) != 3 || !(K[0] > 0) ||
        !(K[0] * K[2] - K[1] * K[1] > 0)) {
      std::fprintf(stderr,
                   "reference_error: --diffusion wants K11,K12,K22 of an SPD tensor, got '%s'\n",
                   argv[2]);
      return 1;
    }
    energy = true;
    argv += 2;
    argc -= 2;
  }
  if (argc < 5 || (argc - 1) % 2 != 0) {
    std::fprintf(stderr,
                 "usage: reference_error [--diffusion K11,K12,K22] REF.mesh REF.sol A.mesh A.sol "
                 "[B.mesh B.sol ...]\n");
    return 1;
  }
  try {
    const P1Solution ref(argv[1], argv[2]);
    std::printf("reference %s: %d vertices\n", argv[1], ref.mesh.n_vertices());
    for (int k = 3; k + 1 < argc; k += 2) {
      const P1Solution h(argv[k], argv[k + 1]);
      const PointLocator locator(h.mesh);
      double l2 = 0, h1 = 0, ref_h1 = 0, en = 0;
      int hint = -1;
      for (int t = 0; t < ref.mesh.n_triangles(); ++t) {
        const auto& tri = ref.mesh.triangles[t];
        const Point2 &a = ref.mesh.points[tri[0]], &b = ref.mesh.points[tri[1]],
                     &c = ref.mesh.points[tri[2]];
        const double area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]));
        for (const auto& q : triangle_quadrature_degree5()) {
          const Point2 x{q.b[0] * a[0] + q.b[1] * b[0] + q.b[2] * c[0],
                         q.b[0] * a[1] + q.b[1] * b[1] + q.b[2] * c[1]};
          const PointLocation loc = locator.locate(x, hint);
          hint = loc.triangle;
          const double e = field_value(ref.topo, ref.u, t, q.b) -
                           field_value(h.topo, h.u, loc.triangle, loc.weights);
          const auto gr = field_gradient(ref.topo, ref.u, t, q.b);
          const auto gh = field_gradient(h.topo, h.u, loc.triangle, loc.weights);
          l2 += q.w * area * e * e;
          const double ex = gr[0] - gh[0], ey = gr[1] - gh[1];
          h1 += q.w * area * (ex * ex + ey * ey);
          en += q.w * area * (K[0] * ex * ex + 2 * K[1] * ex * ey + K[2] * ey * ey);
          ref_h1 += q.w * area * (gr[0] * gr[0] + gr[1] * gr[1]);
        }
      }
      std::printf("%s: %d vertices  L2 %.4e  H1 %.4e", argv[k], h.mesh.n_vertices(), std::sqrt(l2),
                  std::sqrt(h1));
      if (energy) std::printf("  energy %.4e", std::sqrt(en));
      std::printf("  (|u_ref|_H1 %.4e)\n", std::sqrt(ref_h1));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reference_error: %s\n", e.what());
    return 1;
  }
  return 0;
}
