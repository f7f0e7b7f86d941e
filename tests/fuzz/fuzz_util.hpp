#pragma once
// Shared by the libFuzzer targets: the readers take file names, so each input
// goes to a private temporary file; coadapt's own errors (InputError,
// NumericalError) are the expected answer to a bad input, anything else
// (another exception, a crash, a sanitizer report, a hang) is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "coadapt/common/error.hpp"

namespace coadapt::fuzz {

/// Writes the input to /dev/shm (or /tmp) as `coadapt-fuzz-PID.EXT`, returns the path.
inline std::string input_file(const std::uint8_t* data, std::size_t size, const char* ext) {
  static const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  const std::string path = dir + "/coadapt-fuzz-" + std::to_string(::getpid()) + ext;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `f`; coadapt's input and numerical errors are fine, an internal
/// error (a broken invariant) aborts so that libFuzzer records the input.
template <typename F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  } catch (const NumericalError&) {
  } catch (const InternalError& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    std::abort();
  }
}

/// Aborts with a message when `ok` is false (a property of a valid result).
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "property violated: %s\n", what);
    std::abort();
  }
}

}  // namespace coadapt::fuzz
