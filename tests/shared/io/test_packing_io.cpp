// The packing file (shared/io/packing.hpp): a bit-exact round trip, and read_packing
// refusing each kind of broken file with one InputError that names the file
// and the dataset or attribute at fault.

#include "shared/io/h5.hpp"
#include "shared/io/packing.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"
#include "tests/shared/io/flip_bit.hpp"
#include "tests/shared/io/io_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <set>

namespace fdem {
namespace {

using namespace fdem::testing;

// A small but complete packing: particles on a jittered grid inside the unit
// cube, bonds between grid neighbours (i < j, each once), the cube as shell.
Packing sample_packing() {
  Packing p;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02), radius(0.08, 0.12);
  const int k = 4;
  const Index n = k * k * k;
  p.position.resize(n, 3);
  p.radius.resize(n);
  p.on_boundary.resize(std::size_t(n));
  std::vector<std::array<Index, 2>> pairs;
  auto id = [&](int x, int y, int z) { return Index((z * k + y) * k + x); };
  for (int z = 0; z < k; ++z)
    for (int y = 0; y < k; ++y)
      for (int x = 0; x < k; ++x) {
        const Index i = id(x, y, z);
        p.position.row(i) = Vec3((x + 0.5) / k + jitter(rng), (y + 0.5) / k + jitter(rng),
                                 (z + 0.5) / k + jitter(rng));
        p.radius[i] = radius(rng);
        const bool edge = x == 0 || y == 0 || z == 0 || x == k - 1 || y == k - 1 || z == k - 1;
        p.on_boundary[std::size_t(i)] = edge ? 1 : 0;
        if (x + 1 < k) pairs.push_back({i, id(x + 1, y, z)});
        if (y + 1 < k) pairs.push_back({i, id(x, y + 1, z)});
        if (z + 1 < k) pairs.push_back({i, id(x, y, z + 1)});
      }
  p.pairs.resize(Index(pairs.size()), 2);
  for (std::size_t b = 0; b < pairs.size(); ++b) p.pairs.row(Index(b)) << pairs[b][0], pairs[b][1];

  p.shell.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v) p.shell.vertices.row(v) = Vec3(v & 1, (v >> 1) & 1, (v >> 2) & 1);
  p.shell.triangles.resize(12, 3);
  p.shell.triangles << 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 2,
      3, 0, 3, 1, 4, 5, 7, 4, 7, 6;

  p.meta.seed = std::numeric_limits<std::uint64_t>::max() - 5; // beyond int64
  p.meta.radius_mean = 0.1;
  p.meta.radius_spread = 0.2;
  p.meta.volume_fraction = 0.61;
  p.meta.coordination_mean = 2.0 * double(pairs.size()) / double(n);
  p.meta.version = "0.1.0-test";
  p.meta.config = "shell: cube.stl\nradius_mean: 0.1\n# \"quoted\" and ünïcödé\n";
  p.meta.quality = {{"overlap_max", 1e-4}, {"fabric_anisotropy", 0.031}};
  return p;
}

template <class A, class B>
bool same_bits(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  return a.size() == 0 ||
         std::memcmp(a.data(), b.data(), std::size_t(a.size()) * sizeof(*a.data())) == 0;
}

TEST(PackingFile, RoundTripIsBitExact) {
  const fs::path dir = scratch_dir("packing_roundtrip");
  const Packing p = sample_packing();
  write_packing(dir / "pack.h5", p);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"pack.h5"}); // no temporary left
  const Packing q = read_packing(dir / "pack.h5");

  EXPECT_TRUE(same_bits(q.position, p.position));
  EXPECT_TRUE(same_bits(q.radius, p.radius));
  EXPECT_EQ(q.on_boundary, p.on_boundary);
  EXPECT_TRUE(same_bits(q.pairs, p.pairs));
  EXPECT_TRUE(same_bits(q.shell.vertices, p.shell.vertices));
  EXPECT_TRUE(same_bits(q.shell.triangles, p.shell.triangles));
  EXPECT_EQ(q.meta.seed, p.meta.seed);
  EXPECT_EQ(q.meta.radius_mean, p.meta.radius_mean);
  EXPECT_EQ(q.meta.radius_spread, p.meta.radius_spread);
  EXPECT_EQ(q.meta.volume_fraction, p.meta.volume_fraction);
  EXPECT_EQ(q.meta.coordination_mean, p.meta.coordination_mean);
  EXPECT_EQ(q.meta.version, p.meta.version);
  EXPECT_EQ(q.meta.config, p.meta.config);
  EXPECT_EQ(q.meta.quality, p.meta.quality);
}

TEST(PackingFile, LayoutIsTheDocumentedOne) {
  const fs::path file = scratch_dir("packing_layout") / "pack.h5";
  const Packing p = sample_packing();
  write_packing(file, p);
  const h5::File f = h5::File::open_read(file);
  const Index n = p.num_particles(), m = p.num_bonds();
  EXPECT_EQ(f.shape("/particles/position"), (std::vector<Index>{n, 3}));
  EXPECT_EQ(f.shape("/particles/radius"), (std::vector<Index>{n}));
  EXPECT_EQ(f.shape("/particles/on_boundary"), (std::vector<Index>{n}));
  EXPECT_EQ(f.element_type("/particles/on_boundary").bytes, 1u);
  EXPECT_EQ(f.shape("/bonds/pairs"), (std::vector<Index>{m, 2}));
  EXPECT_EQ(f.element_type("/bonds/pairs").bytes, 8u);
  EXPECT_EQ(f.element_class("/bonds/pairs"), h5::ElementClass::integer);
  EXPECT_EQ(f.shape("/shell/vertices"), (std::vector<Index>{8, 3}));
  EXPECT_EQ(f.shape("/shell/triangles"), (std::vector<Index>{12, 3}));
  EXPECT_EQ(f.element_type("/particles/position").bytes, 8u);
  for (const char* a : {"seed", "radius_mean", "radius_spread", "volume_fraction",
                        "coordination_mean", "version", "config", "overlap_max"})
    EXPECT_TRUE(f.has_attribute("/", a)) << a;
}

TEST(PackingFile, EmptyPackingRoundTrips) {
  const fs::path file = scratch_dir("packing_empty") / "pack.h5";
  Packing p;
  p.meta.version = "v";
  write_packing(file, p);
  const Packing q = read_packing(file);
  EXPECT_EQ(q.num_particles(), 0);
  EXPECT_EQ(q.num_bonds(), 0);
  EXPECT_EQ(q.shell.triangles.rows(), 0);
  EXPECT_EQ(q.meta.version, "v");
}

TEST(PackingFile, WriterRefusesInconsistentPackingAndKeepsOldFile) {
  const fs::path dir = scratch_dir("packing_bad_write");
  const Packing good = sample_packing();
  write_packing(dir / "pack.h5", good);
  const std::string before = read_bytes(dir / "pack.h5");

  Packing short_radius = good;
  short_radius.radius.conservativeResize(good.num_particles() - 1);
  EXPECT_MESSAGE_HAS(
      message_of<RuntimeError>([&] { write_packing(dir / "pack.h5", short_radius); }),
      "/particles/radius");
  Packing collision = good;
  collision.meta.quality["seed"] = 1.0;
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { write_packing(dir / "pack.h5", collision); }),
                     "seed", "reserved");
  EXPECT_EQ(read_bytes(dir / "pack.h5"), before);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"pack.h5"});
}

TEST(PackingFile, MissingTextAndTruncatedFilesAreInputErrors) {
  const fs::path dir = scratch_dir("packing_bad_files");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(dir / "none.h5"); }), "none.h5",
                     "no such file");
  write_bytes(dir / "text.h5", "particles:\n  - [0, 0, 0]\n");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(dir / "text.h5"); }), "text.h5",
                     "not an HDF5 file");
  write_packing(dir / "good.h5", sample_packing());
  const std::string bytes = read_bytes(dir / "good.h5");
  write_bytes(dir / "cut.h5", bytes.substr(0, bytes.size() * 2 / 3));
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(dir / "cut.h5"); }), "cut.h5",
                     "truncated");
}

// Writes a good packing, applies `damage` through the raw HDF5 helpers, and
// returns read_packing's message. The root is sealed again afterwards: these are
// files written wrongly, whose checksums agree with what they hold, so the checks
// behind the checksums are what refuses them.
std::string message_after(const std::string& test, const std::function<void(h5::File&)>& damage,
                          fs::path* file_out = nullptr) {
  const fs::path file = scratch_dir(test) / "pack.h5";
  write_packing(file, sample_packing());
  {
    h5::File f = h5::File::open_rw(file);
    damage(f);
    f.seal_attributes("/");
    f.close();
  }
  if (file_out) *file_out = file;
  return message_of<InputError>([&] { read_packing(file); });
}

TEST(PackingFile, ReaderNamesTheBrokenDataset) {
  const Packing p = sample_packing();
  const Index n = p.num_particles();
  fs::path file;

  std::string msg = message_after(
      "pk_missing", [](h5::File& f) { f.remove("/bonds/pairs"); }, &file);
  EXPECT_EQ(msg, file.string() + ": dataset /bonds/pairs is missing");

  msg = message_after(
      "pk_shape", [&](h5::File& f) { f.write("/bonds/pairs", MatX3i::Zero(10, 3)); }, &file);
  EXPECT_EQ(msg, file.string() + ": dataset /bonds/pairs has shape (10,3), expected (M,2)");

  msg = message_after("pk_radius_len", [&](h5::File& f) {
    f.write("/particles/radius", Eigen::VectorXd::Constant(n - 1, 0.1));
  });
  EXPECT_MESSAGE_HAS(msg, "/particles/radius", "shape (" + std::to_string(n - 1) + ")",
                     "(N=" + std::to_string(n) + ")");

  msg = message_after("pk_flags_len", [&](h5::File& f) {
    f.write("/particles/on_boundary", std::span<const std::uint8_t>(std::vector<std::uint8_t>(3)));
  });
  EXPECT_MESSAGE_HAS(msg, "/particles/on_boundary", "(N=" + std::to_string(n) + ")");

  msg = message_after("pk_float_pairs",
                      [&](h5::File& f) { f.write("/bonds/pairs", p.pairs.cast<double>().eval()); });
  EXPECT_MESSAGE_HAS(msg, "/bonds/pairs", "floating-point", "expected integer");

  msg = message_after("pk_tri_cols",
                      [&](h5::File& f) { f.write("/shell/triangles", MatX2i::Zero(12, 2)); });
  EXPECT_MESSAGE_HAS(msg, "/shell/triangles", "(12,2)", "(T,3)");
}

TEST(PackingFile, ReaderChecksIndicesAndValues) {
  const Packing p = sample_packing();
  const Index n = p.num_particles();

  MatX2i out_of_range = p.pairs;
  out_of_range(4, 1) = n; // one past the last particle
  std::string msg =
      message_after("pk_bond_range", [&](h5::File& f) { f.write("/bonds/pairs", out_of_range); });
  EXPECT_MESSAGE_HAS(msg, "pack.h5", "/bonds/pairs row 4", std::to_string(n),
                     "0 <= i < j < N=" + std::to_string(n));

  MatX2i negative = p.pairs;
  negative(2, 0) = -1;
  msg = message_after("pk_bond_negative", [&](h5::File& f) { f.write("/bonds/pairs", negative); });
  EXPECT_MESSAGE_HAS(msg, "/bonds/pairs row 2", "(-1, ");

  MatX2i unordered = p.pairs;
  std::swap(unordered(0, 0), unordered(0, 1));
  msg = message_after("pk_bond_order", [&](h5::File& f) { f.write("/bonds/pairs", unordered); });
  EXPECT_MESSAGE_HAS(msg, "/bonds/pairs row 0", "i < j");

  MatX2i repeated = p.pairs;
  repeated.row(7) = repeated.row(3);
  msg = message_after("pk_bond_twice", [&](h5::File& f) { f.write("/bonds/pairs", repeated); });
  EXPECT_MESSAGE_HAS(msg, "/bonds/pairs rows 3 and 7", "once");

  Eigen::VectorXd radius = p.radius;
  radius[5] = -0.1;
  msg = message_after("pk_radius_neg", [&](h5::File& f) { f.write("/particles/radius", radius); });
  EXPECT_MESSAGE_HAS(msg, "pack.h5", "/particles/radius", "-0.1", "particle 5", "> 0");

  radius = p.radius;
  radius[6] = 0.0;
  msg = message_after("pk_radius_zero", [&](h5::File& f) { f.write("/particles/radius", radius); });
  EXPECT_MESSAGE_HAS(msg, "/particles/radius", "particle 6");

  MatX3d position = p.position;
  position(9, 1) = std::numeric_limits<double>::quiet_NaN();
  msg = message_after("pk_pos_nan", [&](h5::File& f) { f.write("/particles/position", position); });
  EXPECT_MESSAGE_HAS(msg, "/particles/position row 9", "not finite");

  std::vector<std::uint8_t> flags = p.on_boundary;
  flags[3] = 2;
  msg = message_after("pk_flag_two", [&](h5::File& f) {
    f.write("/particles/on_boundary", std::span<const std::uint8_t>(flags));
  });
  EXPECT_MESSAGE_HAS(msg, "/particles/on_boundary", "particle 3", "0 or 1");

  MatX3i triangles = p.shell.triangles;
  triangles(11, 2) = 8;
  msg = message_after("pk_tri_range", [&](h5::File& f) { f.write("/shell/triangles", triangles); });
  EXPECT_MESSAGE_HAS(msg, "/shell/triangles row 11", "V=8");
}

TEST(PackingFile, ReaderChecksAttributes) {
  fs::path file;
  std::string msg = message_after(
      "pk_attr_missing", [](h5::File& f) { f.remove_attribute("/", "seed"); }, &file);
  EXPECT_EQ(msg, file.string() + ": attribute seed of / is missing");

  msg = message_after("pk_attr_type",
                      [](h5::File& f) { f.write_attribute("/", "radius_mean", "0.1"); });
  EXPECT_MESSAGE_HAS(msg, "attribute radius_mean of /", "string type", "floating-point");

  msg = message_after("pk_attr_config", [](h5::File& f) { f.write_attribute("/", "config", 1.0); });
  EXPECT_MESSAGE_HAS(msg, "attribute config of /", "expected string");
}

TEST(PackingFile, FlippedBitInADatasetIsRefusedNamingIt) {
  const fs::path dir = scratch_dir("packing_flip_dataset");
  write_packing(dir / "good.h5", sample_packing());
  const std::string good = read_bytes(dir / "good.h5");
  // (dataset, byte within its data, bit): a radius's low mantissa bit, a bond index's
  // low bit, the top exponent bit of a shell vertex coordinate, a boundary flag.
  const struct {
    const char* dataset;
    std::uint64_t byte;
    int bit;
  } flips[] = {{"/particles/radius", 8 * 11, 0},
               {"/bonds/pairs", 8 * 9, 1},
               {"/shell/vertices", 8 * 4 + 7, 6},
               {"/particles/on_boundary", 13, 0}};
  int k = 0;
  for (const auto& flip : flips) {
    const fs::path file = dir / ("flipped_" + std::to_string(k++) + ".h5");
    write_bytes(file, good);
    const auto [at, size] = first_chunk(file, flip.dataset);
    ASSERT_LT(flip.byte, size) << flip.dataset;
    flip_bit(file, at + flip.byte, flip.bit);
    const std::string msg = message_of<InputError>([&] { read_packing(file); });
    EXPECT_EQ(msg,
              file.string() + ": dataset " + flip.dataset +
                  " fails its checksum (the file was changed or damaged after it was written)");
  }
  // The Fletcher32 sum itself, in the chunk's last 4 bytes.
  const fs::path file = dir / "flipped_sum.h5";
  write_bytes(file, good);
  const auto [at, size] = first_chunk(file, "/particles/position");
  flip_bit(file, at + size - 2, 3);
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(file); }),
                     "dataset /particles/position fails its checksum");
}

TEST(PackingFile, FlippedBitInAnAttributeIsRefusedNamingIt) {
  const fs::path dir = scratch_dir("packing_flip_attribute");
  Packing p = sample_packing();
  p.meta.volume_fraction = 0.6180339887; // distinctive bytes, found once in the file
  p.meta.version = "0.1.0-flip-me";
  write_packing(dir / "good.h5", p);
  const std::string good = read_bytes(dir / "good.h5");

  fs::path file = dir / "fraction.h5";
  write_bytes(file, good);
  flip_bit(file, unique_offset(file, bytes_of(p.meta.volume_fraction)) + 2, 5);
  EXPECT_EQ(message_of<InputError>([&] { read_packing(file); }),
            file.string() + ": attribute volume_fraction of / fails its checksum (the file was "
                            "changed or damaged after it was written)");

  file = dir / "version.h5";
  write_bytes(file, good);
  flip_bit(file, unique_offset(file, "flip-me") + 4, 0); // "-" → ","
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(file); }), "version.h5",
                     "attribute version of / fails its checksum");
}

TEST(PackingFile, PackingWithoutChecksumsReadsWithAWarning) {
  // As a cooker from before the checksums wrote it: contiguous datasets, no seal.
  const fs::path file = scratch_dir("packing_legacy") / "old.h5";
  const Packing p = sample_packing();
  {
    H5::H5File raw(file.string(), H5F_ACC_TRUNC);
    const auto put = [&](const char* name, const auto& m, const H5::PredType& type,
                         const H5::PredType& mem) {
      const hsize_t dims[2] = {hsize_t(m.rows()), hsize_t(m.cols())};
      raw.createDataSet(name, type, H5::DataSpace(m.cols() == 1 ? 1 : 2, dims))
          .write(m.data(), mem);
    };
    for (const char* g : {"/particles", "/bonds", "/shell"}) raw.createGroup(g);
    put("/particles/position", p.position, H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE);
    put("/particles/radius", p.radius, H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE);
    const Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>> flags(
        p.on_boundary.data(), Index(p.on_boundary.size()));
    put("/particles/on_boundary", flags, H5::PredType::STD_U8LE, H5::PredType::NATIVE_UINT8);
    put("/bonds/pairs", p.pairs, H5::PredType::STD_I64LE, H5::PredType::NATIVE_INT64);
    put("/shell/vertices", p.shell.vertices, H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE);
    put("/shell/triangles", p.shell.triangles, H5::PredType::STD_I64LE, H5::PredType::NATIVE_INT64);
    raw.close();
    h5::File f = h5::File::open_rw(file);
    f.write_attribute("/", "seed", p.meta.seed);
    for (const char* a : {"radius_mean", "radius_spread", "volume_fraction", "coordination_mean"})
      f.write_attribute("/", a, 0.5);
    f.write_attribute("/", "version", "0.0.9");
    f.write_attribute("/", "config", "");
    f.close();
  }
  ASSERT_FALSE(h5::File::open_read(file).has_checksum("/particles/position"));
  log::Capture capture(log::Level::warn);
  const Packing q = read_packing(file);
  EXPECT_TRUE(same_bits(q.position, p.position));
  EXPECT_MESSAGE_HAS(capture.text(), "old.h5", "without checksums", "cannot be checked");

  // A sealed packing promises checksums throughout: a dataset without one was put
  // there by something else.
  const fs::path sealed = scratch_dir("packing_sealed_plain") / "pack.h5";
  write_packing(sealed, p);
  {
    h5::File f = h5::File::open_rw(sealed);
    f.remove("/particles/radius");
    f.close();
    H5::H5File raw(sealed.string(), H5F_ACC_RDWR);
    const hsize_t n = hsize_t(p.radius.size());
    raw.createDataSet("/particles/radius", H5::PredType::IEEE_F64LE, H5::DataSpace(1, &n))
        .write(p.radius.data(), H5::PredType::NATIVE_DOUBLE);
  }
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { read_packing(sealed); }),
                     "dataset /particles/radius carries no checksum");
}

} // namespace
} // namespace fdem
