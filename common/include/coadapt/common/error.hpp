#pragma once
/// \file error.hpp
/// The error types and checking macros shared by every coadapt layer.
///
/// Conventions (docs/design.md):
///  - `COADAPT_CHECK(cond, msg)` is always on. It throws `coadapt::InputError`
///    (bad user input: exit status 1) with a message that names the fault.
///  - `COADAPT_ASSERT(cond)` is for programming errors and compiles away in
///    release builds unless `COADAPT_DEBUG` is defined.
///  - Expected outcomes (a solver that did not converge) are status enums,
///    never exceptions; `NumericalError` is for failures that leave no usable
///    result.

#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace coadapt {

/// Base of every exception coadapt throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// Bad input: a file, a value, an expression. Driver exit status 1.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what) {}
};

/// A numerical failure without a usable result. Driver exit status 2.
class NumericalError : public Error {
 public:
  explicit NumericalError(const std::string& what) : Error(what) {}
};

/// A broken internal invariant (a bug). Driver exit status 3.
class InternalError : public Error {
 public:
  explicit InternalError(const std::string& what) : Error(what) {}
};

namespace detail {
/// Shortest of 6, 12 or 17 significant digits that reads back as `v`:
/// messages show 0.1 as "0.1", and still every bit of a value that needs it.
inline void put_shortest(std::ostream& os, double v) {
  for (const int digits : {6, 12, 17}) {
    std::ostringstream t;
    t.precision(digits);
    t << v;
    if (digits == 17 || std::stod(t.str()) == v) {
      os << t.str();
      return;
    }
  }
}
template <typename T>
void put(std::ostream& os, const T& v) {
  if constexpr (std::is_floating_point_v<T>)
    put_shortest(os, static_cast<double>(v));
  else
    os << v;
}
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  (put(os, args), ...);
  return os.str();
}
}  // namespace detail

}  // namespace coadapt

/// Always-on check of run-time input; throws coadapt::InputError.
/// Usage: COADAPT_CHECK(n > 0, "file ", name, ": vertex count ", n, " must be positive");
#define COADAPT_CHECK(cond, ...)                                                      \
  do {                                                                                \
    if (!(cond)) throw ::coadapt::InputError(::coadapt::detail::concat(__VA_ARGS__)); \
  } while (false)

/// Always-on check of an internal invariant; throws coadapt::InternalError.
#define COADAPT_VERIFY(cond, ...)                                                              \
  do {                                                                                         \
    if (!(cond))                                                                               \
      throw ::coadapt::InternalError(                                                          \
          ::coadapt::detail::concat(__FILE__, ":", __LINE__, ": ", #cond, ": ", __VA_ARGS__)); \
  } while (false)

#if defined(COADAPT_DEBUG)
#define COADAPT_ASSERT(cond) COADAPT_VERIFY(cond, "assertion failed")
#else
#define COADAPT_ASSERT(cond) ((void)0)
#endif
