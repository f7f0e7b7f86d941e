// Recovery, estimators and the error metric: exactness on polynomials,
// invariants of the metric construction.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/estimators.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/metric.hpp"
#include "coadapt/solver/problem.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {

// An unstructured CDT mesh of the unit square (not a grid: recovery must
// not rely on symmetric patches).
Mesh cdt_mesh(double h = 0.08) {
  TriangulateOptions o;
  o.max_edge = h;
  return triangulate(Domain::rectangle(0, 1, 0, 1), o);
}

template <typename F>
NodalField nodal(const MeshTopology& topo, int degree, F f) {
  const Mesh& m = topo.mesh();
  NodalField u;
  u.degree = degree;
  for (const auto& p : m.points) u.vertex_values.push_back(f(p[0], p[1]));
  if (degree == 2)
    for (const auto& e : topo.edges()) {
      const auto& a = m.points[e[0]];
      const auto& b = m.points[e[1]];
      u.edge_values.push_back(f(0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])));
    }
  return u;
}

// The unit square cut by the interface x = 0.5 (marker 7) into two sides.
Mesh interface_mesh() {
  Domain d;
  d.vertices = {{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0.5, 1}, {0, 1}};
  d.segments = {{0, 1, 1}, {1, 2, 1}, {2, 3, 2}, {3, 4, 3}, {4, 5, 3}, {5, 0, 4}, {1, 4, 7}};
  TriangulateOptions o;
  o.max_edge = 0.08;
  return triangulate(d, o);
}

// The same mesh with the edges of one marker no longer marked.
Mesh without_marker(const Mesh& m, int marker) {
  Mesh plain = m;
  plain.edges.clear();
  plain.edge_markers.clear();
  for (std::size_t e = 0; e < m.edges.size(); ++e)
    if (m.edge_markers[e] != marker)
      plain.edges.push_back(m.edges[e]), plain.edge_markers.push_back(m.edge_markers[e]);
  return plain;
}

}  // namespace

TEST(Recovery, LeastSquaresHessianIsExactForQuadratics) {
  const Mesh mesh = cdt_mesh();
  const MeshTopology topo(mesh);
  // u = 3x² − 2xy + 5y² + x − y: H = [[6, −2], [−2, 10]] everywhere.
  const auto u =
      nodal(topo, 1, [](double x, double y) { return 3 * x * x - 2 * x * y + 5 * y * y + x - y; });
  const auto H = recover_hessian(topo, u, HessianRecovery::LeastSquares);
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    EXPECT_NEAR(H[v].m11, 6, 1e-7) << "vertex " << v;
    EXPECT_NEAR(H[v].m12, -2, 1e-7) << "vertex " << v;
    EXPECT_NEAR(H[v].m22, 10, 1e-7) << "vertex " << v;
  }
}

// Interfaces (interior marked edges) cut the recovery patches: a kink along
// one, which the conforming P1 space holds exactly, has no curvature on
// either side; a patch across it would see one (and refine along it).
TEST(Recovery, InterfacesCutTheHessianPatches) {
  const Mesh m = interface_mesh();
  const MeshTopology topo(m);
  ASSERT_EQ(topo.n_sides(), 2);
  const auto centroid_x = [&](int t) {
    const auto& tri = m.triangles[t];
    return (m.points[tri[0]][0] + m.points[tri[1]][0] + m.points[tri[2]][0]) / 3;
  };
  const int left = centroid_x(0) < 0.5 ? topo.side(0) : 1 - topo.side(0);
  for (int t = 0; t < m.n_triangles(); ++t)
    EXPECT_EQ(topo.side(t) == left, centroid_x(t) < 0.5) << t;
  // u = |x − 0.5| + 2x²: curvature 4 in x on both sides, a kink between them.
  const auto f = [](double x, double y) { return std::abs(x - 0.5) + 2 * x * x + 0 * y; };
  const auto H = recover_hessian(topo, nodal(topo, 1, f), HessianRecovery::LeastSquares);
  double worst = 0;
  for (const auto& h : H)
    worst = std::max({worst, std::abs(h.m11 - 4), std::abs(h.m12), std::abs(h.m22)});
  EXPECT_LT(worst, 1e-8);
  // The same mesh without its interface: one side, and the kink looks like
  // a curvature of order 1/h next to x = 0.5.
  const Mesh plain = without_marker(m, 7);
  const MeshTopology one(plain);
  EXPECT_EQ(one.n_sides(), 1);
  const auto H1 = recover_hessian(one, nodal(one, 1, f), HessianRecovery::LeastSquares);
  double near = 0;
  for (int v = 0; v < plain.n_vertices(); ++v)
    if (std::abs(plain.points[v][0] - 0.5) < 1e-12) near = std::max(near, std::abs(H1[v].m11 - 4));
  EXPECT_GT(near, 1.0);
}

TEST(Recovery, L2ProjectionHessianIsCloseInTheInterior) {
  // Double projection is not consistent on unstructured meshes (its error
  // does not vanish with h; measured 0.09 and 0.14 here): it is the cheap
  // alternative, the least-squares fit the default. Assert a bounded error.
  for (const double h : {0.1, 0.05}) {
    const Mesh mesh = cdt_mesh(h);
    const MeshTopology topo(mesh);
    const auto u = nodal(topo, 1, [](double x, double y) { return std::sin(2 * x) * std::cos(y); });
    const auto H = recover_hessian(topo, u, HessianRecovery::L2Projection);
    double err = 0;
    int n = 0;
    for (int v = 0; v < mesh.n_vertices(); ++v) {
      const auto& p = mesh.points[v];
      if (p[0] < 0.2 || p[0] > 0.8 || p[1] < 0.2 || p[1] > 0.8) continue;
      err += std::abs(H[v].m11 + 4 * std::sin(2 * p[0]) * std::cos(p[1]));
      ++n;
    }
    err /= n;
    EXPECT_LT(err, 0.25) << "h = " << h;  // |u_xx| is up to 4 here
  }
}

TEST(Recovery, PprGradientIsExactForQuadraticsAndAveragingForLinears) {
  const Mesh mesh = cdt_mesh();
  const MeshTopology topo(mesh);
  const auto q = nodal(topo, 1, [](double x, double y) { return x * x + 3 * x * y - y; });
  const auto g = recover_gradient(topo, q, GradientRecovery::Ppr);
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    const auto& p = mesh.points[v];
    EXPECT_NEAR(g[0][v], 2 * p[0] + 3 * p[1], 1e-8);
    EXPECT_NEAR(g[1][v], 3 * p[0] - 1, 1e-8);
  }
  const auto l = nodal(topo, 1, [](double x, double y) { return 2 * x - 7 * y; });
  const auto ga = recover_gradient(topo, l, GradientRecovery::Averaging);
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    EXPECT_NEAR(ga[0][v], 2, 1e-10);
    EXPECT_NEAR(ga[1][v], -7, 1e-10);
  }
}

TEST(Recovery, P2FieldEvaluationAndCubicFitAreExact) {
  const Mesh mesh = cdt_mesh(0.1);
  const MeshTopology topo(mesh);
  auto quad = [](double x, double y) { return 1 + x - 2 * y + 3 * x * x - x * y + 0.5 * y * y; };
  const auto u = nodal(topo, 2, quad);
  for (int t = 0; t < mesh.n_triangles(); t += 7) {
    const std::array<double, 3> b{0.2, 0.5, 0.3};
    const auto& tri = mesh.triangles[t];
    double x = 0, y = 0;
    for (int i = 0; i < 3; ++i) {
      x += b[i] * mesh.points[tri[i]][0];
      y += b[i] * mesh.points[tri[i]][1];
    }
    EXPECT_NEAR(field_value(topo, u, t, b), quad(x, y), 1e-12);
    const auto g = field_gradient(topo, u, t, b);
    EXPECT_NEAR(g[0], 1 + 6 * x - y, 1e-10);
    EXPECT_NEAR(g[1], -2 - x + y, 1e-10);
    const Tensor2 H = field_hessian(topo, u, t);
    EXPECT_NEAR(H.m11, 6, 1e-8);
    EXPECT_NEAR(H.m12, -1, 1e-8);
    EXPECT_NEAR(H.m22, 1, 1e-8);
  }
  // u = x³ − 2x²y + y³: u_xxx = 6, u_xxy = −4, u_xyy = 0, u_yyy = 6.
  const auto c =
      nodal(topo, 2, [](double x, double y) { return x * x * x - 2 * x * x * y + y * y * y; });
  const auto T = recover_third_derivatives(topo, c);
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    EXPECT_NEAR(T[v][0], 6, 1e-6);
    EXPECT_NEAR(T[v][1], -4, 1e-6);
    EXPECT_NEAR(T[v][2], 0, 1e-6);
    EXPECT_NEAR(T[v][3], 6, 1e-6);
  }
}

TEST(Estimators, ZzVanishesWhereRecoveryIsExactAndConvergesOtherwise) {
  const Mesh mesh = cdt_mesh(0.1);
  const MeshTopology topo(mesh);
  // P2 field of a quadratic: the cubic-fit PPR gradient equals ∇u_h, η = 0.
  const auto u = nodal(topo, 2, [](double x, double y) { return x * x - x * y + 2 * y * y; });
  EXPECT_LT(zz_estimate(topo, u, GradientRecovery::Ppr).total, 1e-8);
  // P1 interpolant of a smooth function: η ≈ |u − u_I|_{H¹} ~ h.
  double prev = INFINITY;
  for (const double h : {0.1, 0.05}) {
    const Mesh m = cdt_mesh(h);
    const MeshTopology tp(m);
    const auto s = nodal(tp, 1, [](double x, double y) { return std::sin(3 * x) * std::exp(y); });
    const double eta = zz_estimate(tp, s, GradientRecovery::Ppr).total;
    EXPECT_GT(eta, 0);
    EXPECT_LT(eta, 0.65 * prev);
    prev = eta;
  }
}

// At an interface the ZZ estimate uses each side's own recovered gradient:
// a kinked piecewise-linear u (exact in the conforming P1 space) has a zero
// estimate; averaged across the kink it had one of order √h.
TEST(Estimators, ZzIsOneSidedAtInterfaces) {
  const Mesh m = interface_mesh();
  const MeshTopology topo(m);
  const auto f = [](double x, double y) { return 3 * std::abs(x - 0.5) + y; };
  const NodalField u = nodal(topo, 1, f);
  EXPECT_LT(zz_estimate(topo, u, GradientRecovery::Ppr).total, 1e-10);
  std::size_t on_interface = 0;
  for (const auto& p : m.points) on_interface += p[0] == 0.5;
  EXPECT_EQ(recover_sided_gradients(topo, u, GradientRecovery::Ppr).size(), 2 * on_interface);
  const Mesh plain = without_marker(m, 7);
  const MeshTopology one(plain);
  EXPECT_GT(zz_estimate(one, nodal(one, 1, f), GradientRecovery::Ppr).total, 0.1);
}

// Both ZZ estimates from one recovery are bitwise the two computed apart,
// P1 and P2, with and without interfaces, for an anisotropic K.
TEST(Estimators, BothZzEstimatesAtOnceAreTheTwoApart) {
  ProblemSpec spec;
  spec.diffusion = "2 + x; 0.5*y; 1";
  const Problem problem(spec);
  const auto f = [](double x, double y) { return std::sin(3 * x) * std::cos(2 * y) + x * x * y; };
  for (const Mesh& m : {cdt_mesh(0.1), interface_mesh()})
    for (const int degree : {1, 2}) {
      const MeshTopology topo(m);
      const NodalField u = nodal(topo, degree, f);
      const auto [plain, energy] = zz_estimates(topo, u, GradientRecovery::Ppr, problem);
      const ErrorEstimate p = zz_estimate(topo, u, GradientRecovery::Ppr);
      const ErrorEstimate e = zz_estimate(topo, u, GradientRecovery::Ppr, &problem);
      EXPECT_EQ(plain.cell_squared, p.cell_squared) << degree;
      EXPECT_EQ(energy.cell_squared, e.cell_squared) << degree;
      EXPECT_EQ(plain.total, p.total);
      EXPECT_EQ(energy.total, e.total);
      EXPECT_NE(energy.total, plain.total);
    }
}

TEST(Estimators, ResidualEstimateOfTheExactDiscreteLinearSolutionIsZero) {
  // u = 1 + 2x − y solves −Δu = 0 and is in P1: no residual, no jumps.
  const Mesh mesh = cdt_mesh(0.1);
  const MeshTopology topo(mesh);
  ProblemSpec spec;
  spec.rhs = "0";
  spec.exact_solution = "1 + 2*x - y";
  const Problem problem(spec);
  const auto u = nodal(topo, 1, [](double x, double y) { return 1 + 2 * x - y; });
  const auto r = residual_estimate(topo, u, problem);
  EXPECT_LT(r.total, 1e-10);
  ASSERT_EQ(static_cast<int>(r.cell_squared.size()), mesh.n_triangles());
  // A nonzero f gives a positive element residual on every triangle.
  spec.rhs = "1";
  const Problem p2(spec);
  const auto r2 = residual_estimate(topo, u, p2);
  for (double c : r2.cell_squared) EXPECT_GT(c, 0);
  EXPECT_LT(residual_estimate_L2(mesh, r2).total, r2.total);
}

TEST(ErrorMetric, LpShapeExponentsAndNormalisation) {
  // Q = λ I: L2/P1 shape det(Q)^{-1/6} Q = λ^{2/3} I; H1: Q (any degree); Linf: Q.
  const std::vector<Tensor2> Q{Tensor2{64, 0, 64}};
  EXPECT_NEAR(lp_shape(Q, 1, ErrorNorm::L2).tensors[0].m11, std::pow(64.0, 2.0 / 3.0), 1e-9);
  EXPECT_NEAR(lp_shape(Q, 1, ErrorNorm::H1).tensors[0].m11, 64.0, 1e-9);
  EXPECT_NEAR(lp_shape(Q, 2, ErrorNorm::H1).tensors[0].m11, 64.0, 1e-9);
  EXPECT_NEAR(lp_shape(Q, 1, ErrorNorm::Linf).tensors[0].m11, 64.0, 1e-9);
  // P2 L2: order 3, det^{-1/8}.
  EXPECT_NEAR(lp_shape(Q, 2, ErrorNorm::L2).tensors[0].m11, std::pow(64.0, 0.75), 1e-9);

  const Mesh mesh = cdt_mesh(0.1);
  Metric m;
  for (const auto& p : mesh.points) m.tensors.push_back(from_sizes(0.1 + p[0], 0.02 + p[1], 0.3));
  normalise_to_vertices(mesh, m, 5000, 1e-6, 1, 1e4);
  EXPECT_NEAR(expected_vertices_with_boundary(mesh, m), 5000, 0.01 * 5000);
  EXPECT_LT(expected_vertices(complexity(mesh, m)),
            0.99 * 5000);  // the boundary's share is off the interior
  for (const auto& t : m.tensors) EXPECT_TRUE(is_spd(t));
  EXPECT_INPUT_ERROR(normalise_to_vertices(mesh, m, 100, 0.5, 0.1, 10), "h min");
}

TEST(ErrorMetric, CubicErrorModelContainsEveryDirection) {
  const CubicForm t{6, -4, 1, 2};
  const Tensor2 M = metric_from_cubic(t);
  ASSERT_TRUE(is_spd(M) || M.det() >= 0);
  for (int i = 0; i < 180; ++i) {
    const double th = M_PI * i / 180, c = std::cos(th), s = std::sin(th);
    const double d =
        t[0] * c * c * c + 3 * t[1] * c * c * s + 3 * t[2] * c * s * s + t[3] * s * s * s;
    EXPECT_GE(M.quad(c, s), 0.97 * std::pow(std::abs(d), 2.0 / 3.0)) << "direction " << th;
  }
}

TEST(ErrorMetric, DiffusionShapeAndAlignment) {
  // K = R(π/4) diag(1000, 1) R(π/4)ᵀ: K⁻¹ elongates elements along (1, 1).
  const std::array<double, 3> K{500.5, 499.5, 500.5};
  const Tensor2 S = diffusion_shape(K, 1.0, 1e4);
  EXPECT_NEAR(S.det(), 1.0, 1e-9);
  const auto e = eigen(S);
  EXPECT_NEAR(std::sqrt(e.lambda1 / e.lambda2), std::sqrt(1000.0), 1e-6);
  EXPECT_LT(S.quad(1, 1), S.quad(1, -1));  // long along (1, 1)
  EXPECT_NEAR(
      eigen(diffusion_shape(K, 0.5, 1e4)).lambda1 / eigen(diffusion_shape(K, 0.5, 1e4)).lambda2,
      std::sqrt(1000.0), 1e-6);
  EXPECT_NEAR(diffusion_shape(K, 1.0, 4).quad(1, 1) * 16, diffusion_shape(K, 1.0, 4).quad(1, -1),
              1e-9);
  EXPECT_INPUT_ERROR(diffusion_shape({1, 2, 1}, 1, 10), "not symmetric positive definite");

  const Mesh mesh = cdt_mesh(0.2);
  ProblemSpec spec;
  spec.diffusion = "500.5; 499.5; 500.5";
  const Problem problem(spec);
  Metric iso;
  iso.tensors.assign(mesh.n_vertices(), isotropic(0.05));
  Metric m = iso;
  EXPECT_EQ(intersect_diffusion_alignment(mesh, m, problem, 1.0, 1e4), mesh.n_vertices());
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    // Finer than the error metric in every direction, longer along (1, 1).
    for (const auto& d : {std::array<double, 2>{1, 0}, {0, 1}, {1, 1}, {1, -1}})
      EXPECT_GE(m.tensors[v].quad(d[0], d[1]), iso.tensors[v].quad(d[0], d[1]) * (1 - 1e-9));
    EXPECT_LT(m.tensors[v].quad(1, 1), m.tensors[v].quad(1, -1));
  }
  const auto e2 = eigen(m.tensors[0]);
  EXPECT_NEAR(std::sqrt(e2.lambda1 / e2.lambda2), std::pow(1000.0, 0.25),
              1e-6);  // circle ∩ equal-area ellipse
}
