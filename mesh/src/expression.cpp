// Expressions through muParser (Debian libmuparser), with the functions
// deal.II's FunctionParser adds, so that problem files mean what they meant
// when they were read by deal.II — without loading deal.II: the mesh
// commands take expressions too and must start at once.
#include "coadapt/mesh/expression.hpp"

#include <muParser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <set>
#include <sstream>

#include "coadapt/common/error.hpp"

namespace coadapt {

std::string detail::trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::vector<std::string> detail::split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(trim(cur));
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

namespace {

// deal.II's rounding for its logical functions: to the nearest integer,
// halves away from zero. Kept in double: a cast to int is undefined beyond
// its range (the fuzzer's "982&6e85").
double mu_round(double v) { return v >= 0.0 ? std::floor(v + 0.5) : std::ceil(v - 0.5); }
bool mu_true(double v) { return std::abs(v) >= 0.5; }  // rounds to non-zero; NaN: false
double mu_if(double c, double a, double b) { return mu_true(c) ? a : b; }
double mu_or(double a, double b) { return static_cast<double>(mu_true(a) || mu_true(b)); }
double mu_and(double a, double b) { return static_cast<double>(mu_true(a) && mu_true(b)); }
double mu_int(double v) { return mu_round(v); }
double mu_ceil(double v) { return std::ceil(v); }
double mu_floor(double v) { return std::floor(v); }
double mu_cot(double v) { return 1.0 / std::tan(v); }
double mu_csc(double v) { return 1.0 / std::sin(v); }
double mu_sec(double v) { return 1.0 / std::cos(v); }
double mu_log(double v) { return std::log(v); }
double mu_pow(double a, double b) { return std::pow(a, b); }
double mu_erfc(double v) { return std::erfc(v); }

/// `e` with each identifier w replaced by f(w); numbers, exponents included
/// (1e-3 holds no name e), and everything else stay as they are.
std::string map_identifiers(const std::string& e,
                            const std::function<std::string(const std::string&)>& f) {
  std::string out;
  for (std::size_t i = 0; i < e.size();) {
    const auto c = static_cast<unsigned char>(e[i]);
    std::size_t j = i + 1;
    if (std::isalpha(c) || c == '_') {
      while (j < e.size() && (std::isalnum(static_cast<unsigned char>(e[j])) || e[j] == '_')) ++j;
      out += f(e.substr(i, j - i));
    } else {
      if (std::isdigit(c) || c == '.') {
        while (j < e.size() && (std::isdigit(static_cast<unsigned char>(e[j])) || e[j] == '.')) ++j;
        if (j < e.size() && (e[j] == 'e' || e[j] == 'E')) {
          ++j;
          if (j < e.size() && (e[j] == '+' || e[j] == '-')) ++j;
          while (j < e.size() && std::isdigit(static_cast<unsigned char>(e[j]))) ++j;
        }
      }
      out += e.substr(i, j - i);
    }
    i = j;
  }
  return out;
}

/// Identifiers of an expression (to tell constants from functions of x, y).
std::set<std::string> identifiers(const std::string& e) {
  std::set<std::string> ids;
  map_identifiers(e, [&](const std::string& w) {
    ids.insert(w);
    return w;
  });
  return ids;
}

}  // namespace

struct Expression::Impl {
  std::string key, text;
  mu::Parser parser;
  double x = 0, y = 0, z = 0;  // muParser reads the variables through these addresses
  bool constant = false;
  bool three_d = false;
  double value = 0;

  std::string prefix() const { return key.rfind("--", 0) == 0 ? key : "Problem/" + key; }
};

Expression::Expression() = default;
Expression::~Expression() = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;

Expression::Expression(const std::string& key, const std::string& text,
                       const std::map<std::string, double>& constants,
                       const Definitions* definitions, int dimension)
    : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.key = key;
  d.text = detail::trim(text);
  COADAPT_CHECK(!d.text.empty(), d.prefix(), ": the expression is empty");
  try {
    auto& p = d.parser;
    p.DefineVar("x", &d.x);
    p.DefineVar("y", &d.y);
    d.three_d = dimension == 3;
    if (d.three_d) p.DefineVar("z", &d.z);
    for (const auto& [name, value] : constants) p.DefineConst(name, value);
    p.DefineFun("if", mu_if, true);
    p.DefineFun("int", mu_int, true);
    p.DefineFun("ceil", mu_ceil, true);
    p.DefineFun("floor", mu_floor, true);
    p.DefineFun("cot", mu_cot, true);
    p.DefineFun("csc", mu_csc, true);
    p.DefineFun("sec", mu_sec, true);
    p.DefineFun("log", mu_log, true);
    p.DefineFun("pow", mu_pow, true);
    p.DefineFun("erfc", mu_erfc, true);
    p.DefineOprt("|", mu_or, 1);
    p.DefineOprt("&", mu_and, 2);
    const std::string parsed = definitions ? definitions->expand(d.text) : d.text;
    p.SetExpr(parsed);
    const auto ids = identifiers(parsed);
    d.constant = !ids.count("x") && !ids.count("y") && !(dimension == 3 && ids.count("z"));
    // Evaluate once: undefined names and type errors surface here.
    d.x = d.y = d.z = 0.5;
    d.value = p.Eval();
  } catch (const mu::Parser::exception_type& e) {
    throw InputError(detail::concat(d.prefix(), ": cannot parse '", d.text, "': ", e.GetMsg()));
  }
  if (d.constant)
    COADAPT_CHECK(std::isfinite(d.value), d.prefix(), ": '", d.text, "' evaluates to ", d.value);
}

bool Expression::constant() const { return impl_->constant; }
const std::string& Expression::text() const { return impl_->text; }

double Expression::operator()(const Point2& p) const { return at({p[0], p[1], 0.0}); }

double Expression::at(const std::array<double, 3>& p) const {
  auto& d = *impl_;
  if (d.constant) return d.value;
  d.x = p[0];
  d.y = p[1];
  d.z = p[2];
  const double v = d.parser.Eval();
  if (!std::isfinite(v)) {
    // A 2D expression's point is named in two coordinates.
    const std::string at = d.three_d ? detail::concat("(", p[0], ", ", p[1], ", ", p[2], ")")
                                     : detail::concat("(", p[0], ", ", p[1], ")");
    throw InputError(detail::concat(d.prefix(), ": '", d.text, "' evaluates to ",
                                    std::isnan(v) ? "NaN" : (v > 0 ? "+inf" : "-inf"), " at ", at));
  }
  return v;
}

std::map<std::string, double> parse_constants(const std::string& text) {
  std::map<std::string, double> constants{{"pi", M_PI}, {"Pi", M_PI}};
  if (detail::trim(text).empty()) return constants;
  for (const auto& item : detail::split(text, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    COADAPT_CHECK(eq != std::string::npos, "Problem/constants: '", item,
                  "' is not of the form name=value");
    const std::string name = detail::trim(item.substr(0, eq));
    const std::string value = detail::trim(item.substr(eq + 1));
    COADAPT_CHECK(
        !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_'),
        "Problem/constants: '", name, "' is not a valid name");
    COADAPT_CHECK(name != "x" && name != "y" && name != "z", "Problem/constants: '", name,
                  "' is a coordinate, not a constant");
    // A constant may be an expression of the constants before it.
    const Expression e("constants", value, constants);
    COADAPT_CHECK(e.constant(), "Problem/constants: ", name, " = '", value, "' depends on x or y");
    constants[name] = e({0, 0});
  }
  return constants;
}

namespace {

/// `text` split at the commas outside parentheses.
std::vector<std::string> split_top_level(const std::string& text) {
  std::vector<std::string> parts(1);
  int depth = 0;
  for (const char c : text) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == ',' && depth == 0)
      parts.emplace_back();
    else
      parts.back() += c;
  }
  return parts;
}

bool is_identifier_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

}  // namespace

Definitions::Definitions(const std::string& text, const std::map<std::string, double>& constants,
                         const std::string& key, int dimension) {
  if (detail::trim(text).empty()) return;
  for (const std::string& raw : split_top_level(text)) {
    const std::string item = detail::trim(raw);
    if (item.empty()) continue;
    std::size_t n = 0;
    while (n < item.size() && is_identifier_char(item[n])) ++n;
    const std::string name = item.substr(0, n);
    std::size_t eq = n;
    while (eq < item.size() && (item[eq] == ' ' || item[eq] == '\t')) ++eq;
    COADAPT_CHECK(!name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                      eq < item.size() && item[eq] == '=' &&
                      (eq + 1 >= item.size() || item[eq + 1] != '='),
                  key, ": '", item, "' is not of the form name = expression");
    COADAPT_CHECK(name != "x" && name != "y" && name != "z", key, ": '", name, "' is a coordinate");
    COADAPT_CHECK(!constants.count(name), key, ": '", name, "' is a constant already");
    for (const auto& earlier : names_)
      COADAPT_CHECK(earlier != name, key, ": '", name, "' is defined twice");
    const std::string expansion = "(" + expand(detail::trim(item.substr(eq + 1))) + ")";
    const Expression check(
        key.rfind("--", 0) == 0 ? key : key.substr(key.find('/') + 1) + " " + name, expansion,
        constants, nullptr, dimension);
    names_.push_back(name);
    expansions_.push_back(expansion);
  }
}

std::string Definitions::expand(const std::string& e) const {
  if (names_.empty()) return e;
  return map_identifiers(e, [&](const std::string& word) {
    const auto it = std::find(names_.begin(), names_.end(), word);
    return it == names_.end() ? word : expansions_[it - names_.begin()];
  });
}

ExpressionList::ExpressionList(const std::string& text, int n, const std::string& what,
                               const std::string& constants, int dimension) {
  const auto c = parse_constants(constants);
  const auto parts = detail::split(text, ';');
  COADAPT_CHECK(static_cast<int>(parts.size()) == n, what, ": expected ", n,
                " expressions separated by ';', found ", parts.size(), " in '", text, "'");
  for (const auto& part : parts) e_.emplace_back(what, part, c, nullptr, dimension);
}
ExpressionList::~ExpressionList() = default;
ExpressionList::ExpressionList(ExpressionList&&) noexcept = default;

std::vector<double> ExpressionList::at(const std::array<double, 3>& p) const {
  std::vector<double> out;
  out.reserve(e_.size());
  for (const auto& e : e_) out.push_back(e.at(p));
  return out;
}

std::vector<double> ExpressionList::operator()(const Point2& p) const {
  std::vector<double> out;
  out.reserve(e_.size());
  for (const auto& e : e_) out.push_back(e(p));
  return out;
}

}  // namespace coadapt
