// Problem files (deal.II ParameterHandler syntax, muParser expressions,
// domain specifications) and expression evaluation: a file that parses has
// expressions that evaluate to numbers or throw a located InputError.
#include <cmath>

#include "coadapt/solver/parameters.hpp"
#include "coadapt/solver/problem.hpp"
#include "fuzz_util.hpp"

using namespace coadapt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_clean([&] {
    const ProblemFile f = parse_problem_text(text, "fuzz.prm");
    const Problem p(f.problem);
    if (p.dimension() == 3) {
      for (const Point3 x : {Point3{0.25, 0.5, 0.75}, Point3{0, 0, 0}, Point3{1, 1, 1}}) {
        (void)p.rhs(x);
        (void)p.diffusion(x);
        if (p.has_exact_solution()) (void)p.exact_gradient(x);
      }
      return;
    }
    for (const Point2 x : {Point2{0.25, 0.5}, Point2{0, 0}, Point2{1, 1}}) {
      (void)p.rhs(x);
      (void)p.diffusion(x);
    }
  });
  // The same bytes as one expression list of x, y.
  fuzz::expect_clean([&] {
    const ExpressionList e(text, 1, "fuzz expression");
    for (const Point2 x : {Point2{0.25, 0.5}, Point2{-1, 3}})
      fuzz::require(std::isfinite(e(x)[0]), "value is finite");
  });
  return 0;
}
