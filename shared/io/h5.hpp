#pragma once
// Thin, checked access to HDF5 files: the one place that talks to the HDF5
// library (C++ API, H5Cpp.h, kept out of this header behind a pimpl so that the
// modules including it do not see HDF5).
//
// Conventions:
// - Paths inside a file are absolute ("/particles/radius"); "/" is the root.
// - Datasets are row-major: a 2-D dataset (rows, cols) is written from any
//   Eigen matrix, whatever its storage order, and read back row-major.
// - Element kinds: float64, int64 and uint8 in files we write. Readers accept
//   any floating type for double and any integer type for int64/uint8 (HDF5
//   converts; uint8 values outside [0, 255] are an error, not clipped).
// - Strings are variable-length UTF-8 (readers accept fixed-length too).
// - Errors: every problem with a file a user gave us (missing, not HDF5,
//   truncated, a dataset absent or of the wrong type or shape, an attribute
//   missing) is an InputError whose one-line message starts with the file
//   name, e.g. "pack.h5: dataset /bonds/pairs has shape (10,3), expected
//   (M,2)". Failures while writing are RuntimeErrors. HDF5's own error-stack
//   printing is switched off; the innermost HDF5 message is appended instead.
// - Checksums (docs/reliability.md): every non-empty dataset is written chunked
//   with HDF5's Fletcher32 filter, so HDF5 itself refuses to read a damaged
//   chunk; that read is an InputError "<file>: dataset /x fails its checksum
//   (...)". Attributes have no such filter: seal_attributes stores a CRC-32 of
//   each attribute of an object (attribute `attributes_crc32`) and
//   verify_attributes checks it. Which objects are sealed, and whether a file
//   without checksums is accepted, is the business of each file type's reader.
// - Not thread-safe (the Debian HDF5 is built without thread safety): use one
//   File from one thread at a time, and no two threads inside HDF5 at once.

#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace fdem::h5 {

// The attribute in which seal_attributes stores its checksums.
inline constexpr const char* attributes_checksum = "attributes_crc32";

template <class T>
using RowMatrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Element types we write and read into.
enum class Kind { float64, int64, uint8 };

// What a dataset or attribute holds in the file, for checks and messages.
enum class ElementClass { floating, integer, string, other };
const char* to_string(ElementClass c);

// A stored element type in more detail.
struct ElementType {
  ElementClass element_class = ElementClass::other;
  std::size_t bytes = 0;
  bool is_signed = false; // integers only
};

// One expected extent of a shape check. Dim(3) is a fixed 3; Dim("M") is any
// extent, called M in messages; Dim("N", 10) must be 10 and prints as N=10.
struct Dim {
  Index size = -1; // -1: any
  std::string name;

  Dim(int n) : size(n) {}
  Dim(Index n) : size(n) {}
  Dim(const char* symbol) : name(symbol) {}
  Dim(std::string symbol, Index n) : size(n), name(std::move(symbol)) {}
};
using Shape = std::vector<Dim>;

// "(N=10,3)" / "(M,2)", as in messages.
std::string to_string(const Shape& shape);
std::string to_string(const std::vector<Index>& dims);

template <class T>
constexpr Kind kind_of() {
  if constexpr (std::is_same_v<T, double>)
    return Kind::float64;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return Kind::int64;
  else {
    static_assert(std::is_same_v<T, std::uint8_t>, "h5: element type must be double, int64, uint8");
    return Kind::uint8;
  }
}

class File {
public:
  // Opens an existing file read-only. A missing file, a file that is not HDF5
  // and a truncated or corrupt one are InputErrors naming the file.
  static File open_read(const std::filesystem::path& file);
  // Opens an existing file for reading and writing (same checks).
  static File open_rw(const std::filesystem::path& file);
  // Creates a file, replacing any existing one. Prefer writing through
  // write_atomically (atomic_file.hpp) so a reader never sees half a file.
  static File create(const std::filesystem::path& file);

  File(File&&) noexcept;
  File& operator=(File&&) noexcept;
  ~File();

  const std::filesystem::path& path() const;
  // Flushes and closes; errors surface here rather than in the destructor.
  void close();

  // --- structure -------------------------------------------------------------
  bool exists(const std::string& object) const; // a group or dataset at this path
  bool is_group(const std::string& object) const;
  bool is_dataset(const std::string& object) const;
  // Names of the members of a group, sorted. InputError if it is not a group.
  std::vector<std::string> children(const std::string& group) const;
  // Creates a group and any missing parents; no-op if it exists.
  void create_group(const std::string& group);
  // Unlinks a group or dataset (and what it contains).
  void remove(const std::string& object);
  // Copies a group or dataset (with everything it contains and its attributes) from another
  // open file to `destination` here, creating missing parents. RuntimeError if it fails.
  void copy_object(const File& source, const std::string& object, const std::string& destination);
  // Writes what the library buffers to the file (the file stays open).
  void flush();

  // --- datasets --------------------------------------------------------------
  // Writing replaces an existing dataset of that name and creates parent
  // groups as needed.
  void write(const std::string& dataset, std::span<const double> values);
  void write(const std::string& dataset, std::span<const std::int64_t> values);
  void write(const std::string& dataset, std::span<const std::uint8_t> values);
  // 2-D (rows, cols), row-major in the file; a compile-time Eigen vector
  // (VectorXd, RowVectorXd) is written 1-D.
  template <class Derived>
  void write(const std::string& dataset, const Eigen::DenseBase<Derived>& m);

  std::vector<Index> shape(const std::string& dataset) const;
  ElementClass element_class(const std::string& dataset) const;
  ElementType element_type(const std::string& dataset) const;

  // Checks presence, element class and shape, then reads.
  template <class T>
  std::vector<T> read_vector(const std::string& dataset, const Dim& n = Dim("n")) const;
  // Cols fixes the column count at compile time (read_matrix<double, 3> gives
  // a MatX3d without a copy); the cols Dim must then agree.
  template <class T, int Cols = Eigen::Dynamic>
  Eigen::Matrix<T, Eigen::Dynamic, Cols, Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor>
  read_matrix(const std::string& dataset, const Dim& rows, const Dim& cols) const;

  // --- checksums ---------------------------------------------------------------
  // From now on, reading a non-empty dataset stored without the Fletcher32
  // checksum is an InputError: in a file whose writer checksums everything, such
  // a dataset was put there by something else.
  void require_checksums();
  // Whether a dataset is stored with the Fletcher32 checksum (false if empty).
  bool has_checksum(const std::string& dataset) const;

  // Stores the seal of the attributes of `object` (replacing an earlier one):
  // call it after the object's last attribute is written. The seal is the
  // attribute `attributes_crc32` (uint32, n + 1 values): the CRC-32 of each
  // other attribute in name order (its name, type class, element size, shape
  // and stored value bytes; strings by their characters), then the CRC-32 of
  // the list of names, so that an attribute added, removed or renamed shows too.
  void seal_attributes(const std::string& object);
  // false if `object` has no seal; InputError naming the file, the object and
  // the attribute if an attribute's value differs from what was sealed.
  bool verify_attributes(const std::string& object) const;
  // seal_attributes on `group` and every group and dataset below it that has
  // attributes.
  void seal_tree(const std::string& group);
  // Everything seal_tree and the writer promise for `group` and below: every object
  // with attributes sealed and verified, every non-empty dataset checksummed and, if
  // read_data, read whole so that HDF5 checks its checksum. InputError otherwise.
  void verify_tree(const std::string& group, bool read_data) const;

  // --- attributes of the group or dataset at `object` ("/" for the file) ----
  bool has_attribute(const std::string& object, const std::string& name) const;
  std::vector<std::string> attribute_names(const std::string& object) const; // sorted
  ElementClass attribute_class(const std::string& object, const std::string& name) const;

  // Writing replaces an attribute of the same name.
  void write_attribute(const std::string& object, const std::string& name, double value);
  void write_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void write_attribute(const std::string& object, const std::string& name, std::uint64_t value);
  void write_attribute(const std::string& object, const std::string& name,
                       const std::string& value);
  void write_attribute(const std::string& object, const std::string& name, const char* value) {
    write_attribute(object, name, std::string(value));
  }
  void write_attribute(const std::string& object, const std::string& name,
                       std::span<const double> values);
  void remove_attribute(const std::string& object, const std::string& name);

  // Scalar readers accept a scalar or a one-element attribute.
  double read_attribute_double(const std::string& object, const std::string& name) const;
  std::int64_t read_attribute_int64(const std::string& object, const std::string& name) const;
  std::uint64_t read_attribute_uint64(const std::string& object, const std::string& name) const;
  std::string read_attribute_string(const std::string& object, const std::string& name) const;
  std::vector<double> read_attribute_doubles(const std::string& object, const std::string& name,
                                             const Dim& n = Dim("n")) const;

private:
  struct Impl;
  explicit File(std::unique_ptr<Impl> impl);

  void write_raw(const std::string& dataset, Kind kind, const void* data,
                 const std::vector<Index>& dims);
  // Presence, class and shape check; returns the dims.
  std::vector<Index> check_dataset(const std::string& dataset, Kind kind,
                                   const Shape& expected) const;
  // Reads the whole dataset into `out` (sized by the caller from the dims).
  void read_raw(const std::string& dataset, Kind kind, void* out, Index count) const;

  std::unique_ptr<Impl> impl_;
};

template <class Derived>
void File::write(const std::string& dataset, const Eigen::DenseBase<Derived>& m) {
  using T = typename Derived::Scalar;
  constexpr bool is_vector = Derived::ColsAtCompileTime == 1 || Derived::RowsAtCompileTime == 1;
  const std::vector<Index> dims = is_vector ? std::vector<Index>{Index(m.size())}
                                            : std::vector<Index>{Index(m.rows()), Index(m.cols())};
  // Plain row-major storage (or a vector) is the file layout already; anything
  // else (column-major, expressions) goes through a row-major copy.
  if constexpr (std::is_base_of_v<Eigen::PlainObjectBase<Derived>, Derived> &&
                (is_vector || bool(Derived::IsRowMajor))) {
    write_raw(dataset, kind_of<T>(), m.derived().data(), dims);
  } else {
    const RowMatrix<T> rows = m;
    write_raw(dataset, kind_of<T>(), rows.data(), dims);
  }
}

template <class T>
std::vector<T> File::read_vector(const std::string& dataset, const Dim& n) const {
  const std::vector<Index> dims = check_dataset(dataset, kind_of<T>(), {n});
  std::vector<T> out(static_cast<std::size_t>(dims[0]));
  read_raw(dataset, kind_of<T>(), out.data(), dims[0]);
  return out;
}

template <class T, int Cols>
Eigen::Matrix<T, Eigen::Dynamic, Cols, Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor>
File::read_matrix(const std::string& dataset, const Dim& rows, const Dim& cols) const {
  static_assert(Cols == Eigen::Dynamic || Cols > 0);
  // A fixed Cols must be what the check expects, whatever the Dim says.
  const Dim expected_cols = Cols == Eigen::Dynamic ? cols : Dim(cols.name, Index(Cols));
  const std::vector<Index> dims = check_dataset(dataset, kind_of<T>(), {rows, expected_cols});
  Eigen::Matrix<T, Eigen::Dynamic, Cols, Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor> out(
      dims[0], dims[1]);
  read_raw(dataset, kind_of<T>(), out.data(), dims[0] * dims[1]);
  return out;
}

} // namespace fdem::h5
