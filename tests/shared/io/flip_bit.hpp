#pragma once
// Damage for the checksum tests (docs/reliability.md): one flipped bit in a value a file
// stores, found without guessing at HDF5's layout.
//
// - A dataset's bytes: h5::File writes every non-empty dataset chunked, so HDF5 itself
//   says where a chunk starts in the file (H5Dget_chunk_info_by_coord) and how many
//   bytes it has on disk (the data, then Fletcher32's 4 bytes). Asking HDF5 keeps the
//   test right whatever the file's metadata layout.
// - An attribute's bytes: HDF5 has no call giving where an attribute's value lies (it
//   sits inside an object header), so the test writes a value that is distinctive,
//   looks for its exact bytes in the file, and requires exactly one match: a second
//   match would make the flip ambiguous and fails the test instead of guessing.
#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fdem::testing {

// File offset and on-disk size of the first chunk of `dataset`; {0, 0} (and a test
// failure) if it is not chunked.
inline std::pair<std::uint64_t, std::uint64_t> first_chunk(const std::filesystem::path& file,
                                                           const std::string& dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = f < 0 ? H5I_INVALID_HID : H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  std::pair<std::uint64_t, std::uint64_t> out{0, 0};
  if (d >= 0) {
    const hsize_t origin[H5S_MAX_RANK] = {};
    unsigned mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(d, origin, &mask, &addr, &size) >= 0 && addr != HADDR_UNDEF)
      out = {addr, size};
    H5Dclose(d);
  }
  if (f >= 0) H5Fclose(f);
  EXPECT_GT(out.second, 0u) << file << ": " << dataset << " has no chunk";
  return out;
}

// Offset of the one occurrence of `bytes` in the file; a test failure (and 0) unless
// there is exactly one.
inline std::uint64_t unique_offset(const std::filesystem::path& file, const std::string& bytes) {
  std::ifstream is(file, std::ios::binary);
  const std::string all{std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>()};
  const std::size_t first = all.find(bytes);
  EXPECT_NE(first, std::string::npos) << file << ": the value's bytes are not in the file";
  if (first == std::string::npos) return 0;
  EXPECT_EQ(all.find(bytes, first + 1), std::string::npos)
      << file << ": the value's bytes occur more than once";
  return first;
}

inline std::string bytes_of(double v) {
  std::string s(sizeof v, '\0');
  std::memcpy(s.data(), &v, sizeof v);
  return s;
}

// Flips bit `bit` (0 = least significant) of the byte at `offset`.
inline void flip_bit(const std::filesystem::path& file, std::uint64_t offset, int bit) {
  std::fstream io(file, std::ios::binary | std::ios::in | std::ios::out);
  io.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  io.get(c);
  c = static_cast<char>(static_cast<unsigned char>(c) ^ (1u << bit));
  io.seekp(static_cast<std::streamoff>(offset));
  io.put(c);
  ASSERT_TRUE(io.good()) << file << ": cannot flip a bit at byte " << offset;
}

} // namespace fdem::testing
