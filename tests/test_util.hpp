#pragma once
// Helpers shared by the tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "coadapt/common/error.hpp"

namespace coadapt::test {

/// A fresh empty directory under the build tree's temp area, unique per test.
inline std::filesystem::path temp_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() / "coadapt-tests" /
             (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

inline std::string problems_dir() { return COADAPT_PROBLEMS_DIR; }

}  // namespace coadapt::test

/// Expects `stmt` to throw coadapt::InputError whose message contains `needle`.
#define EXPECT_INPUT_ERROR(stmt, needle)                                        \
  do {                                                                          \
    try {                                                                       \
      stmt;                                                                     \
      ADD_FAILURE() << "expected InputError containing '" << (needle) << "'";   \
    } catch (const ::coadapt::InputError& e) {                                  \
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)          \
          << "message: " << e.what() << "\n expected to contain: " << (needle); \
    }                                                                           \
  } while (false)
