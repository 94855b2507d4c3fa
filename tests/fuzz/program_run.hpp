#pragma once
// Running one of the programs as a user would (a shell command line) and what it said:
// the exit code, stderr's lines and the wall time. FDEM_LOG_LEVEL=error, so that an error
// line is all stderr holds.
#include "scratch_files.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fdem::test {

struct Outcome {
  int exit_code = -1;
  std::vector<std::string> lines; // of stderr
  double seconds = 0;
  std::string text() const {
    std::string t;
    for (const auto& l : lines) t += l + "\n";
    return t;
  }
};

// `before` is shell text run first in the same shell ("ulimit -f 300; ").
inline Outcome run(const std::string& program, const std::string& args, const std::string& env = "",
                   const std::string& before = "") {
  const std::filesystem::path err = scratch("stderr.txt");
  const std::string cmd = before + "FDEM_LOG_LEVEL=error " + env + " " + program + " " + args +
                          " > /dev/null 2> " + err.string();
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system(cmd.c_str());
  Outcome o;
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::istringstream in(read_bytes(err));
  for (std::string line; std::getline(in, line);) o.lines.push_back(line);
  return o;
}

// Exit 2 and exactly one stderr line, "<program>: error: ..." containing
// every one of `needles`.
inline void expect_refused(const Outcome& o, const std::string& program,
                           const std::vector<std::string>& needles, const std::string& what) {
  EXPECT_EQ(o.exit_code, 2) << what << "\n" << o.text();
  ASSERT_EQ(o.lines.size(), 1u) << what << ": expected one line on stderr, got\n" << o.text();
  const std::string& line = o.lines.front();
  EXPECT_EQ(line.rfind(std::filesystem::path(program).filename().string() + ": error: ", 0), 0u)
      << what << ": " << line;
  for (const std::string& n : needles)
    EXPECT_NE(line.find(n), std::string::npos) << what << ": no '" << n << "' in: " << line;
}

} // namespace fdem::test
