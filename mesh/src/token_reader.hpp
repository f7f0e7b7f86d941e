#pragma once
// Whitespace tokenizer with line numbers for the text formats (medit, Triangle).
// Private to coadapt::mesh.

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "coadapt/common/error.hpp"

namespace coadapt::detail {

class TokenReader {
 public:
  /// Reads `path` whole; `#` starts a comment to the end of the line.
  /// Tokens are views into that buffer: no allocation per token.
  explicit TokenReader(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    COADAPT_CHECK(in.good(), path, ": cannot open file for reading");
    // A regular file in one read of its size: a string stream's growth
    // copies the buffer several times over. Anything else (a pipe) is read
    // to its end.
    std::error_code ec;
    const bool regular = std::filesystem::is_regular_file(path, ec);
    const auto size = regular ? std::filesystem::file_size(path, ec) : 0;
    if (regular && !ec) {
      data_.resize(static_cast<std::size_t>(size));
      in.read(data_.data(), static_cast<std::streamsize>(size));
      COADAPT_CHECK(in.gcount() == static_cast<std::streamsize>(size), path, ": read ", in.gcount(),
                    " of its ", size, " bytes");
    } else {
      std::ostringstream all;
      all << in.rdbuf();
      data_ = std::move(all).str();
    }
    tokens_.reserve(count_tokens());
    int line = 1;
    const char* p = data_.data();
    const char* const end = p + data_.size();
    while (p < end) {
      const char c = *p;
      if (c == '\n') {
        ++line, ++p;
      } else if (c == '#') {
        while (p < end && *p != '\n') ++p;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f') {
        ++p;
      } else {
        const char* b = p;
        while (p < end && !is_space(*p) && *p != '#') ++p;
        tokens_.push_back(
            {static_cast<std::size_t>(b - data_.data()), static_cast<std::size_t>(p - b), line});
      }
    }
    // The line count of std::getline: a final newline ends the last line.
    last_line_ = data_.empty() ? 0 : (data_.back() == '\n' ? line - 1 : line);
  }

  bool done() const { return pos_ >= tokens_.size(); }
  /// Tokens not read yet (bounds a section's claimed count before allocating).
  std::size_t remaining() const { return tokens_.size() - pos_; }
  int line() const { return done() ? last_line_ : tokens_[pos_].line; }
  const std::string& path() const { return path_; }

  /// Location prefix for messages: "file:line: ".
  std::string where() const { return concat(path_, ":", line(), ": "); }

  std::string peek() const {
    COADAPT_CHECK(!done(), where(), "unexpected end of file");
    return std::string(view(tokens_[pos_]));
  }
  std::string next(const char* what) {
    COADAPT_CHECK(!done(), where(), "unexpected end of file, expected ", what);
    return std::string(view(tokens_[pos_++]));
  }
  long long next_int(const char* what) {
    COADAPT_CHECK(!done(), where(), "unexpected end of file, expected ", what);
    const Token& tok = tokens_[pos_++];
    const std::string_view t = view(tok);
    long long v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec == std::errc() && r.ptr == t.data() + t.size()) return v;
    // Forms from_chars does not take ("+3"): the C library decides.
    const std::string text(t);
    char* e = nullptr;
    errno = 0;
    v = std::strtoll(text.c_str(), &e, 10);
    COADAPT_CHECK(e == text.c_str() + text.size() && errno == 0, path_, ":", tok.line,
                  ": expected an integer (", what, "), found '", text, "'");
    return v;
  }
  double next_double(const char* what) {
    COADAPT_CHECK(!done(), where(), "unexpected end of file, expected ", what);
    const Token& tok = tokens_[pos_++];
    const std::string_view t = view(tok);
    double v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (!(r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(v) &&
          (v == 0 || std::abs(v) >= std::numeric_limits<double>::min()))) {
      // Forms from_chars does not take ("+1.5", hexadecimal) and every
      // error: the C library decides, as it always did.
      const std::string text(t);
      char* e = nullptr;
      errno = 0;
      v = std::strtod(text.c_str(), &e);
      COADAPT_CHECK(e == text.c_str() + text.size() && errno != ERANGE, path_, ":", tok.line,
                    ": expected a number (", what, "), found '", text, "'");
      COADAPT_CHECK(std::isfinite(v), path_, ":", tok.line, ": ", what, " is not finite ('", text,
                    "')");
    }
    return v;
  }
  /// Next integer checked to lie in [lo, hi].
  long long next_int_in(const char* what, long long lo, long long hi) {
    const int l = line();
    const long long v = next_int(what);
    COADAPT_CHECK(v >= lo && v <= hi, path_, ":", l, ": ", what, " = ", v, " outside [", lo, ", ",
                  hi, "]");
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
    COADAPT_CHECK(v == std::floor(v) && std::abs(v) <= 2147483647.0, path_, ":", l, ": ", what, " ",
                  v, " is not an integer of at most 2^31 - 1 in size");
    return static_cast<int>(v);
  }
  /// Skips the rest of the current line's tokens (used for optional columns).
  void skip_line(int line_number) {
    while (!done() && tokens_[pos_].line == line_number) ++pos_;
  }

 private:
  /// The tokens the constructor's scan will find, to allocate them once.
  std::size_t count_tokens() const {
    std::size_t n = 0;
    bool in_token = false, comment = false;
    for (const char c : data_) {
      if (c == '\n') {
        comment = false, in_token = false;
      } else if (comment) {
      } else if (c == '#') {
        comment = true, in_token = false;
      } else if (is_space(c)) {
        in_token = false;
      } else if (!in_token) {
        in_token = true, ++n;
      }
    }
    return n;
  }
  struct Token {
    std::size_t begin, length;
    int line;
  };
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }
  std::string_view view(const Token& t) const {
    return std::string_view(data_).substr(t.begin, t.length);
  }
  std::string path_;
  std::string data_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  int last_line_ = 0;
};

}  // namespace coadapt::detail
