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
  std::array<Expression, 3> diffusion;
  bool isotropic = true;
  Expression reaction, rhs, dirichlet, neumann, exact;
  std::array<Expression, 2> gradient;
  bool has_gradient = false;
  MarkerSet dirichlet_markers, neumann_markers;
};

Problem::Problem(const ProblemSpec& spec) : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.spec = spec;
  d.constants = parse_constants(spec.constants);
  d.definitions = Definitions(spec.definitions, d.constants);
  const Definitions* defs = &d.definitions;
  const auto k = split(spec.diffusion, ';');
  if (k.size() == 1) {
    d.diffusion[0] = Expression("diffusion", k[0], d.constants, defs);
    d.isotropic = d.diffusion[0].constant();
  } else {
    COADAPT_CHECK(k.size() == 3, "Problem/diffusion: expected 'K' or 'K11; K12; K22', found ",
                  k.size(), " expressions in '", spec.diffusion, "'");
    for (int i = 0; i < 3; ++i) d.diffusion[i] = Expression("diffusion", k[i], d.constants, defs);
    d.isotropic = false;
  }
  d.reaction = Expression("reaction", spec.reaction, d.constants, defs);
  d.rhs = Expression("rhs", spec.rhs, d.constants, defs);
  if (!trim(spec.exact_solution).empty())
    d.exact = Expression("exact solution", spec.exact_solution, d.constants, defs);
  if (!trim(spec.exact_gradient).empty()) {
    COADAPT_CHECK(d.exact.valid(), "Problem/exact gradient is given without an exact solution");
    const auto g = split(spec.exact_gradient, ';');
    COADAPT_CHECK(g.size() == 2, "Problem/exact gradient: expected 'ux; uy', found ", g.size(),
                  " expressions");
    for (int i = 0; i < 2; ++i)
      d.gradient[i] = Expression("exact gradient", g[i], d.constants, defs);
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
      d.dirichlet = Expression("dirichlet value", spec.dirichlet_value, d.constants, defs);
    else if (!d.exact.valid())
      d.dirichlet = Expression("dirichlet value", "0", d.constants, defs);
  }
  d.neumann = Expression("neumann value", spec.neumann_value.empty() ? "0" : spec.neumann_value,
                         d.constants, defs);
}

Problem::~Problem() = default;
Problem::Problem(Problem&&) noexcept = default;
Problem& Problem::operator=(Problem&&) noexcept = default;

const ProblemSpec& Problem::spec() const { return impl_->spec; }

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
std::array<double, 2> Problem::exact_gradient(const Point2& p) const {
  const auto& d = *impl_;
  if (d.has_gradient) return {d.gradient[0](p), d.gradient[1](p)};
  COADAPT_VERIFY(d.exact.valid(), "no exact solution");
  // Fourth-order central differences; step balanced against round-off.
  std::array<double, 2> g{};
  for (int i = 0; i < 2; ++i) {
    const double h = 1e-3 * std::max(1.0, std::abs(p[i]));
    auto at = [&](double s) {
      Point2 q = p;
      q[i] += s * h;
      return d.exact(q);
    };
    g[i] = (8 * (at(1) - at(-1)) - (at(2) - at(-2))) / (12 * h);
  }
  return g;
}
bool Problem::is_neumann(int marker) const {
  return impl_->neumann_markers.markers.count(marker) > 0;
}
bool Problem::is_dirichlet(int marker) const {
  const auto& d = impl_->dirichlet_markers;
  if (is_neumann(marker)) return false;
  return d.all || d.markers.count(marker) > 0;
}

void Problem::check_markers(const Mesh& mesh) const {
  const std::set<int> present(mesh.edge_markers.begin(), mesh.edge_markers.end());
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
  check(impl_->dirichlet_markers, "dirichlet markers");
  check(impl_->neumann_markers, "neumann markers");
}

}  // namespace coadapt
