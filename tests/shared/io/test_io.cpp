// HDF5 helpers and atomic writes: every dataset and attribute type round-trips
// bit for bit, readers convert what other writers produce (float32, int32,
// fixed-length strings), and each kind of bad file or bad dataset gives one
// InputError naming the file and what is wrong.

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "tests/shared/io/io_test_util.hpp"

#include <H5Cpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <unistd.h>

namespace fdem {
namespace {

using namespace fdem::testing;
using h5::File;

template <class T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <class A, class B>
bool bitwise_equal_matrix(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const auto x = a(i, j), y = b(i, j);
      if (std::memcmp(&x, &y, sizeof x) != 0) return false;
    }
  return true;
}

TEST(H5, VectorsRoundTripBitwise) {
  const fs::path file = scratch_dir("vectors") / "v.h5";
  const std::vector<double> d{0.0,
                              -0.0,
                              1.0 / 3.0,
                              -2.5e-310, // subnormal
                              std::numeric_limits<double>::max(),
                              std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::quiet_NaN()};
  const std::vector<std::int64_t> i{0, -1, std::numeric_limits<std::int64_t>::min(),
                                    std::numeric_limits<std::int64_t>::max(), 42};
  std::vector<std::uint8_t> u(256);
  for (int k = 0; k < 256; ++k) u[std::size_t(k)] = std::uint8_t(k);
  {
    File f = File::create(file);
    f.write("/a/doubles", std::span<const double>(d));
    f.write("/a/ints", std::span<const std::int64_t>(i));
    f.write("/b/bytes", std::span<const std::uint8_t>(u));
    f.write("/empty", std::span<const double>());
    f.close();
  }
  const File f = File::open_read(file);
  EXPECT_TRUE(bitwise_equal(f.read_vector<double>("/a/doubles"), d));
  EXPECT_TRUE(bitwise_equal(f.read_vector<std::int64_t>("/a/ints"), i));
  EXPECT_TRUE(bitwise_equal(f.read_vector<std::uint8_t>("/b/bytes"), u));
  EXPECT_TRUE(f.read_vector<double>("/empty").empty());
  EXPECT_EQ(f.shape("/a/doubles"), std::vector<Index>{Index(d.size())});
  EXPECT_EQ(f.element_class("/a/ints"), h5::ElementClass::integer);
  EXPECT_EQ(f.element_type("/b/bytes").bytes, 1u);
  EXPECT_FALSE(f.element_type("/b/bytes").is_signed);
}

TEST(H5, MatricesRoundTripRowMajorWhateverTheStorage) {
  const fs::path file = scratch_dir("matrices") / "m.h5";
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> real(-1e3, 1e3);
  MatX3d points(17, 3);
  for (Index r = 0; r < points.rows(); ++r)
    for (int c = 0; c < 3; ++c) points(r, c) = real(rng);
  MatX2i pairs(5, 2);
  pairs << 0, 1, 2, 3, 4, 5, 6, 7, std::numeric_limits<Index>::max(), -9;
  // Column-major in memory: the file must still hold it row by row.
  Eigen::MatrixXd colmajor(2, 3);
  colmajor << 1, 2, 3, 4, 5, 6;
  h5::RowMatrix<std::uint8_t> flags(3, 4);
  flags.setConstant(255);
  flags(1, 2) = 0;
  const Eigen::VectorXd column = Eigen::VectorXd::LinSpaced(6, 0.0, 1.0);
  {
    File f = File::create(file);
    f.write("/points", points);
    f.write("/pairs", pairs);
    f.write("/colmajor", colmajor);
    f.write("/flags", flags);
    f.write("/column", column);
    f.write("/none", MatX3d(0, 3));
    f.close();
  }
  const File f = File::open_read(file);
  EXPECT_TRUE(bitwise_equal_matrix(f.read_matrix<double>("/points", "N", 3), points));
  EXPECT_TRUE(bitwise_equal_matrix(f.read_matrix<std::int64_t>("/pairs", "M", 2), pairs));
  EXPECT_TRUE(bitwise_equal_matrix(f.read_matrix<double>("/colmajor", 2, 3), colmajor));
  const std::vector<double> flat = f.read_vector<double>("/column");
  EXPECT_EQ(f.shape("/column"), std::vector<Index>{6}); // an Eigen vector is 1-D
  EXPECT_TRUE(bitwise_equal_matrix(Eigen::Map<const Eigen::VectorXd>(flat.data(), 6), column));
  EXPECT_TRUE(bitwise_equal_matrix(f.read_matrix<std::uint8_t>("/flags", 3, 4), flags));
  EXPECT_EQ(f.read_matrix<double>("/none", "N", 3).rows(), 0);
  // Row-major on disk: reading the (2,3) matrix flat gives rows in order.
  const h5::RowMatrix<double> back = f.read_matrix<double>("/colmajor", 2, 3);
  EXPECT_EQ(std::vector<double>(back.data(), back.data() + 6),
            (std::vector<double>{1, 2, 3, 4, 5, 6}));
}

TEST(H5, AttributesRoundTrip) {
  const fs::path file = scratch_dir("attributes") / "a.h5";
  std::string big(100'000, 'x'); // beyond the 64 KiB limit of compact attribute storage
  big += "\n\"quoted\" ünïcödé \t end";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    File f = File::create(file);
    f.create_group("/g/h");
    f.write("/g/h/data", std::span<const double>(std::vector<double>{1, 2}));
    f.write_attribute("/", "pi", 3.141592653589793);
    f.write_attribute("/", "nan", nan);
    f.write_attribute("/", "i", std::numeric_limits<std::int64_t>::min());
    f.write_attribute("/", "u", std::numeric_limits<std::uint64_t>::max());
    f.write_attribute("/", "s", big);
    f.write_attribute("/", "empty", "");
    f.write_attribute("/g", "v", std::span<const double>(std::vector<double>{1.5, -2, 3}));
    f.write_attribute("/g/h/data", "on_dataset", "yes");
    f.write_attribute("/", "replaced", 1.0);
    f.write_attribute("/", "replaced", "now a string");
    f.close();
  }
  const File f = File::open_read(file);
  EXPECT_EQ(f.read_attribute_double("/", "pi"), 3.141592653589793);
  EXPECT_TRUE(std::isnan(f.read_attribute_double("/", "nan")));
  EXPECT_EQ(f.read_attribute_int64("/", "i"), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(f.read_attribute_uint64("/", "u"), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(f.read_attribute_string("/", "s"), big);
  EXPECT_EQ(f.read_attribute_string("/", "empty"), "");
  EXPECT_EQ(f.read_attribute_doubles("/g", "v", 3), (std::vector<double>{1.5, -2, 3}));
  EXPECT_EQ(f.read_attribute_string("/g/h/data", "on_dataset"), "yes");
  EXPECT_EQ(f.read_attribute_string("/", "replaced"), "now a string");
  EXPECT_EQ(f.attribute_names("/"),
            (std::vector<std::string>{"empty", "i", "nan", "pi", "replaced", "s", "u"}));
  EXPECT_TRUE(f.has_attribute("/", "pi"));
  EXPECT_FALSE(f.has_attribute("/", "e"));
  EXPECT_EQ(f.attribute_class("/", "s"), h5::ElementClass::string);
}

TEST(H5, GroupsAndExistence) {
  const fs::path file = scratch_dir("groups") / "g.h5";
  File f = File::create(file);
  f.create_group("/x/y/z");
  f.create_group("/x/y/z"); // idempotent
  f.write("/x/d", std::span<const double>(std::vector<double>{1}));
  f.write("/x/a", std::span<const double>(std::vector<double>{1}));
  EXPECT_TRUE(f.exists("/"));
  EXPECT_TRUE(f.exists("/x/y/z"));
  EXPECT_TRUE(f.exists("x/y/")); // normalised
  EXPECT_FALSE(f.exists("/x/nope/deeper"));
  EXPECT_FALSE(f.exists("/x/d/child")); // below a dataset
  EXPECT_TRUE(f.is_group("/x/y"));
  EXPECT_FALSE(f.is_group("/x/d"));
  EXPECT_TRUE(f.is_dataset("/x/d"));
  EXPECT_EQ(f.children("/x"), (std::vector<std::string>{"a", "d", "y"}));
  f.remove("/x/y");
  EXPECT_FALSE(f.exists("/x/y/z"));
  // Writing a dataset again replaces it, even with another shape.
  f.write("/x/d", MatX3d::Zero(4, 3));
  EXPECT_EQ(f.shape("/x/d"), (std::vector<Index>{4, 3}));
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { f.children("/x/d"); }), "g.h5", "/x/d",
                     "not a group");
}

// What other writers (h5py, C codes) produce: float32, int32, fixed-length
// strings, a signed seed. Our readers convert.
TEST(H5, ReadersConvertOtherTypes) {
  const fs::path file = scratch_dir("convert") / "c.h5";
  {
    H5::H5File raw(file.string(), H5F_ACC_TRUNC);
    const hsize_t dims[2] = {2, 3};
    const float f32[6] = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 5.5f};
    raw.createDataSet("f32", H5::PredType::IEEE_F32LE, H5::DataSpace(2, dims))
        .write(f32, H5::PredType::NATIVE_FLOAT);
    const std::int32_t i32[6] = {1, -2, 3, 4, 5, 6};
    raw.createDataSet("i32", H5::PredType::STD_I32LE, H5::DataSpace(2, dims))
        .write(i32, H5::PredType::NATIVE_INT32);
    const H5::StrType fixed(H5::PredType::C_S1, 8);
    raw.openGroup("/")
        .createAttribute("fixed", fixed, H5::DataSpace(H5S_SCALAR))
        .write(fixed, std::string("abc"));
    const std::int32_t seed = 12, negative = -3;
    raw.openGroup("/")
        .createAttribute("seed", H5::PredType::STD_I32LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT32, &seed);
    raw.openGroup("/")
        .createAttribute("negative", H5::PredType::STD_I32LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT32, &negative);
  }
  const File f = File::open_read(file);
  const h5::RowMatrix<double> m = f.read_matrix<double>("/f32", 2, 3);
  EXPECT_EQ(m(1, 2), 5.5);
  EXPECT_EQ(f.read_matrix<std::int64_t>("/i32", 2, 3)(0, 1), -2);
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { f.read_matrix<std::uint8_t>("/i32", 2, 3); }),
                     "/i32", "-2", "[0, 255]");
  EXPECT_EQ(f.read_attribute_string("/", "fixed"), "abc");
  EXPECT_EQ(f.read_attribute_uint64("/", "seed"), 12u);
  EXPECT_EQ(f.read_attribute_int64("/", "negative"), -3);
}

TEST(H5, NarrowingIsCheckedNotClipped) {
  const fs::path file = scratch_dir("narrowing") / "n.h5";
  {
    File f = File::create(file);
    f.write("/wide", std::span<const std::int64_t>(std::vector<std::int64_t>{0, 1, 300}));
    f.write_attribute("/", "negative", std::int64_t(-3));
    f.close();
  }
  const File f = File::open_read(file);
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { f.read_vector<std::uint8_t>("/wide"); }), "n.h5",
                     "/wide", "300", "[0, 255]");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { f.read_attribute_uint64("/", "negative"); }),
                     "n.h5", "negative", "-3");
}

TEST(H5, DatasetErrorsNameFileDatasetAndExpectation) {
  const fs::path file = scratch_dir("dataset_errors") / "pack.h5";
  {
    File f = File::create(file);
    f.write("/bonds/pairs", MatX3i::Zero(10, 3));
    f.write("/particles/radius", std::span<const double>(std::vector<double>(9, 1.0)));
    f.write("/particles/position", MatX3d::Zero(10, 3));
    f.write_attribute("/", "seed", "not a number");
    f.close();
  }
  const File f = File::open_read(file);
  const std::string at = file.string() + ": ";
  EXPECT_EQ(message_of<InputError>([&] { f.read_matrix<std::int64_t>("/bonds/pairs", "M", 2); }),
            at + "dataset /bonds/pairs has shape (10,3), expected (M,2)");
  EXPECT_EQ(message_of<InputError>([&] {
              f.read_vector<double>("/particles/radius", {"N", 10});
            }),
            at + "dataset /particles/radius has shape (9), expected (N=10)");
  EXPECT_EQ(message_of<InputError>([&] { f.read_vector<double>("/particles/position"); }),
            at + "dataset /particles/position has shape (10,3), expected (n)");
  EXPECT_EQ(
      message_of<InputError>([&] { f.read_matrix<std::int64_t>("/particles/position", "N", 3); }),
      at + "dataset /particles/position has floating-point elements, expected integer");
  EXPECT_EQ(message_of<InputError>([&] { f.read_vector<double>("/shell/vertices"); }),
            at + "dataset /shell/vertices is missing");
  EXPECT_EQ(message_of<InputError>([&] { f.read_vector<double>("/bonds"); }),
            at + "/bonds is a group, expected a dataset");
  EXPECT_EQ(message_of<InputError>([&] { f.read_attribute_double("/", "radius_mean"); }),
            at + "attribute radius_mean of / is missing");
  EXPECT_EQ(message_of<InputError>([&] { f.read_attribute_uint64("/", "seed"); }),
            at + "attribute seed of / has string type, expected integer");
  EXPECT_EQ(message_of<InputError>([&] { f.read_attribute_double("/nowhere", "x"); }),
            at + "group or dataset /nowhere is missing");
}

TEST(H5, OpenRefusesMissingTextEmptyTruncatedFiles) {
  const fs::path dir = scratch_dir("open_errors");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { File::open_read(dir / "absent.h5"); }),
                     "absent.h5", "no such file");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { File::open_read(dir); }), "is a directory",
                     "must be a regular file");
  write_bytes(dir / "text.h5", "this is not HDF5\n");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { File::open_read(dir / "text.h5"); }), "text.h5",
                     "not an HDF5 file");
  write_bytes(dir / "empty.h5", "");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { File::open_read(dir / "empty.h5"); }), "empty.h5",
                     "not an HDF5 file");

  const fs::path whole = dir / "whole.h5";
  {
    File f = File::create(whole);
    f.write("/data", MatX3d::Random(2000, 3));
    f.close();
  }
  const std::string bytes = read_bytes(whole);
  ASSERT_GT(bytes.size(), 40'000u);
  // Cut anywhere: never a crash, always one InputError naming the file.
  for (const double fraction : {0.001, 0.01, 0.5, 0.99}) {
    const fs::path cut = dir / ("cut" + std::to_string(int(fraction * 1000)) + ".h5");
    write_bytes(cut, bytes.substr(0, std::size_t(fraction * double(bytes.size()))));
    const std::string msg = message_of<InputError>([&] {
      const File f = File::open_read(cut);
      f.read_matrix<double>("/data", "N", 3);
    });
    EXPECT_MESSAGE_HAS(msg, cut.string());
  }
  // Noise over the metadata near the start (superblock, root group, heap).
  std::mt19937 rng(1);
  for (const std::size_t start : {8u, 48u, 96u, 200u, 800u}) {
    std::string noisy = bytes;
    for (std::size_t i = start; i < start + 600; ++i) noisy[i] = char(rng());
    const fs::path bad = dir / ("noise" + std::to_string(start) + ".h5");
    write_bytes(bad, noisy);
    const std::string msg = message_of<InputError>([&] {
      const File f = File::open_read(bad);
      f.read_matrix<double>("/data", "N", 3);
    });
    EXPECT_MESSAGE_HAS(msg, bad.string(), "corrupt");
  }
  write_bytes(dir / "half.h5", bytes.substr(0, bytes.size() / 2));
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { File::open_read(dir / "half.h5"); }), "half.h5",
                     "truncated");
}

// --- atomic writes -----------------------------------------------------------

TEST(AtomicFile, TemporaryIsBesideTheTargetWithPid) {
  EXPECT_EQ(temporary_path_for("out/pack.h5"),
            fs::path("out/pack.h5.tmp-" + std::to_string(::getpid())));
}

TEST(AtomicFile, ReplacesTargetAndLeavesNoTemporary) {
  const fs::path dir = scratch_dir("atomic_ok");
  const fs::path target = dir / "a.txt";
  write_text_atomically(target, "old");
  write_text_atomically(target, "new content");
  EXPECT_EQ(read_bytes(target), "new content");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, ThrowingWriterLeavesOldFileAndNoTemporary) {
  const fs::path dir = scratch_dir("atomic_throw");
  const fs::path target = dir / "a.h5";
  {
    File f = File::create(target);
    f.write_attribute("/", "generation", std::int64_t(1));
    f.close();
  }
  const std::string before = read_bytes(target);
  struct WriterFailed : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  EXPECT_THROW(write_atomically(target,
                                [](const fs::path& tmp) {
                                  File f = File::create(tmp);
                                  f.write_attribute("/", "generation", std::int64_t(2));
                                  f.write("/half", MatX3d::Zero(100, 3));
                                  throw WriterFailed("disk on fire");
                                }),
               WriterFailed);
  EXPECT_EQ(read_bytes(target), before);
  EXPECT_EQ(File::open_read(target).read_attribute_int64("/", "generation"), 1);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"a.h5"});
}

TEST(AtomicFile, WriterThatCreatesNothingIsAnError) {
  const fs::path dir = scratch_dir("atomic_nothing");
  write_text_atomically(dir / "a.txt", "keep");
  EXPECT_MESSAGE_HAS(
      message_of<RuntimeError>([&] { write_atomically(dir / "a.txt", [](const fs::path&) {}); }),
      "did not create");
  EXPECT_EQ(read_bytes(dir / "a.txt"), "keep");
  EXPECT_EQ(listing(dir), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, MissingDirectoryIsAnInputError) {
  const fs::path dir = scratch_dir("atomic_nodir");
  EXPECT_MESSAGE_HAS(
      message_of<InputError>([&] { write_text_atomically(dir / "no" / "a.txt", "x"); }),
      "does not exist", (dir / "no").string());
}

} // namespace
} // namespace fdem
