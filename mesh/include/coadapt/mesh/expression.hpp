#pragma once
/// \file expression.hpp
/// Expressions of x and y in muParser syntax, the language of problem files
/// and of `--metric-expr`/`--size-expr`. Besides muParser's own functions
/// (sin … atan2, exp, log = ln, sqrt, abs, min, max, `a ? b : c`) they have
/// deal.II FunctionParser's additions: if(c, a, b), int, ceil, floor, cot,
/// csc, sec, pow, erfc. Evaluation is not thread-safe.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coadapt/mesh/mesh.hpp"

namespace coadapt {

class Definitions;

/// One scalar expression of x, y; a constant one is evaluated once.
class Expression {
 public:
  Expression();
  /// \param key names the expression in messages ("--…" as given, else "Problem/key").
  /// \throws InputError for an empty or unparsable expression, naming the key.
  /// With `definitions`, their names are expanded before parsing (messages
  /// show the text as given).
  /// `dimension` 3 adds the variable z (3D expressions).
  Expression(const std::string& key, const std::string& text,
             const std::map<std::string, double>& constants,
             const Definitions* definitions = nullptr, int dimension = 2);
  ~Expression();
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;

  bool valid() const { return impl_ != nullptr; }
  /// True when the expression uses neither x nor y.
  bool constant() const;
  const std::string& text() const;
  /// The value at p. \throws InputError naming the expression and the point
  /// when it is NaN or infinite.
  double operator()(const Point2& p) const;
  /// The value at a point of space (z is 0 for a 2D expression).
  double at(const std::array<double, 3>& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "name=value, ..." (each value an expression of pi and the names before
/// it) as a map that also holds pi and Pi.
std::map<std::string, double> parse_constants(const std::string& text);

/// Named sub-expressions of x and y, "name = expression, name = expression"
/// (a comma inside parentheses belongs to its expression; each may use the
/// names before it), substituted into other expressions in parentheses.
class Definitions {
 public:
  Definitions() = default;
  /// \throws InputError naming `key` for a malformed item, a name that is
  /// taken (x, y, z, a constant, an earlier definition) or an expression
  /// that does not parse.
  /// `dimension` 3: the expressions may use z.
  Definitions(const std::string& text, const std::map<std::string, double>& constants,
              const std::string& key = "Problem/definitions", int dimension = 2);
  /// `expression` with every definition's name replaced by its expansion.
  std::string expand(const std::string& expression) const;
  bool empty() const { return names_.empty(); }

 private:
  std::vector<std::string> names_, expansions_;
};

/// A list of expressions separated by ';' (e.g. `--metric-expr "m11; m12; m22"`),
/// evaluated together.
class ExpressionList {
 public:
  /// \param text the expressions; \param n_expressions how many there must be;
  /// \param what names them in messages; \param constants "name=value, ...".
  /// \throws InputError for a wrong count or an expression that does not parse.
  ExpressionList(const std::string& text, int n_expressions, const std::string& what,
                 const std::string& constants = "", int dimension = 2);
  ~ExpressionList();
  ExpressionList(ExpressionList&&) noexcept;
  /// The values at p. \throws InputError naming the expression and the point
  /// when a value is NaN or infinite.
  std::vector<double> operator()(const Point2& p) const;
  std::vector<double> at(const std::array<double, 3>& p) const;

 private:
  std::vector<Expression> e_;
};

namespace detail {
/// `s` without leading and trailing white space.
std::string trim(const std::string& s);
/// `s` split at `sep`, each part trimmed (a trailing separator gives an empty last part).
std::vector<std::string> split(const std::string& s, char sep);
}  // namespace detail

}  // namespace coadapt
