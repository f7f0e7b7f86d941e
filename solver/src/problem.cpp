// A problem's coefficients and data, compiled from its expressions.
#include "coadapt/solver/problem.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "coadapt/common/error.hpp"

namespace coadapt {

namespace {

using detail::split;
using detail::trim;

struct MarkerSet {
  bool all = false;
  std::set<int> markers;
};

MarkerSet parse_markers(const std::string& key, const std::string& text) {
  MarkerSet m;
  const std::string t = trim(text);
  if (t == "all") {
    m.all = true;
    return m;
  }
  if (t.empty() || t == "none") return m;
  for (const auto& item : split(t, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    COADAPT_CHECK(!item.empty() && end && *end == '\0' && v >= 0 && v < 1000000, "Problem/", key,
                  ": '", item, "' is not a boundary marker (all | none | comma list of integers)");
    m.markers.insert(static_cast<int>(v));
  }
  return m;
}

}  // namespace

struct Problem::Impl {
  ProblemSpec spec;
  std::map<std::string, double> constants;
  Definitions definitions;
  int dimension = 2;
  std::array<Expression, 6> diffusion;
  bool isotropic = true;
  Expression reaction, rhs, dirichlet, neumann, exact;
  std::array<Expression, 3> gradient;
  bool has_gradient = false;
  MarkerSet dirichlet_markers, neumann_markers;
};

Problem::Problem(const ProblemSpec& spec) : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.spec = spec;
  COADAPT_CHECK(spec.dimension == 2 || spec.dimension == 3, "Problem: dimension ", spec.dimension,
                " (2 or 3)");
  const int dim = d.dimension = spec.dimension;
  d.constants = parse_constants(spec.constants);
  d.definitions = Definitions(spec.definitions, d.constants, "Problem/definitions", dim);
  const Definitions* defs = &d.definitions;
  auto expression = [&](const char* key, const std::string& text) {
    return Expression(key, text, d.constants, defs, dim);
  };
  const auto k = split(spec.diffusion, ';');
  const std::size_t n_tensor = dim == 2 ? 3 : 6;
  if (k.size() == 1) {
    d.diffusion[0] = expression("diffusion", k[0]);
    d.isotropic = d.diffusion[0].constant();
  } else {
    COADAPT_CHECK(k.size() == n_tensor, "Problem/diffusion: expected ",
                  dim == 2 ? "'K' or 'K11; K12; K22'" : "'K' or 'K11; K12; K13; K22; K23; K33'",
                  " in ", dim, "D, found ", k.size(), " expressions in '", spec.diffusion, "'");
    for (std::size_t i = 0; i < n_tensor; ++i) d.diffusion[i] = expression("diffusion", k[i]);
    d.isotropic = false;
  }
  d.reaction = expression("reaction", spec.reaction);
  d.rhs = expression("rhs", spec.rhs);
  if (!trim(spec.exact_solution).empty())
    d.exact = expression("exact solution", spec.exact_solution);
  if (!trim(spec.exact_gradient).empty()) {
    COADAPT_CHECK(d.exact.valid(), "Problem/exact gradient is given without an exact solution");
    const auto g = split(spec.exact_gradient, ';');
    COADAPT_CHECK(static_cast<int>(g.size()) == dim, "Problem/exact gradient: expected ",
                  dim == 2 ? "'ux; uy'" : "'ux; uy; uz'", ", found ", g.size(), " expressions");
    for (int i = 0; i < dim; ++i) d.gradient[i] = expression("exact gradient", g[i]);
    d.has_gradient = true;
  }
  d.dirichlet_markers = parse_markers("dirichlet markers", spec.dirichlet_markers);
  d.neumann_markers = parse_markers("neumann markers", spec.neumann_markers);
  COADAPT_CHECK(!d.neumann_markers.all, "Problem/neumann markers: 'all' is not allowed; list them");
  for (const int m : d.neumann_markers.markers)
    COADAPT_CHECK(d.dirichlet_markers.all || !d.dirichlet_markers.markers.count(m),
                  "Problem: boundary marker ", m, " is both a Dirichlet and a Neumann marker");
  const bool any_dirichlet = d.dirichlet_markers.all || !d.dirichlet_markers.markers.empty();
  if (any_dirichlet) {
    if (!trim(spec.dirichlet_value).empty())
      d.dirichlet = expression("dirichlet value", spec.dirichlet_value);
    else if (!d.exact.valid())
      d.dirichlet = expression("dirichlet value", "0");
  }
  d.neumann = expression("neumann value", spec.neumann_value.empty() ? "0" : spec.neumann_value);
}

Problem::~Problem() = default;
Problem::Problem(Problem&&) noexcept = default;
Problem& Problem::operator=(Problem&&) noexcept = default;

const ProblemSpec& Problem::spec() const { return impl_->spec; }
int Problem::dimension() const { return impl_->dimension; }

std::array<double, 3> Problem::diffusion(const Point2& p) const {
  const auto& d = *impl_;
  if (!d.diffusion[1].valid()) {
    const double k = d.diffusion[0](p);
    return {k, 0.0, k};
  }
  return {d.diffusion[0](p), d.diffusion[1](p), d.diffusion[2](p)};
}
bool Problem::diffusion_isotropic() const { return impl_->isotropic; }
double Problem::reaction(const Point2& p) const { return impl_->reaction(p); }
double Problem::rhs(const Point2& p) const { return impl_->rhs(p); }
double Problem::dirichlet_value(const Point2& p) const {
  return impl_->dirichlet.valid() ? impl_->dirichlet(p) : impl_->exact(p);
}
double Problem::neumann_value(const Point2& p) const { return impl_->neumann(p); }
bool Problem::has_exact_solution() const { return impl_->exact.valid(); }
double Problem::exact_solution(const Point2& p) const {
  COADAPT_VERIFY(impl_->exact.valid(), "no exact solution");
  return impl_->exact(p);
}
namespace {
/// ∇u by fourth-order central differences; step balanced against round-off.
template <std::size_t N>
std::array<double, N> difference_gradient(const Expression& u, const std::array<double, N>& p) {
  std::array<double, N> g{};
  for (std::size_t i = 0; i < N; ++i) {
    const double h = 1e-3 * std::max(1.0, std::abs(p[i]));
    auto at = [&](double s) {
      std::array<double, 3> q{};
      for (std::size_t j = 0; j < N; ++j) q[j] = p[j];
      q[i] += s * h;
      return u.at(q);
    };
    g[i] = (8 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12 * h);
  }
  return g;
}
}  // namespace

std::array<double, 2> Problem::exact_gradient(const Point2& p) const {
  const auto& d = *impl_;
  if (d.has_gradient) return {d.gradient[0](p), d.gradient[1](p)};
  COADAPT_VERIFY(d.exact.valid(), "no exact solution");
  return difference_gradient(d.exact, p);
}

std::array<double, 6> Problem::diffusion(const Point3& p) const {
  const auto& d = *impl_;
  COADAPT_VERIFY(d.dimension == 3, "a 3D evaluation of a 2D problem");
  if (!d.diffusion[1].valid()) {
    const double k = d.diffusion[0].at(p);
    return {k, 0.0, 0.0, k, 0.0, k};
  }
  std::array<double, 6> K{};
  for (int i = 0; i < 6; ++i) K[i] = d.diffusion[i].at(p);
  return K;
}
double Problem::reaction(const Point3& p) const { return impl_->reaction.at(p); }
double Problem::rhs(const Point3& p) const { return impl_->rhs.at(p); }
double Problem::dirichlet_value(const Point3& p) const {
  return impl_->dirichlet.valid() ? impl_->dirichlet.at(p) : impl_->exact.at(p);
}
double Problem::neumann_value(const Point3& p) const { return impl_->neumann.at(p); }
double Problem::exact_solution(const Point3& p) const {
  COADAPT_VERIFY(impl_->exact.valid(), "no exact solution");
  return impl_->exact.at(p);
}
std::array<double, 3> Problem::exact_gradient(const Point3& p) const {
  const auto& d = *impl_;
  if (d.has_gradient) return {d.gradient[0].at(p), d.gradient[1].at(p), d.gradient[2].at(p)};
  COADAPT_VERIFY(d.exact.valid(), "no exact solution");
  return difference_gradient(d.exact, p);
}

bool Problem::is_neumann(int marker) const {
  return impl_->neumann_markers.markers.count(marker) > 0;
}
bool Problem::is_dirichlet(int marker) const {
  const auto& d = impl_->dirichlet_markers;
  if (is_neumann(marker)) return false;
  return d.all || d.markers.count(marker) > 0;
}

namespace {
void check_marker_sets(const std::set<int>& present, const MarkerSet& dirichlet,
                       const MarkerSet& neumann) {
  auto check = [&](const MarkerSet& s, const char* key) {
    for (const int m : s.markers)
      COADAPT_CHECK(
          present.count(m), "Problem/", key, ": the mesh has no boundary marker ", m,
          " (its markers: ",
          [&] {
            std::string l;
            for (const int p : present) l += (l.empty() ? "" : ",") + std::to_string(p);
            return l;
          }(),
          ")");
  };
  check(dirichlet, "dirichlet markers");
  check(neumann, "neumann markers");
}
}  // namespace

void Problem::check_markers(const Mesh& mesh) const {
  check_marker_sets({mesh.edge_markers.begin(), mesh.edge_markers.end()}, impl_->dirichlet_markers,
                    impl_->neumann_markers);
}
void Problem::check_markers(const VolumeMesh& mesh) const {
  check_marker_sets({mesh.triangle_markers.begin(), mesh.triangle_markers.end()},
                    impl_->dirichlet_markers, impl_->neumann_markers);
}

}  // namespace coadapt
