#include "solver/common/state_archive.hpp"

#include "shared/util/error.hpp"

#include <numeric>

namespace fdem {

namespace {

std::size_t element_size(StateArchive::Kind k) {
  return k == StateArchive::Kind::u8 ? 1 : 8;
}

const char* kind_name(StateArchive::Kind k) {
  switch (k) {
  case StateArchive::Kind::f64:
    return "float64";
  case StateArchive::Kind::i64:
    return "int64";
  case StateArchive::Kind::u8:
    return "uint8";
  }
  return "?";
}

} // namespace

void throw_bad_shape(const std::string& name) {
  throw_input("checkpoint: entry '", name, "' has an unexpected shape");
}

Index StateArchive::Entry::count() const {
  return std::accumulate(shape.begin(), shape.end(), Index{1}, std::multiplies<>());
}

template <class T>
void StateArchive::put_raw(const std::string& name, Kind kind, const T* data, Index n,
                           std::vector<Index> shape) {
  if (shape.empty()) shape = {n};
  Entry e;
  e.kind = kind;
  e.shape = std::move(shape);
  if (e.count() != n) throw_runtime("state archive: '", name, "' shape does not match its size");
  e.bytes.resize(static_cast<std::size_t>(n) * sizeof(T));
  if (n > 0) std::memcpy(e.bytes.data(), data, e.bytes.size());
  entries_[name] = std::move(e);
}

template void StateArchive::put_raw<double>(const std::string&, Kind, const double*, Index,
                                            std::vector<Index>);
template void StateArchive::put_raw<std::int64_t>(const std::string&, Kind, const std::int64_t*,
                                                  Index, std::vector<Index>);

void StateArchive::put(const std::string& name, std::span<const double> v,
                       std::vector<Index> shape) {
  put_raw(name, Kind::f64, v.data(), static_cast<Index>(v.size()), std::move(shape));
}
void StateArchive::put(const std::string& name, std::span<const std::int64_t> v,
                       std::vector<Index> shape) {
  put_raw(name, Kind::i64, v.data(), static_cast<Index>(v.size()), std::move(shape));
}
void StateArchive::put(const std::string& name, std::span<const std::uint8_t> v,
                       std::vector<Index> shape) {
  put_raw(name, Kind::u8, v.data(), static_cast<Index>(v.size()), std::move(shape));
}
void StateArchive::put_scalar(const std::string& name, double v) {
  put_raw(name, Kind::f64, &v, 1, {});
  entries_[name].shape.clear();
}
void StateArchive::put_index(const std::string& name, Index v) {
  put_raw(name, Kind::i64, &v, 1, {});
  entries_[name].shape.clear();
}

void StateArchive::put_text(const std::string& name, const std::string& text) {
  put(name, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                          text.size()));
}

std::string StateArchive::text(const std::string& name) const {
  const Entry& e = get(name, Kind::u8);
  return std::string(e.bytes.begin(), e.bytes.end());
}

void StateArchive::insert(const std::string& name, Entry e) {
  if (e.bytes.size() != static_cast<std::size_t>(e.count()) * element_size(e.kind))
    throw_input("checkpoint: entry '", name, "' has ", e.bytes.size(), " bytes for ", e.count(),
                " values of ", kind_name(e.kind));
  entries_[name] = std::move(e);
}

const StateArchive::Entry& StateArchive::get(const std::string& name, Kind kind) const {
  const auto it = entries_.find(name);
  if (it == entries_.end()) throw_input("checkpoint: entry '", name, "' is missing");
  if (it->second.kind != kind)
    throw_input("checkpoint: entry '", name, "' is ", kind_name(it->second.kind), ", expected ",
                kind_name(kind));
  return it->second;
}

std::vector<double> StateArchive::doubles(const std::string& name) const {
  const Entry& e = get(name, Kind::f64);
  std::vector<double> out(static_cast<std::size_t>(e.count()));
  if (!out.empty()) std::memcpy(out.data(), e.bytes.data(), e.bytes.size());
  return out;
}
std::vector<std::int64_t> StateArchive::integers(const std::string& name) const {
  const Entry& e = get(name, Kind::i64);
  std::vector<std::int64_t> out(static_cast<std::size_t>(e.count()));
  if (!out.empty()) std::memcpy(out.data(), e.bytes.data(), e.bytes.size());
  return out;
}
std::vector<std::uint8_t> StateArchive::bytes(const std::string& name) const {
  const Entry& e = get(name, Kind::u8);
  return std::vector<std::uint8_t>(e.bytes.begin(), e.bytes.end());
}
double StateArchive::scalar(const std::string& name) const {
  const Entry& e = get(name, Kind::f64);
  if (!e.shape.empty()) throw_bad_shape(name);
  double v = 0.0;
  std::memcpy(&v, e.bytes.data(), sizeof v);
  return v;
}
Index StateArchive::index(const std::string& name) const {
  const Entry& e = get(name, Kind::i64);
  if (!e.shape.empty()) throw_bad_shape(name);
  Index v = 0;
  std::memcpy(&v, e.bytes.data(), sizeof v);
  return v;
}

std::size_t StateArchive::size_bytes() const {
  std::size_t n = 0;
  for (const auto& [name, e] : entries_) n += e.bytes.size();
  return n;
}

std::vector<std::string> StateArchive::differences(const StateArchive& other) const {
  std::vector<std::string> out;
  for (const auto& [name, e] : entries_) {
    const auto it = other.entries_.find(name);
    if (it == other.entries_.end() || !(it->second == e)) out.push_back(name);
  }
  for (const auto& [name, e] : other.entries_)
    if (!entries_.count(name)) out.push_back(name);
  return out;
}

} // namespace fdem
