#pragma once
// What every libFuzzer target of this folder shares. The readers take file
// names, so each input is written to a scratch file first; the contract under
// test is that a reader either returns a valid object or throws InputError.
// Anything else (another exception, a crash, a sanitizer report, a hang, a
// huge allocation) is a finding: an escaping exception aborts, which libFuzzer
// records as a crash with the input that caused it.

#include "shared/util/error.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

namespace fdem::fuzz {

// One scratch file per process and extension (libFuzzer's fork and jobs modes
// run several processes at once).
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         const std::string& extension) {
  static const std::filesystem::path dir = [] {
    const auto d =
        std::filesystem::temp_directory_path() / ("fdem-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const std::filesystem::path file = dir / ("input" + extension);
  std::ofstream os(file, std::ios::binary | std::ios::trunc);
  os.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  os.close();
  if (!os) {
    std::fprintf(stderr, "fuzz: cannot write the scratch file %s\n", file.c_str());
    std::abort();
  }
  return file;
}

[[noreturn]] inline void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz: contract broken: %s: %s\n", what, detail.c_str());
  std::abort();
}

// Runs read(); an InputError is the reader saying no, which is fine.
template <class Read>
void expect_value_or_input_error(Read&& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    finding("an exception other than InputError escaped", e.what());
  } catch (...) {
    finding("a non-standard exception escaped", "(unknown type)");
  }
}

} // namespace fdem::fuzz
