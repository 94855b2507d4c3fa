#pragma once
// Helpers shared by the I/O tests: scratch paths, raw file bytes, and checking
// that an expression throws a given exception whose message says enough.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

namespace fdem::testing {

namespace fs = std::filesystem;

// A fresh (emptied) scratch directory per test.
inline fs::path scratch_dir(const std::string& test) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / "test_io" / test;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream os(file, std::ios::binary | std::ios::trunc);
  os.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_bytes(const fs::path& file) {
  std::ifstream is(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
}

// Names of the files in dir (no recursion).
inline std::vector<std::string> listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Runs f, expects an exception of type E; returns its message ("" and a test
// failure otherwise).
template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "unexpected exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception thrown";
  return {};
}

inline bool python_available() {
  return fs::exists("/usr/bin/python3");
}

} // namespace fdem::testing

// The message contains every one of the given substrings.
#define EXPECT_MESSAGE_HAS(msg, ...)                                                               \
  do {                                                                                             \
    const std::string fdem_msg_ = (msg);                                                           \
    for (const std::string& fdem_part_ : std::initializer_list<std::string>{__VA_ARGS__})          \
      EXPECT_NE(fdem_msg_.find(fdem_part_), std::string::npos)                                     \
          << "message: " << fdem_msg_ << "\nmissing: " << fdem_part_;                              \
  } while (0)
