#pragma once
// Whitespace tokenizer with line numbers for the text formats (medit, Triangle).
// Private to coadapt::mesh.

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "coadapt/mesh/error.hpp"

namespace coadapt::detail {

class TokenReader {
public:
  /// Opens `path`; `#` starts a comment to the end of the line.
  explicit TokenReader(const std::string& path) : path_(path) {
    std::ifstream in(path);
    COADAPT_CHECK(in.good(), path, ": cannot open file for reading");
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      std::istringstream ls(line);
      std::string tok;
      while (ls >> tok) tokens_.push_back({tok, number});
    }
    last_line_ = number;
  }

  bool done() const { return pos_ >= tokens_.size(); }
  /// Tokens not read yet (bounds a section's claimed count before allocating).
  std::size_t remaining() const { return tokens_.size() - pos_; }
  int line() const { return done() ? last_line_ : tokens_[pos_].line; }
  const std::string& path() const { return path_; }

  /// Location prefix for messages: "file:line: ".
  std::string where() const { return concat(path_, ":", line(), ": "); }

  const std::string& peek() const {
    COADAPT_CHECK(!done(), where(), "unexpected end of file");
    return tokens_[pos_].text;
  }
  std::string next(const char* what) {
    COADAPT_CHECK(!done(), where(), "unexpected end of file, expected ", what);
    return tokens_[pos_++].text;
  }
  long long next_int(const char* what) {
    const int l = line();
    const std::string t = next(what);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(t.c_str(), &end, 10);
    COADAPT_CHECK(end && *end == '\0' && errno == 0, path_, ":", l, ": expected an integer (",
                  what, "), found '", t, "'");
    return v;
  }
  double next_double(const char* what) {
    const int l = line();
    const std::string t = next(what);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &end);
    COADAPT_CHECK(end && *end == '\0' && errno != ERANGE, path_, ":", l,
                  ": expected a number (", what, "), found '", t, "'");
    COADAPT_CHECK(std::isfinite(v), path_, ":", l, ": ", what, " is not finite ('", t, "')");
    return v;
  }
  /// Next integer checked to lie in [lo, hi].
  long long next_int_in(const char* what, long long lo, long long hi) {
    const int l = line();
    const long long v = next_int(what);
    COADAPT_CHECK(v >= lo && v <= hi, path_, ":", l, ": ", what, " = ", v, " outside [", lo,
                  ", ", hi, "]");
    return v;
  }
  /// Next integer that fits an `int` (markers, references).
  int next_int32(const char* what) {
    return static_cast<int>(next_int_in(what, -2147483647LL - 1, 2147483647LL));
  }
  /// Next number that is an integer fitting an `int` (Triangle writes
  /// regional attributes as floating-point numbers).
  int next_integral_double(const char* what) {
    const int l = line();
    const double v = next_double(what);
    COADAPT_CHECK(v == std::floor(v) && std::abs(v) <= 2147483647.0, path_, ":", l, ": ", what, " ", v,
                  " is not an integer of at most 2^31 - 1 in size");
    return static_cast<int>(v);
  }
  /// Skips the rest of the current line's tokens (used for optional columns).
  void skip_line(int line_number) {
    while (!done() && tokens_[pos_].line == line_number) ++pos_;
  }

private:
  struct Token {
    std::string text;
    int line;
  };
  std::string path_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  int last_line_ = 0;
};

}  // namespace coadapt::detail
