#include "shared/io/h5.hpp"

#include "shared/io/h5_heap_check.hpp"
#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"
#include "shared/util/main_guard.hpp"

#include <H5Cpp.h>
#include <boost/crc.hpp>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <system_error>
#include <utility>

namespace fdem::h5 {

namespace fs = std::filesystem;

const char* to_string(ElementClass c) {
  switch (c) {
  case ElementClass::floating:
    return "floating-point";
  case ElementClass::integer:
    return "integer";
  case ElementClass::string:
    return "string";
  case ElementClass::other:
    return "non-numeric";
  }
  return "?";
}

std::string to_string(const Shape& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ",";
    const Dim& d = shape[i];
    if (d.name.empty())
      s += std::to_string(d.size);
    else if (d.size < 0)
      s += d.name;
    else
      s += d.name + "=" + std::to_string(d.size);
  }
  return s + ")";
}

std::string to_string(const std::vector<Index>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) s += ",";
    s += std::to_string(dims[i]);
  }
  return s + ")";
}

namespace {

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::string*>(client);
  if (n == 0 && err->desc != nullptr) *out = err->desc;
  return 0;
}

// The innermost message of the last failed HDF5 call of this thread. The C++ API clears
// the error stack before it throws, so HDF5's automatic error handler (called while the
// stack is still there) keeps it; that is where a full disk's errno is.
thread_local std::string captured_error;

herr_t capture_error(hid_t stack, void*) {
  captured_error.clear();
  H5Ewalk2(stack, H5E_WALK_UPWARD, innermost_error, &captured_error);
  return 0;
}

// Our messages replace HDF5's multi-line error-stack dump.
void init_library() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5::Exception::dontPrint();
    H5Eset_auto2(H5E_DEFAULT, capture_error, nullptr);
    // Before HDF5's own exit handler (registered earlier, so run later): with a handler
    // installed, closing the library after a failed open of a damaged file never ends.
    std::atexit([] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
  });
}

// The low-level drivers' messages carry the system's reason in the middle of a long line
// ("file write failed: time = ..., errno = 28, error message = 'No space left on
// device', buf = ..."): that reason is what a user needs.
std::string condensed(const std::string& message) {
  const std::string key = "error message = '";
  const std::size_t at = message.find(key);
  if (at == std::string::npos) return message;
  const std::size_t end = message.find('\'', at + key.size());
  std::string out = message.substr(0, message.find(':'));
  out += ": " +
         message.substr(at + key.size(), end == std::string::npos ? end : end - at - key.size());
  if (const std::size_t e = message.find("errno = "); e != std::string::npos)
    out += " (errno " + message.substr(e + 8, message.find(',', e) - e - 8) + ")";
  return out;
}

// The most specific message on HDF5's error stack (where the failure was
// detected), e.g. "truncated file: eof = 1024, ...". Must be called before any
// other HDF5 call clears the stack.
std::string stack_detail() {
  std::string inner;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &inner);
  if (inner.empty()) inner = std::exchange(captured_error, {});
  return inner.empty() ? "no detail from HDF5" : condensed(inner);
}

herr_t any_error(unsigned, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::vector<std::string>*>(client);
  if (err->desc != nullptr) out->emplace_back(err->desc);
  return 0;
}

// Whether the failure on HDF5's error stack is a Fletcher32 mismatch: the filter
// reports it as "data error detected by Fletcher32 checksum", below the pipeline's
// and the read's more general messages. Same caveat as stack_detail.
bool checksum_failed() {
  std::vector<std::string> all;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, any_error, &all);
  return std::any_of(all.begin(), all.end(), [](const std::string& d) {
    return d.find("Fletcher32") != std::string::npos;
  });
}

constexpr const char* changed_or_damaged = "(the file was changed or damaged after it was written)";

std::string detail(const H5::Exception& e) {
  std::string inner;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &inner);
  if (inner.empty()) inner = std::exchange(captured_error, {});
  if (inner.empty()) inner = e.getDetailMsg();
  return condensed(inner);
}

const H5::PredType& memory_type(Kind k) {
  switch (k) {
  case Kind::float64:
    return H5::PredType::NATIVE_DOUBLE;
  case Kind::int64:
    return H5::PredType::NATIVE_INT64;
  case Kind::uint8:
    return H5::PredType::NATIVE_UINT8;
  }
  return H5::PredType::NATIVE_DOUBLE;
}

const H5::PredType& file_type(Kind k) {
  switch (k) {
  case Kind::float64:
    return H5::PredType::IEEE_F64LE;
  case Kind::int64:
    return H5::PredType::STD_I64LE;
  case Kind::uint8:
    return H5::PredType::STD_U8LE;
  }
  return H5::PredType::IEEE_F64LE;
}

ElementClass class_of(H5T_class_t c) {
  switch (c) {
  case H5T_FLOAT:
    return ElementClass::floating;
  case H5T_INTEGER:
    return ElementClass::integer;
  case H5T_STRING:
    return ElementClass::string;
  default:
    return ElementClass::other;
  }
}

ElementClass wanted_class(Kind k) {
  return k == Kind::float64 ? ElementClass::floating : ElementClass::integer;
}

// "/a/b/" and "a/b" both mean "/a/b".
std::string normalize(const std::string& p) {
  std::string s = p.empty() || p.front() != '/' ? "/" + p : p;
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

// HDF5 stamps every object header with creation and modification times unless told
// not to, so two writes of the same content would differ byte for byte; our files are
// reproducible (same input, same bytes). Each object we create goes through one of these.
void untime(hid_t plist) {
  if (H5Pset_obj_track_times(plist, false) < 0)
    throw RuntimeError(cat("HDF5: cannot switch off object time tracking: ", stack_detail()));
}
H5::FileCreatPropList untimed_file_plist() { // the root group's times
  H5::FileCreatPropList p;
  untime(p.getId());
  // Every dataset is chunked (for its checksum) and most have one chunk, yet each gets
  // a B-tree node sized for 2k chunks: 2 KiB with HDF5's k = 32, which doubled a small
  // checkpoint. With k = 4 the node is about 300 bytes, and a dataset of 1000 chunks
  // (1 GiB) is still found in four levels.
  if (H5Pset_istore_k(p.getId(), 4) < 0)
    throw RuntimeError(cat("HDF5: cannot set the chunk index size: ", stack_detail()));
  return p;
}
H5::DSetCreatPropList untimed_dataset_plist() {
  H5::DSetCreatPropList p;
  untime(p.getId());
  return p;
}

// Chunks of whole rows up to about 1 MiB: one chunk for all but large datasets (their
// B-tree index stays one node), and a damaged chunk costs at most that much data. The
// shape depends on the extent and element size only, so identical writes give
// identical files.
std::vector<hsize_t> chunk_shape(const std::vector<hsize_t>& extent, std::size_t element_bytes) {
  constexpr hsize_t target = hsize_t(1) << 20;
  hsize_t row = element_bytes;
  for (std::size_t k = 1; k < extent.size(); ++k) row *= extent[k];
  std::vector<hsize_t> chunk = extent;
  chunk[0] = std::clamp<hsize_t>(target / std::max<hsize_t>(row, 1), 1, extent[0]);
  return chunk;
}

bool has_fletcher32(hid_t dataset) {
  const hid_t dcpl = H5Dget_create_plist(dataset);
  if (dcpl < 0) return false;
  bool found = false;
  const int n = H5Pget_nfilters(dcpl);
  for (int i = 0; i < n && !found; ++i) {
    unsigned flags = 0;
    std::size_t nelmts = 0;
    unsigned config = 0;
    found = H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nelmts, nullptr, 0, nullptr,
                           &config) == H5Z_FILTER_FLETCHER32;
  }
  H5Pclose(dcpl);
  return found;
}

void crc_number(boost::crc_32_type& crc, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) crc.process_byte(static_cast<unsigned char>(v >> (8 * b)));
}

// Closes an HDF5 identifier at the end of a scope.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Id() {
    if (id >= 0) close(id);
  }
};

H5::StrType utf8_string_type() {
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  return t;
}

} // namespace

struct File::Impl {
  fs::path path;
  std::string name; // as the user gave it, for messages
  H5::H5File file;
  // A write failed (a full disk, a file-size limit): HDF5 1.10's metadata cache is then in
  // a state that H5Fclose may crash on, so the file is never closed; its handle stays
  // open until the process ends and the caller removes the file.
  bool broken = false;
  bool closed = false;   // by close(): nothing is left for the destructor
  bool writable = false; // created or opened for writing: only then is there anything to flush
  void mark_broken() {
    broken = true;
    keep_from_exit_handlers();
  }

  // HDF5 1.10 does not survive a write refused by the file system (a full disk, a quota, a
  // file-size limit): H5Fclose, H5Ocopy and its exit handler may crash. So the blocks a
  // write will need are reserved first, without changing the file's size
  // (FALLOC_FL_KEEP_SIZE), over [0, end of allocated space + `bytes`): that also backs
  // the holes where HDF5 has allocated metadata it has not yet written. Refused, this is
  // an ordinary error and the file stays sound; HDF5 then never meets the refusal. File
  // systems without fallocate keep HDF5's own behaviour.
  void reserve(std::uint64_t bytes) {
    if (broken || reserve_unsupported) return;
    constexpr std::uint64_t margin = 256 * 1024; // object headers, B-tree nodes, heaps
    haddr_t eoa = 0;
    void* handle = nullptr;
    if (H5Fget_eoa(file.getId(), &eoa) < 0 ||
        H5Fget_vfd_handle(file.getId(), H5P_DEFAULT, &handle) < 0 || handle == nullptr) {
      reserve_unsupported = true;
      return;
    }
    const int fd = *static_cast<int*>(handle);
    const auto length = static_cast<off_t>(eoa + bytes + margin);
    // A reservation that keeps the size is not held to the file-size limit; writes are.
    if (rlimit lim{}; ::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY &&
                      static_cast<std::uint64_t>(length) > lim.rlim_cur)
      throw_runtime(name, ": the next write would take the file to about ", length,
                    " bytes, past the file-size limit of ", lim.rlim_cur,
                    " bytes (ulimit -f): ", std::strerror(EFBIG), " (errno ", EFBIG, ")");
    if (::fallocate(fd, FALLOC_FL_KEEP_SIZE, 0, length) == 0) {
      reserved_end = std::max(reserved_end, length);
      return;
    }
    const int err = errno;
    if (err == EOPNOTSUPP || err == ENOSYS) {
      reserve_unsupported = true;
      return;
    }
    throw_runtime(name, ": cannot reserve ", bytes + margin,
                  " bytes for the next write: ", std::strerror(err), " (errno ", err, ")");
  }
  bool reserve_unsupported = false;
  off_t reserved_end = 0;

  // After closing: the reserved blocks beyond the file's end are given back.
  void release_reservation() {
    if (reserved_end == 0) return;
    const int fd = ::open(path.c_str(), O_WRONLY);
    if (fd < 0) return;
    struct stat st {};
    // A truncation that shrinks the file frees every block past its new end (a punched
    // hole past the end is a no-op on ext4): up by a byte (sparse), then back.
    if (::fstat(fd, &st) == 0 && st.st_size < reserved_end && ::ftruncate(fd, st.st_size + 1) == 0)
      (void)::ftruncate(fd, st.st_size);
    ::close(fd);
    reserved_end = 0;
  }

  bool require_checksums = false;

  // H5Dread through the C API: the error stack must be examined before anything
  // else calls HDF5 (closing the dataset, as leaving a C++ scope does, clears it).
  void read_dataset(hid_t dataset, hid_t memory_type, void* out, const std::string& p) const {
    if (H5Dread(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) >= 0) return;
    if (checksum_failed())
      throw_input(name, ": dataset ", p, " fails its checksum ", changed_or_damaged);
    throw_input(name, ": cannot read dataset ", p, ": ", stack_detail());
  }

  [[noreturn]] void fail_read(const std::string& what, const H5::Exception& e) const {
    throw InputError(cat(name, ": cannot read ", what, ": ", detail(e)));
  }
  [[noreturn]] void fail_write(const std::string& what, const H5::Exception& e) {
    mark_broken();
    throw RuntimeError(cat(name, ": cannot write ", what, ": ", detail(e)));
  }

  // H5Lexists fails rather than answering "no" when a parent is missing or
  // not a group, so the path is walked prefix by prefix; a failure then means
  // corrupt metadata.
  bool exists(const std::string& object) const {
    const std::string p = normalize(object);
    if (p == "/") return true;
    std::size_t pos = 1;
    while (true) {
      const std::size_t next = p.find('/', pos);
      const std::string prefix = p.substr(0, next);
      const htri_t found = H5Lexists(file.getId(), prefix.c_str(), H5P_DEFAULT);
      if (found < 0)
        throw_input(name, ": cannot read ", prefix, ", the file is corrupt (", stack_detail(), ")");
      if (found == 0) return false;
      const htri_t resolves = H5Oexists_by_name(file.getId(), prefix.c_str(), H5P_DEFAULT);
      if (resolves <= 0) return false; // a dangling soft link
      if (next == std::string::npos) return true;
      if (type_of(prefix) != H5O_TYPE_GROUP) return false;
      pos = next + 1;
    }
  }

  H5O_type_t type_of(const std::string& object) const {
    try {
      return file.childObjType(normalize(object));
    } catch (const H5::Exception& e) {
      fail_read(object, e);
    }
  }

  // A group or a dataset, for attribute access (H5Object cannot be owned
  // through its base: its destructor is protected).
  struct Object {
    std::optional<H5::Group> group;
    std::optional<H5::DataSet> dataset;
    H5::H5Object* operator->() {
      return group ? static_cast<H5::H5Object*>(&*group) : static_cast<H5::H5Object*>(&*dataset);
    }
  };

  Object open_object(const std::string& object) const {
    const std::string p = normalize(object);
    if (!exists(p)) throw_input(name, ": group or dataset ", p, " is missing");
    Object o;
    try {
      switch (type_of(p)) {
      case H5O_TYPE_GROUP:
        o.group = file.openGroup(p);
        return o;
      case H5O_TYPE_DATASET:
        o.dataset = file.openDataSet(p);
        return o;
      default:
        break;
      }
    } catch (const H5::Exception& e) {
      fail_read(p, e);
    }
    throw_input(name, ": ", p, " is neither a group nor a dataset");
  }

  H5::Attribute open_attribute(const std::string& object, const std::string& attr,
                               ElementClass want) const {
    auto o = open_object(object);
    const std::string where = cat("attribute ", attr, " of ", normalize(object));
    try {
      if (!o->attrExists(attr)) throw_input(name, ": ", where, " is missing");
      H5::Attribute a = o->openAttribute(attr);
      const ElementClass got = class_of(a.getTypeClass());
      if (got != want)
        throw_input(name, ": ", where, " has ", to_string(got), " type, expected ",
                    to_string(want));
      return a;
    } catch (const H5::Exception& e) {
      fail_read(where, e);
    }
  }

  H5::Attribute open_scalar_attribute(const std::string& object, const std::string& attr,
                                      ElementClass want) const {
    H5::Attribute a = open_attribute(object, attr, want);
    const hssize_t n = a.getSpace().getSimpleExtentNpoints();
    if (n != 1)
      throw_input(name, ": attribute ", attr, " of ", normalize(object), " has ", n,
                  " values, expected one");
    return a;
  }

  // The CRC-32 of one attribute as File::seal_attributes describes it. The value bytes
  // are read in the attribute's own stored type, so no conversion touches them.
  std::uint32_t attribute_crc(hid_t object, const std::string& object_path,
                              const std::string& attr) const {
    const std::string where = cat("attribute ", attr, " of ", object_path);
    const Id a{H5Aopen(object, attr.c_str(), H5P_DEFAULT), H5Aclose};
    const Id type{a.id < 0 ? H5I_INVALID_HID : H5Aget_type(a.id), H5Tclose};
    const Id space{a.id < 0 ? H5I_INVALID_HID : H5Aget_space(a.id), H5Sclose};
    if (type.id < 0 || space.id < 0)
      throw_input(name, ": cannot read ", where, ": ", stack_detail());
    boost::crc_32_type crc;
    crc.process_bytes(attr.data(), attr.size());
    crc.process_byte(0);
    const H5T_class_t cls = H5Tget_class(type.id);
    const std::size_t size = H5Tget_size(type.id);
    const int rank = H5Sget_simple_extent_ndims(space.id);
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    if (rank > 0) H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
    const hssize_t points = H5Sget_simple_extent_npoints(space.id);
    if (rank < 0 || points < 0) throw_input(name, ": cannot read ", where, ": ", stack_detail());
    // The whole stored type (byte order and sign included), since HDF5 converts values
    // by it: a damaged type changes what is read without changing the stored bytes.
    std::size_t encoded = 0;
    if (H5Tencode(type.id, nullptr, &encoded) < 0)
      throw_input(name, ": cannot read ", where, ": ", stack_detail());
    std::vector<unsigned char> type_bytes(encoded);
    if (H5Tencode(type.id, type_bytes.data(), &encoded) < 0)
      throw_input(name, ": cannot read ", where, ": ", stack_detail());
    crc.process_bytes(type_bytes.data(), type_bytes.size());
    crc_number(crc, static_cast<std::uint64_t>(cls));
    crc_number(crc, size);
    crc_number(crc, static_cast<std::uint64_t>(rank));
    for (const hsize_t d : dims) crc_number(crc, d);
    const auto n = static_cast<std::size_t>(points);
    if (n == 0) return crc.checksum();
    if (cls == H5T_STRING && H5Tis_variable_str(type.id) > 0) {
      std::vector<char*> strings(n, nullptr);
      if (H5Aread(a.id, type.id, strings.data()) < 0)
        throw_input(name, ": cannot read ", where, ": ", stack_detail());
      for (char* str : strings) {
        const std::size_t len = str ? std::strlen(str) : 0;
        crc_number(crc, len);
        if (len > 0) crc.process_bytes(str, len);
      }
      H5Dvlen_reclaim(type.id, space.id, H5P_DEFAULT, strings.data());
    } else if (H5Tdetect_class(type.id, H5T_VLEN) == 0 &&
               H5Tdetect_class(type.id, H5T_REFERENCE) == 0) {
      std::vector<unsigned char> bytes(n * size);
      if (H5Aread(a.id, type.id, bytes.data()) < 0)
        throw_input(name, ": cannot read ", where, ": ", stack_detail());
      crc.process_bytes(bytes.data(), bytes.size());
    } else {
      throw_input(name, ": ", where, " is of a type the attribute checksum does not cover");
    }
    return crc.checksum();
  }

  // Names of the attributes the seal covers (all but the seal), sorted.
  std::vector<std::string> sealed_names(Object& o, const std::string& object_path) const {
    std::vector<std::string> names;
    try {
      const int n = o->getNumAttrs();
      for (int i = 0; i < n; ++i) {
        std::string a = o->openAttribute(static_cast<unsigned>(i)).getName();
        if (a != attributes_checksum) names.push_back(std::move(a));
      }
    } catch (const H5::Exception& e) {
      fail_read(cat("attributes of ", object_path), e);
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  static std::uint32_t names_crc(const std::vector<std::string>& names) {
    boost::crc_32_type crc;
    for (const std::string& n : names) {
      crc.process_bytes(n.data(), n.size());
      crc.process_byte(0);
    }
    return crc.checksum();
  }

  // The seal's values for the object's attributes as they are now.
  std::vector<std::uint32_t> seal_of(const std::string& object_path) const {
    Object o = open_object(object_path);
    const std::vector<std::string> names = sealed_names(o, object_path);
    std::vector<std::uint32_t> crcs;
    crcs.reserve(names.size() + 1);
    for (const std::string& a : names) crcs.push_back(attribute_crc(o->getId(), object_path, a));
    crcs.push_back(names_crc(names));
    return crcs;
  }

  // Replaces an existing attribute of that name.
  H5::Attribute new_attribute(const std::string& object, const std::string& attr,
                              const H5::DataType& type, const H5::DataSpace& space,
                              std::uint64_t bytes = 0) {
    reserve(bytes);
    auto o = open_object(object);
    if (o->attrExists(attr)) o->removeAttr(attr);
    return o->createAttribute(attr, type, space);
  }
};

File::File(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
File::File(File&&) noexcept = default;
File& File::operator=(File&&) noexcept = default;

File::~File() {
  if (!impl_ || impl_->closed) return;
  // A flush that fails (the disk filled up since the last write) marks the file broken
  // before H5Fclose could meet the same failure.
  if (!impl_->broken && impl_->writable) {
    try {
      impl_->file.flush(H5F_SCOPE_LOCAL);
    } catch (...) {
      impl_->mark_broken();
    }
  }
  if (impl_->broken) {
    (void)impl_.release(); // see Impl::broken: the handle is left to the operating system
    return;
  }
  try {
    impl_->file.close();
    impl_->release_reservation();
  } catch (...) {
    // Destructors must not throw; close() reports errors for callers who care.
  }
}

File File::open_read(const fs::path& file) {
  init_library();
  const std::string name = file.string();
  require_regular_file(file, "HDF5 file");
  bool is_hdf5 = false;
  try {
    is_hdf5 = H5::H5File::isHdf5(name);
  } catch (const H5::Exception&) {
    is_hdf5 = false;
  }
  if (!is_hdf5) throw_input(name, ": not an HDF5 file (no HDF5 signature)");
  check_global_heaps(file); // HDF5 1.10 trusts the sizes stored there (h5_heap_check.hpp)
  auto impl = std::make_unique<Impl>();
  impl->path = file;
  impl->name = name;
  try {
    impl->file = H5::H5File(name, H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    const std::string why = detail(e);
    if (why.find("lock file") != std::string::npos)
      throw_input(name, ": cannot lock the file (", why,
                  "); on file systems without locking set HDF5_USE_FILE_LOCKING=FALSE");
    throw_input(name, ": cannot open as HDF5, the file is truncated or corrupt (", why, ")");
  }
  return File(std::move(impl));
}

File File::open_rw(const fs::path& file) {
  // Same checks as for reading, then reopen with write access.
  {
    File probe = open_read(file);
    probe.close();
  }
  auto impl = std::make_unique<Impl>();
  impl->path = file;
  impl->name = file.string();
  try {
    impl->file = H5::H5File(impl->name, H5F_ACC_RDWR);
    impl->writable = true;
  } catch (const H5::Exception& e) {
    throw RuntimeError(cat(impl->name, ": cannot open for writing: ", detail(e)));
  }
  return File(std::move(impl));
}

File File::create(const fs::path& file) {
  init_library();
  auto impl = std::make_unique<Impl>();
  impl->path = file;
  impl->name = file.string();
  try {
    impl->file = H5::H5File(impl->name, H5F_ACC_TRUNC, untimed_file_plist());
    impl->writable = true;
  } catch (const H5::Exception& e) {
    throw RuntimeError(cat(impl->name, ": cannot create HDF5 file: ", detail(e)));
  }
  return File(std::move(impl));
}

const fs::path& File::path() const {
  return impl_->path;
}

void File::close() {
  if (impl_->closed) return;
  if (impl_->broken) throw_runtime(impl_->name, ": cannot close: an earlier write failed");
  try {
    if (impl_->writable) impl_->file.flush(H5F_SCOPE_LOCAL); // see ~File
    impl_->file.close();
    impl_->closed = true;
    impl_->release_reservation();
  } catch (const H5::Exception& e) {
    impl_->mark_broken();
    throw RuntimeError(cat(impl_->name, ": cannot close: ", detail(e)));
  }
}

bool File::exists(const std::string& object) const {
  return impl_->exists(object);
}

bool File::is_group(const std::string& object) const {
  return exists(object) && impl_->type_of(object) == H5O_TYPE_GROUP;
}

bool File::is_dataset(const std::string& object) const {
  return exists(object) && impl_->type_of(object) == H5O_TYPE_DATASET;
}

std::vector<std::string> File::children(const std::string& group) const {
  const std::string g = normalize(group);
  if (!exists(g)) throw_input(impl_->name, ": group ", g, " is missing");
  if (!is_group(g)) throw_input(impl_->name, ": ", g, " is not a group");
  std::vector<std::string> names;
  try {
    const H5::Group gr = impl_->file.openGroup(g);
    const hsize_t n = gr.getNumObjs();
    names.reserve(n);
    for (hsize_t i = 0; i < n; ++i) names.push_back(gr.getObjnameByIdx(i));
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("group ", g), e);
  }
  std::sort(names.begin(), names.end());
  return names;
}

void File::create_group(const std::string& group) {
  const std::string g = normalize(group);
  if (exists(g)) {
    if (!is_group(g))
      throw_runtime(impl_->name, ": cannot create group ", g, ": a dataset is there");
    return;
  }
  // Parent by parent rather than with HDF5's intermediate-group creation, which
  // would give the parents default (time-stamped) properties.
  const std::size_t slash = g.rfind('/');
  if (slash > 0) create_group(g.substr(0, slash));
  impl_->reserve(0);
  hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  hid_t id = H5I_INVALID_HID;
  if (gcpl >= 0 && H5Pset_obj_track_times(gcpl, false) >= 0)
    id = H5Gcreate2(impl_->file.getId(), g.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  const std::string why = id < 0 ? stack_detail() : std::string();
  if (gcpl >= 0) H5Pclose(gcpl);
  if (id < 0) {
    impl_->mark_broken();
    throw_runtime(impl_->name, ": cannot write group ", g, ": ", why);
  }
  H5Gclose(id);
}

void File::remove(const std::string& object) {
  const std::string p = normalize(object);
  try {
    impl_->file.unlink(p);
  } catch (const H5::Exception& e) {
    throw RuntimeError(cat(impl_->name, ": cannot remove ", p, ": ", detail(e)));
  }
}

void File::copy_object(const File& source, const std::string& object,
                       const std::string& destination) {
  const std::string from = normalize(object), to = normalize(destination);
  haddr_t source_size = 0; // all the source holds: a bound on what the copy can need
  if (H5Fget_eoa(source.impl_->file.getId(), &source_size) < 0) source_size = 0;
  impl_->reserve(source_size);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  const bool ok = lcpl >= 0 && H5Pset_create_intermediate_group(lcpl, 1) >= 0 &&
                  H5Ocopy(source.impl_->file.getId(), from.c_str(), impl_->file.getId(), to.c_str(),
                          H5P_DEFAULT, lcpl) >= 0;
  const std::string why = ok ? std::string() : stack_detail();
  if (lcpl >= 0) H5Pclose(lcpl);
  if (!ok) {
    impl_->mark_broken();
    throw RuntimeError(cat(impl_->name, ": cannot copy ", from, " of ", source.impl_->name, " to ",
                           to, ": ", why));
  }
}

void File::flush() {
  try {
    impl_->file.flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    impl_->mark_broken();
    throw RuntimeError(cat(impl_->name, ": cannot flush: ", detail(e)));
  }
}

void File::write(const std::string& dataset, std::span<const double> values) {
  write_raw(dataset, Kind::float64, values.data(), {Index(values.size())});
}
void File::write(const std::string& dataset, std::span<const std::int64_t> values) {
  write_raw(dataset, Kind::int64, values.data(), {Index(values.size())});
}
void File::write(const std::string& dataset, std::span<const std::uint8_t> values) {
  write_raw(dataset, Kind::uint8, values.data(), {Index(values.size())});
}

void File::write_raw(const std::string& dataset, Kind kind, const void* data,
                     const std::vector<Index>& dims) {
  const std::string p = normalize(dataset);
  if (exists(p)) remove(p);
  std::vector<hsize_t> extent(dims.begin(), dims.end());
  Index count = 1;
  for (const Index d : dims) count *= d;
  if (const std::size_t slash = p.rfind('/'); slash > 0) create_group(p.substr(0, slash));
  impl_->reserve(static_cast<std::uint64_t>(count) * (kind == Kind::uint8 ? 1 : 8));
  try {
    const H5::DataSpace space(static_cast<int>(extent.size()), extent.data());
    H5::DSetCreatPropList plist = untimed_dataset_plist();
    // The checksum needs chunked storage; an empty dataset has no data to check.
    if (count > 0) {
      const std::vector<hsize_t> chunk = chunk_shape(extent, file_type(kind).getSize());
      plist.setChunk(static_cast<int>(chunk.size()), chunk.data());
      plist.setFletcher32();
    }
    H5::DataSet ds = impl_->file.createDataSet(p, file_type(kind), space, plist);
    // HDF5 rejects a null buffer even for zero elements; the empty dataset is complete.
    if (count > 0) ds.write(data, memory_type(kind));
    // Closed here, where a failure (the disk is full) can be reported: the destructor
    // would only print it.
    ds.close();
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("dataset ", p), e);
  }
}

std::vector<Index> File::shape(const std::string& dataset) const {
  const std::string p = normalize(dataset);
  if (!is_dataset(p)) throw_input(impl_->name, ": dataset ", p, " is missing");
  try {
    const H5::DataSpace space = impl_->file.openDataSet(p).getSpace();
    const int rank = space.getSimpleExtentNdims();
    std::vector<hsize_t> d(static_cast<std::size_t>(rank));
    if (rank > 0) space.getSimpleExtentDims(d.data());
    return {d.begin(), d.end()};
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("dataset ", p), e);
  }
}

ElementClass File::element_class(const std::string& dataset) const {
  const std::string p = normalize(dataset);
  if (!is_dataset(p)) throw_input(impl_->name, ": dataset ", p, " is missing");
  try {
    return class_of(impl_->file.openDataSet(p).getTypeClass());
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("dataset ", p), e);
  }
}

ElementType File::element_type(const std::string& dataset) const {
  const std::string p = normalize(dataset);
  if (!is_dataset(p)) throw_input(impl_->name, ": dataset ", p, " is missing");
  try {
    const H5::DataSet ds = impl_->file.openDataSet(p);
    ElementType t;
    t.element_class = class_of(ds.getTypeClass());
    t.bytes = ds.getDataType().getSize();
    if (t.element_class == ElementClass::integer)
      t.is_signed = ds.getIntType().getSign() != H5T_SGN_NONE;
    return t;
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("dataset ", p), e);
  }
}

std::vector<Index> File::check_dataset(const std::string& dataset, Kind kind,
                                       const Shape& expected) const {
  const std::string p = normalize(dataset);
  const std::string& name = impl_->name;
  if (!exists(p)) throw_input(name, ": dataset ", p, " is missing");
  if (!is_dataset(p)) throw_input(name, ": ", p, " is a group, expected a dataset");
  const ElementClass got = element_class(p);
  if (got != wanted_class(kind))
    throw_input(name, ": dataset ", p, " has ", to_string(got), " elements, expected ",
                to_string(wanted_class(kind)));
  const std::vector<Index> dims = shape(p);
  bool ok = dims.size() == expected.size();
  for (std::size_t i = 0; ok && i < dims.size(); ++i)
    ok = expected[i].size < 0 || expected[i].size == dims[i];
  if (!ok)
    throw_input(name, ": dataset ", p, " has shape ", to_string(dims), ", expected ",
                to_string(expected));
  return dims;
}

void File::read_raw(const std::string& dataset, Kind kind, void* out, Index count) const {
  if (count == 0) return;
  const std::string p = normalize(dataset);
  try {
    const H5::DataSet ds = impl_->file.openDataSet(p);
    if (impl_->require_checksums && !has_fletcher32(ds.getId()))
      throw_input(impl_->name, ": dataset ", p,
                  " carries no checksum, though every dataset of this file should ",
                  changed_or_damaged);
    // Fletcher32 covers the data, not the stored type HDF5 converts it by (a flipped
    // byte-order bit would swap every value unnoticed): a file of ours holds exactly
    // the types we write.
    if (impl_->require_checksums && !(ds.getDataType() == file_type(kind)))
      throw_input(impl_->name, ": dataset ", p, " is not stored as ",
                  kind == Kind::float64 ? "little-endian float64"
                  : kind == Kind::int64 ? "little-endian int64"
                                        : "uint8",
                  " as this file's writer stores it ", changed_or_damaged);
    if (kind != Kind::uint8) {
      impl_->read_dataset(ds.getId(), memory_type(kind).getId(), out, p);
      return;
    }
    // Through int64 so that out-of-range values are reported, not clipped.
    std::vector<std::int64_t> wide(static_cast<std::size_t>(count));
    impl_->read_dataset(ds.getId(), H5::PredType::NATIVE_INT64.getId(), wide.data(), p);
    auto* bytes = static_cast<std::uint8_t*>(out);
    for (Index i = 0; i < count; ++i) {
      const std::int64_t v = wide[static_cast<std::size_t>(i)];
      if (v < 0 || v > 255)
        throw_input(impl_->name, ": dataset ", p, " holds ", v, " at flat index ", i,
                    ", expected values in [0, 255]");
      bytes[i] = static_cast<std::uint8_t>(v);
    }
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("dataset ", p), e);
  }
}

void File::require_checksums() {
  impl_->require_checksums = true;
}

bool File::has_checksum(const std::string& dataset) const {
  const std::string p = normalize(dataset);
  if (!is_dataset(p)) throw_input(impl_->name, ": dataset ", p, " is missing");
  try {
    return has_fletcher32(impl_->file.openDataSet(p).getId());
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("dataset ", p), e);
  }
}

void File::seal_attributes(const std::string& object) {
  const std::string p = normalize(object);
  std::vector<std::uint32_t> crcs;
  try {
    crcs = impl_->seal_of(p);
  } catch (const InputError& e) {
    // What we just wrote cannot be read back: a writing failure, not the user's file.
    throw RuntimeError(e.what());
  }
  try {
    const hsize_t n = crcs.size();
    impl_->new_attribute(p, attributes_checksum, H5::PredType::STD_U32LE, H5::DataSpace(1, &n))
        .write(H5::PredType::NATIVE_UINT32, crcs.data());
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", attributes_checksum, " of ", p), e);
  }
}

bool File::verify_attributes(const std::string& object) const {
  const std::string p = normalize(object);
  auto o = impl_->open_object(p);
  const std::string where = cat("attribute ", attributes_checksum, " of ", p);
  std::vector<std::uint32_t> stored;
  try {
    if (!o->attrExists(attributes_checksum)) return false;
    const H5::Attribute a = o->openAttribute(attributes_checksum);
    const H5::DataSpace space = a.getSpace();
    if (a.getTypeClass() != H5T_INTEGER || a.getDataType().getSize() != 4 ||
        space.getSimpleExtentNdims() != 1)
      throw_input(impl_->name, ": ", where, " is not a list of CRC-32 values ", changed_or_damaged);
    stored.resize(static_cast<std::size_t>(space.getSimpleExtentNpoints()));
    if (!stored.empty()) a.read(H5::PredType::NATIVE_UINT32, stored.data());
  } catch (const H5::Exception& e) {
    impl_->fail_read(where, e);
  }
  const std::vector<std::string> names = impl_->sealed_names(o, p);
  if (stored.size() != names.size() + 1 || stored.back() != Impl::names_crc(names))
    throw_input(impl_->name, ": the attributes of ", p,
                " fail their checksum: they are not the set of names that was sealed ",
                changed_or_damaged);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (impl_->attribute_crc(o->getId(), p, names[i]) != stored[i])
      throw_input(impl_->name, ": attribute ", names[i], " of ", p, " fails its checksum ",
                  changed_or_damaged);
  return true;
}

void File::seal_tree(const std::string& group) {
  const std::string g = normalize(group);
  const auto seal_if_any = [&](const std::string& p) {
    Impl::Object o = impl_->open_object(p);
    if (!impl_->sealed_names(o, p).empty()) seal_attributes(p);
  };
  seal_if_any(g);
  for (const std::string& child : children(g)) {
    const std::string p = g == "/" ? "/" + child : g + "/" + child;
    if (is_group(p))
      seal_tree(p);
    else
      seal_if_any(p);
  }
}

void File::verify_tree(const std::string& group, bool read_data) const {
  const std::string g = normalize(group);
  const auto check_attributes = [&](const std::string& p) {
    Impl::Object o = impl_->open_object(p);
    if (!verify_attributes(p) && !impl_->sealed_names(o, p).empty())
      throw_input(impl_->name, ": the attributes of ", p, " carry no checksum, though they should ",
                  changed_or_damaged);
  };
  check_attributes(g);
  for (const std::string& child : children(g)) {
    const std::string p = g == "/" ? "/" + child : g + "/" + child;
    if (is_group(p)) {
      verify_tree(p, read_data);
      continue;
    }
    check_attributes(p);
    try {
      const H5::DataSet ds = impl_->file.openDataSet(p);
      const hssize_t points = ds.getSpace().getSimpleExtentNpoints();
      if (points <= 0) continue;
      if (!has_fletcher32(ds.getId()))
        throw_input(impl_->name, ": dataset ", p,
                    " carries no checksum, though every dataset of this file should ",
                    changed_or_damaged);
      if (!read_data) continue;
      // In its stored type: no conversion, just the filter pipeline that checks the sum.
      // (Only numbers are written here; other kinds of data are left to their readers.)
      const H5::DataType type = ds.getDataType();
      if (type.detectClass(H5T_VLEN) || type.detectClass(H5T_STRING)) continue;
      std::vector<unsigned char> bytes(static_cast<std::size_t>(points) * type.getSize());
      impl_->read_dataset(ds.getId(), type.getId(), bytes.data(), p);
    } catch (const H5::Exception& e) {
      impl_->fail_read(cat("dataset ", p), e);
    }
  }
}

bool File::has_attribute(const std::string& object, const std::string& name) const {
  auto o = impl_->open_object(object);
  try {
    return o->attrExists(name);
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attributes of ", normalize(object)), e);
  }
}

std::vector<std::string> File::attribute_names(const std::string& object) const {
  auto o = impl_->open_object(object);
  std::vector<std::string> names;
  try {
    const int n = o->getNumAttrs();
    for (int i = 0; i < n; ++i)
      names.push_back(o->openAttribute(static_cast<unsigned>(i)).getName());
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attributes of ", normalize(object)), e);
  }
  std::sort(names.begin(), names.end());
  return names;
}

ElementClass File::attribute_class(const std::string& object, const std::string& name) const {
  auto o = impl_->open_object(object);
  const std::string where = cat("attribute ", name, " of ", normalize(object));
  try {
    if (!o->attrExists(name)) throw_input(impl_->name, ": ", where, " is missing");
    return class_of(o->openAttribute(name).getTypeClass());
  } catch (const H5::Exception& e) {
    impl_->fail_read(where, e);
  }
}

void File::write_attribute(const std::string& object, const std::string& name, double value) {
  try {
    impl_->new_attribute(object, name, file_type(Kind::float64), H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_DOUBLE, &value);
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", name, " of ", normalize(object)), e);
  }
}

void File::write_attribute(const std::string& object, const std::string& name, std::int64_t value) {
  try {
    impl_->new_attribute(object, name, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_INT64, &value);
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", name, " of ", normalize(object)), e);
  }
}

void File::write_attribute(const std::string& object, const std::string& name,
                           std::uint64_t value) {
  try {
    impl_->new_attribute(object, name, H5::PredType::STD_U64LE, H5::DataSpace(H5S_SCALAR))
        .write(H5::PredType::NATIVE_UINT64, &value);
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", name, " of ", normalize(object)), e);
  }
}

void File::write_attribute(const std::string& object, const std::string& name,
                           const std::string& value) {
  try {
    const H5::StrType type = utf8_string_type();
    impl_->new_attribute(object, name, type, H5::DataSpace(H5S_SCALAR), value.size())
        .write(type, value);
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", name, " of ", normalize(object)), e);
  }
}

void File::write_attribute(const std::string& object, const std::string& name,
                           std::span<const double> values) {
  try {
    const hsize_t n = values.size();
    H5::Attribute a =
        impl_->new_attribute(object, name, file_type(Kind::float64), H5::DataSpace(1, &n));
    if (n > 0) a.write(H5::PredType::NATIVE_DOUBLE, values.data());
  } catch (const H5::Exception& e) {
    impl_->fail_write(cat("attribute ", name, " of ", normalize(object)), e);
  }
}

void File::remove_attribute(const std::string& object, const std::string& name) {
  auto o = impl_->open_object(object);
  try {
    o->removeAttr(name);
  } catch (const H5::Exception& e) {
    throw RuntimeError(cat(impl_->name, ": cannot remove attribute ", name, " of ",
                           normalize(object), ": ", detail(e)));
  }
}

double File::read_attribute_double(const std::string& object, const std::string& name) const {
  const H5::Attribute a = impl_->open_scalar_attribute(object, name, ElementClass::floating);
  double v = 0.0;
  try {
    a.read(H5::PredType::NATIVE_DOUBLE, &v);
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attribute ", name, " of ", normalize(object)), e);
  }
  return v;
}

std::int64_t File::read_attribute_int64(const std::string& object, const std::string& name) const {
  const H5::Attribute a = impl_->open_scalar_attribute(object, name, ElementClass::integer);
  std::int64_t v = 0;
  bool is_unsigned = false;
  try {
    is_unsigned = a.getIntType().getSign() == H5T_SGN_NONE;
    if (is_unsigned) {
      std::uint64_t u = 0;
      a.read(H5::PredType::NATIVE_UINT64, &u);
      if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        throw_input(impl_->name, ": attribute ", name, " of ", normalize(object), " = ", u,
                    " does not fit a signed 64-bit integer");
      v = static_cast<std::int64_t>(u);
    } else {
      a.read(H5::PredType::NATIVE_INT64, &v);
    }
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attribute ", name, " of ", normalize(object)), e);
  }
  return v;
}

std::uint64_t File::read_attribute_uint64(const std::string& object,
                                          const std::string& name) const {
  const H5::Attribute a = impl_->open_scalar_attribute(object, name, ElementClass::integer);
  std::uint64_t v = 0;
  try {
    if (a.getIntType().getSign() == H5T_SGN_NONE) {
      a.read(H5::PredType::NATIVE_UINT64, &v);
    } else {
      std::int64_t s = 0;
      a.read(H5::PredType::NATIVE_INT64, &s);
      if (s < 0)
        throw_input(impl_->name, ": attribute ", name, " of ", normalize(object), " = ", s,
                    " is negative, expected an unsigned integer");
      v = static_cast<std::uint64_t>(s);
    }
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attribute ", name, " of ", normalize(object)), e);
  }
  return v;
}

std::string File::read_attribute_string(const std::string& object, const std::string& name) const {
  const H5::Attribute a = impl_->open_scalar_attribute(object, name, ElementClass::string);
  std::string v;
  try {
    // The attribute's own type: variable-length or fixed-length alike.
    a.read(a.getStrType(), v);
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attribute ", name, " of ", normalize(object)), e);
  }
  return v;
}

std::vector<double> File::read_attribute_doubles(const std::string& object, const std::string& name,
                                                 const Dim& n) const {
  const H5::Attribute a = impl_->open_attribute(object, name, ElementClass::floating);
  std::vector<double> v;
  try {
    const H5::DataSpace space = a.getSpace();
    const int rank = space.getSimpleExtentNdims();
    std::vector<hsize_t> d(static_cast<std::size_t>(rank));
    if (rank > 0) space.getSimpleExtentDims(d.data());
    if (rank != 1 || (n.size >= 0 && Index(d[0]) != n.size))
      throw_input(impl_->name, ": attribute ", name, " of ", normalize(object), " has shape ",
                  to_string(std::vector<Index>(d.begin(), d.end())), ", expected ",
                  to_string(Shape{n}));
    v.resize(d[0]);
    if (!v.empty()) a.read(H5::PredType::NATIVE_DOUBLE, v.data());
  } catch (const H5::Exception& e) {
    impl_->fail_read(cat("attribute ", name, " of ", normalize(object)), e);
  }
  return v;
}

} // namespace fdem::h5
