// Expressions of a problem through deal.II's FunctionParser (muParser).
#include "coadapt/solver/problem.hpp"

#include <deal.II/base/function_parser.h>
#include <deal.II/base/point.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "coadapt/mesh/error.hpp"
#include "dealii_messages.hpp"

namespace coadapt {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(trim(cur));
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

/// Identifiers of an expression (to tell constants from functions of x, y).
std::set<std::string> identifiers(const std::string& e) {
  std::set<std::string> ids;
  for (std::size_t i = 0; i < e.size();) {
    const auto c = static_cast<unsigned char>(e[i]);
    if (std::isalpha(c) || c == '_') {
      std::size_t j = i;
      while (j < e.size() && (std::isalnum(static_cast<unsigned char>(e[j])) || e[j] == '_')) ++j;
      ids.insert(e.substr(i, j - i));
      i = j;
    } else if (std::isdigit(c) || c == '.') {
      // Skip a number including an exponent such as 1e-3.
      std::size_t j = i;
      while (j < e.size() && (std::isdigit(static_cast<unsigned char>(e[j])) || e[j] == '.')) ++j;
      if (j < e.size() && (e[j] == 'e' || e[j] == 'E')) {
        ++j;
        if (j < e.size() && (e[j] == '+' || e[j] == '-')) ++j;
        while (j < e.size() && std::isdigit(static_cast<unsigned char>(e[j]))) ++j;
      }
      i = j;
    } else {
      ++i;
    }
  }
  return ids;
}

/// One scalar expression of x, y; constant expressions are evaluated once.
class Expression {
public:
  Expression() = default;
  Expression(const std::string& key, const std::string& text,
             const std::map<std::string, double>& constants)
      : key_(key), text_(trim(text)) {
    COADAPT_CHECK(!text_.empty(), prefix(), ": the expression is empty");
    parser_ = std::make_unique<dealii::FunctionParser<2>>(1);
    try {
      const SilenceCerr quiet;
      parser_->initialize("x,y", text_, constants);
      const auto ids = identifiers(text_);
      constant_ = !ids.count("x") && !ids.count("y");
      // Evaluate once: undefined names and type errors surface here.
      value_ = parser_->value(dealii::Point<2>(0.5, 0.5));
    } catch (const dealii::ExceptionBase& e) {
      throw InputError(detail::concat(prefix(), ": cannot parse '", text_, "': ", dealii_message(e)));
    } catch (const std::exception& e) {
      throw InputError(detail::concat(prefix(), ": cannot parse '", text_, "': ", e.what()));
    }
    if (constant_)
      COADAPT_CHECK(std::isfinite(value_), prefix(), ": '", text_, "' evaluates to ", value_);
  }
  bool valid() const { return parser_ != nullptr; }
  /// Problem-file keys are named "Problem/key"; others (--metric-expr) as given.
  std::string prefix() const {
    return key_.rfind("--", 0) == 0 ? key_ : "Problem/" + key_;
  }
  bool constant() const { return constant_; }
  const std::string& text() const { return text_; }

  double operator()(const Point2& p) const {
    if (constant_) return value_;
    const double v = parser_->value(dealii::Point<2>(p[0], p[1]));
    if (!std::isfinite(v))
      throw InputError(detail::concat(prefix(), ": '", text_, "' evaluates to ",
                                      std::isnan(v) ? "NaN" : (v > 0 ? "+inf" : "-inf"), " at (", p[0],
                                      ", ", p[1], ")"));
    return v;
  }

private:
  std::string key_, text_;
  std::unique_ptr<dealii::FunctionParser<2>> parser_;
  bool constant_ = false;
  double value_ = 0;
};

std::map<std::string, double> parse_constants(const std::string& text) {
  std::map<std::string, double> constants{{"pi", M_PI}, {"Pi", M_PI}};
  if (trim(text).empty()) return constants;
  for (const auto& item : split(text, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    COADAPT_CHECK(eq != std::string::npos, "Problem/constants: '", item,
                  "' is not of the form name=value");
    const std::string name = trim(item.substr(0, eq));
    const std::string value = trim(item.substr(eq + 1));
    COADAPT_CHECK(!name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_'),
                  "Problem/constants: '", name, "' is not a valid name");
    COADAPT_CHECK(name != "x" && name != "y" && name != "z", "Problem/constants: '", name,
                  "' is a coordinate, not a constant");
    // A constant may be an expression of the constants before it.
    const Expression e("constants", value, constants);
    COADAPT_CHECK(e.constant(), "Problem/constants: ", name, " = '", value,
                  "' depends on x or y");
    constants[name] = e({0, 0});
  }
  return constants;
}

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

struct ExpressionList::Impl {
  std::vector<Expression> e;
};

ExpressionList::ExpressionList(const std::string& text, int n, const std::string& what,
                               const std::string& constants)
    : impl_(std::make_unique<Impl>()) {
  const auto c = parse_constants(constants);
  const auto parts = split(text, ';');
  COADAPT_CHECK(static_cast<int>(parts.size()) == n, what, ": expected ", n,
                " expressions separated by ';', found ", parts.size(), " in '", text, "'");
  for (const auto& part : parts) impl_->e.emplace_back(what, part, c);
}
ExpressionList::~ExpressionList() = default;
ExpressionList::ExpressionList(ExpressionList&&) noexcept = default;

std::vector<double> ExpressionList::operator()(const Point2& p) const {
  std::vector<double> out;
  out.reserve(impl_->e.size());
  for (const auto& e : impl_->e) out.push_back(e(p));
  return out;
}

struct Problem::Impl {
  ProblemSpec spec;
  std::map<std::string, double> constants;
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
  const auto k = split(spec.diffusion, ';');
  if (k.size() == 1) {
    d.diffusion[0] = Expression("diffusion", k[0], d.constants);
    d.isotropic = d.diffusion[0].constant();
  } else {
    COADAPT_CHECK(k.size() == 3, "Problem/diffusion: expected 'K' or 'K11; K12; K22', found ",
                  k.size(), " expressions in '", spec.diffusion, "'");
    for (int i = 0; i < 3; ++i) d.diffusion[i] = Expression("diffusion", k[i], d.constants);
    d.isotropic = false;
  }
  d.reaction = Expression("reaction", spec.reaction, d.constants);
  d.rhs = Expression("rhs", spec.rhs, d.constants);
  if (!trim(spec.exact_solution).empty())
    d.exact = Expression("exact solution", spec.exact_solution, d.constants);
  if (!trim(spec.exact_gradient).empty()) {
    COADAPT_CHECK(d.exact.valid(), "Problem/exact gradient is given without an exact solution");
    const auto g = split(spec.exact_gradient, ';');
    COADAPT_CHECK(g.size() == 2, "Problem/exact gradient: expected 'ux; uy', found ", g.size(),
                  " expressions");
    for (int i = 0; i < 2; ++i) d.gradient[i] = Expression("exact gradient", g[i], d.constants);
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
      d.dirichlet = Expression("dirichlet value", spec.dirichlet_value, d.constants);
    else if (!d.exact.valid())
      d.dirichlet = Expression("dirichlet value", "0", d.constants);
  }
  d.neumann = Expression("neumann value", spec.neumann_value.empty() ? "0" : spec.neumann_value,
                         d.constants);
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
bool Problem::is_neumann(int marker) const { return impl_->neumann_markers.markers.count(marker) > 0; }
bool Problem::is_dirichlet(int marker) const {
  const auto& d = impl_->dirichlet_markers;
  if (is_neumann(marker)) return false;
  return d.all || d.markers.count(marker) > 0;
}

void Problem::check_markers(const Mesh& mesh) const {
  const std::set<int> present(mesh.edge_markers.begin(), mesh.edge_markers.end());
  auto check = [&](const MarkerSet& s, const char* key) {
    for (const int m : s.markers)
      COADAPT_CHECK(present.count(m), "Problem/", key, ": the mesh has no boundary marker ", m,
                    " (its markers: ", [&] {
                      std::string l;
                      for (const int p : present) l += (l.empty() ? "" : ",") + std::to_string(p);
                      return l;
                    }(), ")");
  };
  check(impl_->dirichlet_markers, "dirichlet markers");
  check(impl_->neumann_markers, "neumann markers");
}

}  // namespace coadapt
