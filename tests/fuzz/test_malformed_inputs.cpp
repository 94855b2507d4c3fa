// Every reader against malformed input: a reader returns a valid
// object or throws InputError naming the file, nothing else (no other
// exception, no crash, no unbounded allocation).
//
// - Regressions: every file under tests/fuzz/regressions/<reader>/ (inputs a
//   fuzzer once broke a reader with; the file name's extension picks the shell
//   format) must give a value or an InputError.
// - Seeds: every file of tests/fuzz/corpus/<target>/ is valid and must read.
// - Hand-made: truncated files, wrong counts, NaN coordinates, negative and
//   huge sizes, binary garbage, empty files and wrong magic, per reader; each
//   must be refused with an InputError whose message names the file.

#include "shared/config/parameters.hpp"
#include "shared/io/calibration_cache.hpp"
#include "shared/io/packing.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/mesh/shell.hpp"
#include "shared/util/error.hpp"
#include "solver/run/case_file.hpp"
#include "solver/run/checkpoint.hpp"

#include "scratch_files.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace fdem {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzz = FDEM_FUZZ_DIR;

using fdem::test::read_bytes;
using fdem::test::scratch;
using fdem::test::write_bytes;

// A regression named *hdf5_bug* trips a memory bug inside HDF5 1.10.8 that our
// code cannot prevent: a malloc of more than the machine has (a normal build
// gets NULL, HDF5 fails cleanly) or a read of memory HDF5 has freed (a normal
// build reads stale bytes; our checks then refuse the file). A normal build
// must still give an InputError; AddressSanitizer aborts on both, so
// sanitizer builds skip them.
bool skipped_here(const fs::path& file) {
#if FDEM_UNDER_ASAN
  return file.filename().string().find("hdf5_bug") != std::string::npos;
#else
  (void)file;
  return false;
#endif
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string().front() != '.' &&
        !skipped_here(e.path()))
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// The reader of each regression folder, on a file with the right extension.
using Reader = std::function<void(const fs::path&)>;

void read_case(const fs::path& file) {
  // As the case-file fuzzer: YAML, then after a NUL byte `--set` overrides.
  const std::string bytes = read_bytes(file);
  const std::size_t nul = bytes.find('\0');
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::string rest = bytes.substr(nul + 1);
    for (std::size_t start = 0; start < rest.size();) {
      const std::size_t eol = rest.find('\n', start);
      overrides.push_back(rest.substr(start, eol - start));
      if (eol == std::string::npos) break;
      start = eol + 1;
    }
  }
  (void)parse_case_text<CaseFile>(bytes.substr(0, nul), file.string(), overrides);
}

const Reader kReadShell = [](const fs::path& f) { (void)read_shell(f); };
const Reader kReadGmsh = [](const fs::path& f) { (void)read_gmsh(f); };
const Reader kReadPacking = [](const fs::path& f) { (void)read_packing(f); };
const Reader kReadCase = read_case;
// As the cache fuzzer: open, then every entry.
const Reader kReadCache = [](const fs::path& f) {
  const CalibrationCache cache = CalibrationCache::open(f);
  for (const std::string& key : cache.keys()) (void)cache.find(key);
};
const Reader kReadCheckpoint = [](const fs::path& f) { (void)read_checkpoint(f); };

// Copies `file` to a scratch file with `extension` (regression files keep the
// libFuzzer name, crash-<sha1>, plus the extension the reader needs).
fs::path with_extension(const fs::path& file, const std::string& extension) {
  if (file.extension() == extension) return file;
  return write_bytes("input" + extension, read_bytes(file));
}

// "" if `read` returned or threw InputError, else what went wrong.
std::string contract_violation(const Reader& read, const fs::path& file) {
  try {
    read(file);
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    return cat("a ", typeid(e).name(), " escaped: ", e.what());
  } catch (...) {
    return "a non-standard exception escaped";
  }
  return {};
}

// The InputError's message, or a test failure.
std::string refusal(const Reader& read, const fs::path& file) {
  try {
    read(file);
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << file << ": expected InputError, got " << typeid(e).name() << ": " << e.what();
    return {};
  }
  ADD_FAILURE() << file << ": read without an error: " << read_bytes(file).substr(0, 200);
  return {};
}

// Refused, in one line that starts with the file name.
void expect_refused(const Reader& read, const fs::path& file, const std::string& why) {
  const std::string msg = refusal(read, file);
  if (msg.empty()) return;
  EXPECT_EQ(msg.rfind(file.string(), 0), 0u)
      << why << ": the message does not name the file: " << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << why << ": more than one line: " << msg;
}

std::string garbage(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

// ---- regression files and seeds ----------------------------------------

struct Folder {
  const char* name;
  Reader read;
  const char* extension; // given to files that have none of the reader's
};

void check_regressions(const Folder& folder) {
  const auto files = files_in(kFuzz / "regressions" / folder.name);
  for (const fs::path& f : files) {
    // A shell regression's extension says which format it was found with.
    const std::string ext = f.extension().string();
    const bool own = std::string(folder.name) == "shell"
                         ? (ext == ".stl" || ext == ".obj" || ext == ".off")
                         : ext == folder.extension;
    const fs::path input = own ? f : with_extension(f, folder.extension);
    EXPECT_EQ(contract_violation(folder.read, input), "") << f;
  }
  ::testing::Test::RecordProperty(cat("regressions_", folder.name), static_cast<int>(files.size()));
}

TEST(FuzzRegressions, ShellFiles) {
  check_regressions({"shell", kReadShell, ".stl"});
}
TEST(FuzzRegressions, GmshFiles) {
  check_regressions({"gmsh", kReadGmsh, ".msh"});
}
TEST(FuzzRegressions, CaseFiles) {
  check_regressions({"case_file", kReadCase, ".yaml"});
}
TEST(FuzzRegressions, PackingFiles) {
  check_regressions({"packing", kReadPacking, ".h5"});
}
TEST(FuzzRegressions, CalibrationCacheFiles) {
  check_regressions({"calibration_cache", kReadCache, ".h5"});
}
TEST(FuzzRegressions, CheckpointFiles) {
  check_regressions({"checkpoint", kReadCheckpoint, ".h5"});
}

TEST(FuzzSeeds, EverySeedIsValid) {
  const std::pair<const char*, Reader> targets[] = {
      {"fuzz_shell_stl", kReadShell},         {"fuzz_shell_obj", kReadShell},
      {"fuzz_shell_off", kReadShell},         {"fuzz_gmsh", kReadGmsh},
      {"fuzz_case_file", kReadCase},          {"fuzz_packing", kReadPacking},
      {"fuzz_calibration_cache", kReadCache}, {"fuzz_checkpoint", kReadCheckpoint}};
  for (const auto& [target, read] : targets) {
    const auto seeds = files_in(kFuzz / "corpus" / target);
    EXPECT_FALSE(seeds.empty()) << target;
    for (const fs::path& seed : seeds) EXPECT_NO_THROW(read(seed)) << seed;
  }
}

// ---- shells --------------------------------------------------------------

std::string binary_stl(std::uint32_t declared, std::uint32_t stored, float nan_at = 0) {
  std::string s(80, ' ');
  s.append(reinterpret_cast<const char*>(&declared), 4);
  const float tet[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (std::uint32_t f = 0; f < stored; ++f) {
    float record[12] = {};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) record[3 + 3 * k + d] = tet[faces[f % 4][k]][d];
    if (nan_at != 0 && f == 1) record[4] = nan_at;
    s.append(reinterpret_cast<const char*>(record), sizeof record);
    s.append(2, '\0');
  }
  return s;
}

const char* kTetObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
const char* kTetOff =
    "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

TEST(MalformedShell, ValidTetrahedraRead) {
  // The baselines the malformed variants below are made from.
  EXPECT_NO_THROW(read_shell(write_bytes("tet.stl", binary_stl(4, 4))));
  EXPECT_NO_THROW(read_shell(write_bytes("tet.obj", kTetObj)));
  EXPECT_NO_THROW(read_shell(write_bytes("tet.off", kTetOff)));
}

TEST(MalformedShell, Stl) {
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"truncated binary", binary_stl(4, 2)},
      {"huge declared count", binary_stl(0xffffffffu, 4)},
      {"count larger than the records", binary_stl(5, 4)},
      {"NaN coordinate", binary_stl(4, 4, std::numeric_limits<float>::quiet_NaN())},
      {"infinite coordinate", binary_stl(4, 4, std::numeric_limits<float>::infinity())},
      {"binary garbage", garbage(3000, 1)},
      {"short garbage", garbage(40, 2)},
      {"wrong magic (an OFF file)", kTetOff},
      {"ASCII, no facets", "solid x\nendsolid x\n"},
      {"ASCII, truncated facet", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n"},
      {"ASCII, NaN vertex",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 1 0 0\nvertex 0 1 "
       "0\nendloop\nendfacet\nendsolid x\n"},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases)
    expect_refused(kReadShell, write_bytes(cat("stl_", i++, ".stl"), bytes), why);
}

TEST(MalformedShell, Obj) {
  const std::string tet = kTetObj;
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"no faces", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
      {"face index past the vertices", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99\n"},
      {"face index 0", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"},
      {"negative index past the start", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -9\n"},
      {"huge index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n"},
      {"NaN coordinate", "v nan 0 0\n" + tet.substr(tet.find('\n') + 1)},
      {"overflowing coordinate", "v 1e400 0 0\n" + tet.substr(tet.find('\n') + 1)},
      {"quad face", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"},
      {"truncated", tet.substr(0, tet.size() - 9)},
      {"binary garbage", garbage(3000, 3)},
      {"wrong magic (a binary STL)", binary_stl(4, 4)},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases)
    expect_refused(kReadShell, write_bytes(cat("obj_", i++, ".obj"), bytes), why);
}

TEST(MalformedShell, Off) {
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"wrong magic", "OFX\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n"},
      {"header claims 1e12 vertices", "OFF\n1000000000000 4 0\n0 0 0\n"},
      {"header claims 1e12 faces", "OFF\n4 1000000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"},
      {"negative counts", "OFF\n-4 -4 0\n"},
      {"truncated vertices", "OFF\n4 4 0\n0 0 0\n1 0 0\n"},
      {"truncated faces", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n"},
      {"NaN coordinate",
       "OFF\n4 4 0\nnan 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"},
      {"face index past the vertices",
       "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 9\n"},
      {"face with a huge vertex count",
       "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1000000000 0 1 2\n"},
      {"binary OFF, truncated", "OFF BINARY\n\x00\x00\x00\x04"},
      {"binary garbage", garbage(3000, 4)},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases)
    expect_refused(kReadShell, write_bytes(cat("off_", i++, ".off"), bytes), why);
}

// ---- Gmsh ------------------------------------------------------------------

const std::string kTetMsh =
    "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 "
    "1\n$EndNodes\n$Elements\n1\n1 4 2 1 1 1 2 3 4\n$EndElements\n";

TEST(MalformedGmsh, ValidTetrahedronReads) {
  EXPECT_EQ(read_gmsh(write_bytes("tet.msh", kTetMsh)).num_elements(), 1);
}

TEST(MalformedGmsh, Msh) {
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    return s.replace(s.find(from), from.size(), to);
  };
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"wrong magic", replace(kTetMsh, "$MeshFormat", "$MashFormat")},
      {"a .geo script", "Point(1) = {0, 0, 0};\n"},
      {"unsupported version", replace(kTetMsh, "2.2 0 8", "3.0 0 8")},
      {"truncated", kTetMsh.substr(0, kTetMsh.size() / 2)},
      {"node count 1e12", replace(kTetMsh, "$Nodes\n4\n", "$Nodes\n1000000000000\n")},
      {"negative node count", replace(kTetMsh, "$Nodes\n4\n", "$Nodes\n-4\n")},
      {"NaN coordinate", replace(kTetMsh, "2 1 0 0", "2 nan 0 0")},
      {"element on a missing node", replace(kTetMsh, "1 2 3 4\n$End", "1 2 3 9\n$End")},
      {"inverted element", replace(kTetMsh, "1 2 3 4\n$End", "2 1 3 4\n$End")},
      {"no 3D element", replace(kTetMsh, "1 4 2 1 1 1 2 3 4", "1 2 2 1 1 1 2 3")},
      {"binary garbage", "$MeshFormat\n2.2 1 8\n" + garbage(3000, 5)},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases)
    expect_refused(kReadGmsh, write_bytes(cat("msh_", i++, ".msh"), bytes), why);
}

// ---- case files ------------------------------------------------------------

const std::string kCase =
    read_bytes(fs::path(FDEM_DATA_DIR) / "cases" / "small" / "01_coupled_bar_fe.yaml");

TEST(MalformedCaseFile, Yaml) {
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    return s.replace(s.find(from), from.size(), to);
  };
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"binary garbage", garbage(3000, 6)},
      {"not a mapping", "- 1\n- 2\n"},
      {"truncated", kCase.substr(0, kCase.find("time:"))},
      {"NaN value", replace(kCase, "young: 200e9", "young: .nan")},
      {"negative size", replace(kCase, "end_time: 1e-4", "end_time: -1e-4")},
      {"huge integer", replace(kCase, "frames: 4", "frames: 99999999999999999999999")},
      {"huge cell count", replace(kCase, "cells: [5, 5, 28]", "cells: [1e300, 5, 28]")},
      {"wrong count of a vector", replace(kCase, "cells: [5, 5, 28]", "cells: [5, 5]")},
      {"wrong type", replace(kCase, "density: 8000", "density: [8000]")},
      {"duplicate key", replace(kCase, "density: 8000", "density: 8000\n  density: 8000")},
      {"unterminated quote", replace(kCase, "title: coupled", "title: \"coupled")},
      {"tab indentation", replace(kCase, "  young: 200e9", "\tyoung: 200e9")},
      {"deep nesting", "title: " + std::string(20000, '[') + std::string(20000, ']') + "\n"},
      {"unclosed deep nesting", "title: " + std::string(100000, '{')},
      {"alias of an unknown anchor", replace(kCase, "density: 8000", "density: *nothing")},
      {"merge key", replace(kCase, "material:\n", "base: &b {young: 1}\nmaterial:\n  <<: *b\n")},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases) {
    const fs::path file = write_bytes(cat("case_", i++, ".yaml"), bytes);
    expect_refused([](const fs::path& f) { (void)parse_case_file<CaseFile>(f); }, file, why);
  }
}

// ---- packing files ---------------------------------------------------------

TEST(MalformedPacking, H5) {
  const fs::path seed = kFuzz / "corpus" / "fuzz_packing" / "packing_8.h5";
  const std::string valid = read_bytes(seed);
  ASSERT_GT(valid.size(), 1000u);
  std::string flipped = valid;
  for (std::size_t k = 200; k < flipped.size(); k += 97)
    flipped[k] = static_cast<char>(~flipped[k]);
  std::string zeroed = valid;
  std::fill(zeroed.begin() + 96, zeroed.begin() + 2048, '\0');
  const std::pair<const char*, std::string> cases[] = {
      {"empty", ""},
      {"wrong magic", "not an HDF5 file at all\n"},
      {"signature only", valid.substr(0, 8)},
      {"superblock only", valid.substr(0, 96)},
      {"truncated to half", valid.substr(0, valid.size() / 2)},
      {"truncated by one byte", valid.substr(0, valid.size() - 1)},
      {"bytes flipped", flipped},
      {"metadata zeroed", zeroed},
      {"signature then garbage", valid.substr(0, 8) + garbage(4000, 7)},
      {"binary garbage", garbage(4000, 8)},
  };
  int i = 0;
  for (const auto& [why, bytes] : cases)
    expect_refused(kReadPacking, write_bytes(cat("packing_", i++, ".h5"), bytes), why);
}

} // namespace
} // namespace fdem
