// Expressions (expression.hpp): muParser with deal.II FunctionParser's
// additions, so that problem files keep their meaning.
#include <gtest/gtest.h>

#include <cmath>

#include "coadapt/common/error.hpp"
#include "coadapt/mesh/expression.hpp"

using namespace coadapt;

namespace {
double at(const std::string& text, double x, double y) {
  return ExpressionList(text, 1, "--test", "a=2, b=a*3")({x, y})[0];
}
}  // namespace

TEST(Expression, DealIiFunctionsAndConstants) {
  EXPECT_DOUBLE_EQ(at("if(x > 0.5, 1, 2)", 0.7, 0), 1);
  EXPECT_DOUBLE_EQ(at("if(x > 0.5, 1, 2)", 0.3, 0), 2);
  EXPECT_DOUBLE_EQ(at("x < 0.5 ? 3 : 4", 0.3, 0), 3);
  EXPECT_DOUBLE_EQ(at("log(x)", std::exp(2.0), 0), 2) << "log is the natural logarithm";
  EXPECT_DOUBLE_EQ(at("pow(x, 3)", 2, 0), 8);
  EXPECT_DOUBLE_EQ(at("int(x) + floor(y) + ceil(y)", 2.6, 1.2), 3 + 1 + 2);
  EXPECT_DOUBLE_EQ(at("(x > 1) | (y > 1)", 0, 2), 1);
  EXPECT_DOUBLE_EQ(at("(x > 1) & (y > 1)", 0, 2), 0);
  EXPECT_NEAR(at("erfc(x) + sec(0) + csc(pi/2) + cot(pi/4)", 0, 0), 4, 1e-15);
  EXPECT_DOUBLE_EQ(at("b + a + atan2(y, x)", 1, 0), 8);
  EXPECT_NEAR(at("pi + Pi", 0, 0), 2 * M_PI, 1e-15);
  // Rounding halves away from zero, in double: values beyond an int's range
  // (found by fuzz_problem as "982&6e85", undefined as a cast) stay defined.
  EXPECT_DOUBLE_EQ(at("int(x)", -2.5, 0), -3);
  EXPECT_DOUBLE_EQ(at("int(x)", 0.49, 0), 0);
  EXPECT_DOUBLE_EQ(at("982 & 6e85", 0, 0), 1);
  EXPECT_DOUBLE_EQ(at("int(x)", 6e85, 0), 6e85);
  EXPECT_DOUBLE_EQ(at("if(x, 1, 2)", -1e300, 0), 1);
  EXPECT_DOUBLE_EQ(at("(x) | 0", 0.4, 0), 0);
}

TEST(Expression, FaultsNameTheExpressionAndThePoint) {
  try {
    at("sqrt(x - 2)", 1, 0.5);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--test: 'sqrt(x - 2)' evaluates to NaN at (1, 0.5)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(at("sin(x", 0, 0), InputError);
  EXPECT_THROW(at("foo * x", 0, 0), InputError);
  EXPECT_THROW(ExpressionList("1; 2", 3, "--test"), InputError);
  EXPECT_THROW(parse_constants("k = x + 1"), InputError);
}

// Named sub-expressions: expanded in parentheses, each may use the ones
// before it, commas inside parentheses belong to the expression.
TEST(Expression, DefinitionsExpandInParentheses) {
  const auto constants = parse_constants("k=2");
  const Definitions defs(
      "r = sqrt(x^2+y^2), th = atan2(y, x) < 0 ? atan2(y, x)+2*pi : atan2(y, x), u = r^k*th",
      constants);
  EXPECT_EQ(defs.expand("2*r"), "2*(sqrt(x^2+y^2))");
  EXPECT_EQ(defs.expand("r1 + 1e-3 + r"), "r1 + 1e-3 + (sqrt(x^2+y^2))")
      << "whole names only; numbers untouched";
  const Expression e("exact solution", "u + 1", constants, &defs);
  EXPECT_NEAR(e({0, -2}), 4 * 1.5 * M_PI + 1, 1e-12);  // r = 2, th = 3π/2
  EXPECT_FALSE(e.constant());
  EXPECT_EQ(e.text(), "u + 1") << "messages show the text as given";
  EXPECT_THROW(Definitions("r sqrt(x)", constants), InputError);
  EXPECT_THROW(Definitions("x = 1", constants), InputError);
  EXPECT_THROW(Definitions("k = x", constants), InputError);
  EXPECT_THROW(Definitions("r = x, r = y", constants), InputError);
  EXPECT_THROW(Definitions("r = sin(x", constants), InputError);
}
