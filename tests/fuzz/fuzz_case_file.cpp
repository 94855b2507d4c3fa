// libFuzzer target for the solver's case-file reader: the YAML parser of
// shared/config/parameters.hpp over the declarations of solver/run/case_file.hpp
// (yaml-cpp itself is the Debian shared library, not instrumented).
//
// Input: YAML text; after a NUL byte, `--set` overrides, one per line. A case
// that parses must come back unchanged through to_yaml (parameters.hpp
// promises the stored text reads back to the same values).

#include "shared/config/parameters.hpp"
#include "solver/run/case_file.hpp"
#include "tests/fuzz/fuzz_input.hpp"

#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string_view yaml = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string_view::npos) {
    std::string_view rest = input.substr(nul + 1);
    while (!rest.empty()) {
      const std::size_t eol = rest.find('\n');
      overrides.emplace_back(rest.substr(0, eol));
      rest = eol == std::string_view::npos ? std::string_view() : rest.substr(eol + 1);
    }
  }
  fdem::fuzz::expect_value_or_input_error([&] {
    const auto c = fdem::parse_case_text<fdem::CaseFile>(yaml, "fuzz.yaml", overrides);
    const std::string stored = fdem::to_yaml(c);
    std::string again;
    try {
      again = fdem::to_yaml(fdem::parse_case_text<fdem::CaseFile>(stored, "stored"));
    } catch (const fdem::InputError& e) {
      fdem::fuzz::finding("the stored case does not read back", e.what());
    }
    if (again != stored) fdem::fuzz::finding("the stored case reads back different", stored);
  });
  return 0;
}
