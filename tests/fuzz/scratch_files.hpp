#pragma once
// What the malformed-input tests share: whether ASan is on (some HDF5 bugs are skipped
// under it), and scratch files, one directory per test (CTest runs the tests of a file
// in parallel), named after its suite and test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

// GCC says __SANITIZE_ADDRESS__, clang __has_feature(address_sanitizer).
#if defined(__SANITIZE_ADDRESS__)
#define FDEM_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FDEM_UNDER_ASAN 1
#endif
#endif
#ifndef FDEM_UNDER_ASAN
#define FDEM_UNDER_ASAN 0
#endif

namespace fdem::test {

inline std::filesystem::path scratch(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir =
      std::filesystem::path(FDEM_TEST_TMP) / info->test_suite_name() / info->name();
  std::filesystem::create_directories(dir);
  return dir / name;
}

inline std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream is(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}

inline std::filesystem::path write_bytes(const std::string& name, const std::string& bytes) {
  const std::filesystem::path file = scratch(name);
  std::ofstream os(file, std::ios::binary | std::ios::trunc);
  os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return file;
}

} // namespace fdem::test
