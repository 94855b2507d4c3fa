#include "shared/io/h5_heap_check.hpp"

#include "shared/util/error.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string_view>
#include <vector>

namespace fdem::h5 {

namespace {

constexpr std::string_view kSignature = "\x89HDF\r\n\x1a\n";
constexpr std::string_view kCollection = "GCOL";
constexpr std::uint64_t kMinCollection = 4096; // H5HG_MINSIZE

std::uint64_t little_endian(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int k = bytes - 1; k >= 0; --k) v = (v << 8) | p[k];
  return v;
}

// "Size of Lengths" of the superblock (bytes of a length field), 8 when the
// superblock cannot be found: then HDF5 will refuse the file anyway.
int length_size(std::ifstream& in, std::uint64_t file_size) {
  // The superblock is at 0 or after a user block of 512, 1024, 2048, ... bytes.
  for (std::uint64_t at = 0; at + 16 <= file_size; at = at == 0 ? 512 : 2 * at) {
    std::array<char, 16> head{};
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(head.data(), head.size())) break;
    if (std::string_view(head.data(), 8) != kSignature) continue;
    const int version = static_cast<unsigned char>(head[8]);
    const int bytes = static_cast<unsigned char>(version < 2 ? head[14] : head[10]);
    return bytes == 2 || bytes == 4 || bytes == 8 ? bytes : 8;
  }
  return 8;
}

// Walks the collection at `offset` (its signature already seen) as HDF5's
// H5HG__cache_heap_deserialize does; returns what is wrong, or "".
std::string collection_problem(std::ifstream& in, std::uint64_t offset, std::uint64_t file_size,
                               int length_bytes) {
  const std::uint64_t header =
      8 + std::uint64_t(length_bytes); // signature, version, reserved, size
  if (offset + header > file_size) return {};
  std::vector<unsigned char> head(header);
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset));
  if (!in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(header)))
    return {};
  if (head[4] != 1 || head[5] != 0 || head[6] != 0 || head[7] != 0) return {}; // not a collection
  const std::uint64_t size = little_endian(head.data() + 8, length_bytes);
  if (size < kMinCollection || size > file_size - offset) return {};

  std::vector<unsigned char> heap(size);
  in.seekg(static_cast<std::streamoff>(offset));
  if (!in.read(reinterpret_cast<char*>(heap.data()), static_cast<std::streamsize>(size))) return {};
  const std::uint64_t object_header =
      8 + std::uint64_t(length_bytes); // index, refs, reserved, size
  for (std::uint64_t p = header; p < size;) {
    if (p + object_header > size) break; // too small for an object: free space
    const unsigned index = static_cast<unsigned>(little_endian(heap.data() + p, 2));
    const std::uint64_t object = little_endian(heap.data() + p + 8, length_bytes);
    // Object 0 is the free space, its size counting its own header; the
    // others are padded to a multiple of 8.
    if (index == 0 && object == 0)
      return cat("the free-space object at byte ", offset + p, " has size 0");
    const std::uint64_t need = object > size ? object
                               : index == 0  ? object
                                             : object_header + (object + 7) / 8 * 8;
    if (need > size - p)
      return cat("object ", index, " at byte ", offset + p, " claims ", object,
                 " bytes, but the collection (", size, " bytes) has ", size - p, " left");
    p += need;
  }
  return {};
}

} // namespace

void check_global_heaps(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return; // the caller reports a file it cannot open
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  if (end <= 0) return;
  const auto file_size = static_cast<std::uint64_t>(end);
  const int length_bytes = length_size(in, file_size);

  // Signatures by blocks, each block overlapping the last by 3 bytes so that
  // none is split; the scan reads at disk speed.
  constexpr std::size_t block = 1 << 20;
  std::vector<char> buffer(block + kCollection.size() - 1);
  std::vector<std::uint64_t> found;
  std::size_t carried = 0;
  std::uint64_t base = 0; // file offset of buffer[0]
  std::ifstream scan(file, std::ios::binary);
  while (scan) {
    scan.read(buffer.data() + carried, static_cast<std::streamsize>(block));
    const std::size_t have = carried + static_cast<std::size_t>(scan.gcount());
    if (have < kCollection.size()) break;
    const std::string_view text(buffer.data(), have);
    for (std::size_t at = text.find(kCollection); at != std::string_view::npos;
         at = text.find(kCollection, at + 1))
      found.push_back(base + at);
    carried = kCollection.size() - 1;
    std::memmove(buffer.data(), buffer.data() + have - carried, carried);
    base += have - carried;
  }
  for (const std::uint64_t offset : found)
    if (const std::string problem = collection_problem(in, offset, file_size, length_bytes);
        !problem.empty())
      throw_input(file.string(), ": corrupt HDF5 global heap at byte ", offset, ": ", problem);
}

} // namespace fdem::h5
