#pragma once
// The complete dynamic state of a run as named, typed, shaped arrays: what a checkpoint
// stores (solver/run/checkpoint.hpp writes it to HDF5) and what the divergence guard keeps
// in memory as the last good state. Each model saves and restores its own members
// (FemState, DemModel, LagrangeCoupling, Simulation); equality is bitwise, so two archives
// compare two runs exactly.
//
// Names are '/'-separated paths ("de/velocity"); arrays are stored row-major with their
// shape. A missing entry, or one of another type or shape than the reader expects, is an
// InputError naming the entry (a checkpoint from another version or case).
#include "shared/geometry/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace fdem {

// InputError: entry `name` has another shape than its reader expects.
[[noreturn]] void throw_bad_shape(const std::string& name);

class StateArchive {
public:
  enum class Kind : std::uint8_t { f64 = 0, i64 = 1, u8 = 2 };
  struct Entry {
    Kind kind = Kind::f64;
    std::vector<Index> shape; // empty for a scalar
    std::vector<unsigned char> bytes;
    Index count() const;
    bool operator==(const Entry&) const = default;
  };

  void put(const std::string& name, std::span<const double> v, std::vector<Index> shape = {});
  void put(const std::string& name, std::span<const std::int64_t> v, std::vector<Index> shape = {});
  void put(const std::string& name, std::span<const std::uint8_t> v, std::vector<Index> shape = {});
  void put_scalar(const std::string& name, double v);
  void put_index(const std::string& name, Index v);
  void put_text(const std::string& name, const std::string& text); // as uint8 bytes
  // Any dense Eigen matrix of double or Index, stored row-major as (rows, cols).
  template <class Derived>
  void put_matrix(const std::string& name, const Eigen::DenseBase<Derived>& m);

  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  std::vector<double> doubles(const std::string& name) const;
  std::vector<std::int64_t> integers(const std::string& name) const;
  std::vector<std::uint8_t> bytes(const std::string& name) const;
  double scalar(const std::string& name) const;
  Index index(const std::string& name) const;
  std::string text(const std::string& name) const;
  // Reads into a row-major Eigen matrix type (rows from the entry; columns must match a
  // fixed column count).
  template <class Matrix>
  Matrix matrix(const std::string& name) const;

  // Raw access for the HDF5 layer.
  const std::map<std::string, Entry>& entries() const { return entries_; }
  void insert(const std::string& name, Entry e);
  std::size_t size_bytes() const;
  bool operator==(const StateArchive&) const = default;
  // Names of entries that differ (present in one only, or other bits), for test messages.
  std::vector<std::string> differences(const StateArchive& other) const;

private:
  const Entry& get(const std::string& name, Kind kind) const;
  template <class T>
  void put_raw(const std::string& name, Kind kind, const T* data, Index n,
               std::vector<Index> shape);
  std::map<std::string, Entry> entries_;
};

template <class Derived>
void StateArchive::put_matrix(const std::string& name, const Eigen::DenseBase<Derived>& m) {
  using T = typename Derived::Scalar;
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>);
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  const std::vector<Index> shape{static_cast<Index>(rm.rows()), static_cast<Index>(rm.cols())};
  put_raw(name, std::is_same_v<T, double> ? Kind::f64 : Kind::i64, rm.data(), rm.size(), shape);
}

template <class Matrix>
Matrix StateArchive::matrix(const std::string& name) const {
  using T = typename Matrix::Scalar;
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>);
  const Entry& e = get(name, std::is_same_v<T, double> ? Kind::f64 : Kind::i64);
  const Index rows = e.shape.size() == 2 ? e.shape[0] : -1;
  const Index cols = e.shape.size() == 2 ? e.shape[1] : -1;
  if (rows < 0 ||
      (Matrix::ColsAtCompileTime != Eigen::Dynamic && cols != Matrix::ColsAtCompileTime))
    throw_bad_shape(name);
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm(rows, cols);
  if (rm.size() > 0) std::memcpy(rm.data(), e.bytes.data(), e.bytes.size());
  return Matrix(rm);
}

} // namespace fdem
