#include "shared/io/packing.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace fdem {

namespace {

const std::set<std::string>& reserved_attributes() {
  static const std::set<std::string> names{
      "seed",    "radius_mean", "radius_spread", "volume_fraction", "coordination_mean",
      "version", "config"};
  return names;
}

// "rows a and b are both (i, j)" for the first repeated pair, or "". Sorting
// (i, j) packed into one 64-bit key is several times faster than sorting
// index triples, which matters at millions of bonds; indices are < 2^32 here
// (checked by the caller's 0 <= i < j < N, N < 2^32 in any real packing).
std::string repeated_pair(const MatX2i& pairs) {
  const Index m = pairs.rows();
  std::vector<std::uint64_t> keys(static_cast<std::size_t>(m));
  for (Index k = 0; k < m; ++k) {
    if (pairs(k, 1) >= (Index(1) << 32)) return {}; // not representable; never in practice
    keys[std::size_t(k)] = (std::uint64_t(pairs(k, 0)) << 32) | std::uint64_t(pairs(k, 1));
  }
  std::sort(keys.begin(), keys.end());
  const auto twice = std::adjacent_find(keys.begin(), keys.end());
  if (twice == keys.end()) return {};
  const Index i = Index(*twice >> 32), j = Index(*twice & 0xffffffffu);
  Index first = -1;
  for (Index k = 0; k < m; ++k) {
    if (pairs(k, 0) != i || pairs(k, 1) != j) continue;
    if (first < 0) {
      first = k;
      continue;
    }
    return cat("dataset /bonds/pairs rows ", first, " and ", k, " are both (", i, ", ", j,
               "), each pair must appear once");
  }
  return {};
}

// The content rules of the packing file (packing.hpp) beyond shapes and types. Returns what is
// wrong (naming the dataset), or an empty string. Shared by the writer (a bug
// in the caller) and the reader (a bad file).
std::string content_problem(const Packing& p) {
  const Index n = p.position.rows();
  if (p.radius.size() != n)
    return cat("dataset /particles/radius has ", p.radius.size(), " values, expected N=", n);
  if (Index(p.on_boundary.size()) != n)
    return cat("dataset /particles/on_boundary has ", p.on_boundary.size(),
               " values, expected N=", n);
  for (Index i = 0; i < n; ++i)
    if (!p.position.row(i).allFinite())
      return cat("dataset /particles/position row ", i, " is not finite");
  for (Index i = 0; i < n; ++i)
    if (!(std::isfinite(p.radius[i]) && p.radius[i] > 0.0))
      return cat("dataset /particles/radius holds ", p.radius[i], " at particle ", i,
                 ", expected a finite radius > 0");
  for (Index i = 0; i < n; ++i)
    if (p.on_boundary[std::size_t(i)] > 1)
      return cat("dataset /particles/on_boundary holds ", int(p.on_boundary[std::size_t(i)]),
                 " at particle ", i, ", expected 0 or 1");

  for (Index k = 0; k < p.pairs.rows(); ++k) {
    const Index i = p.pairs(k, 0), j = p.pairs(k, 1);
    if (!(0 <= i && i < j && j < n))
      return cat("dataset /bonds/pairs row ", k, " is (", i, ", ", j,
                 "), expected 0 <= i < j < N=", n);
  }
  if (const std::string dup = repeated_pair(p.pairs); !dup.empty()) return dup;

  const Index v = p.shell.vertices.rows();
  for (Index i = 0; i < v; ++i)
    if (!p.shell.vertices.row(i).allFinite())
      return cat("dataset /shell/vertices row ", i, " is not finite");
  for (Index t = 0; t < p.shell.triangles.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const Index idx = p.shell.triangles(t, c);
      if (idx < 0 || idx >= v)
        return cat("dataset /shell/triangles row ", t, " holds vertex index ", idx,
                   ", expected 0 <= index < V=", v);
    }
  return {};
}

} // namespace

void write_packing(const std::filesystem::path& file, const Packing& packing) {
  if (const std::string problem = content_problem(packing); !problem.empty())
    throw_runtime("write_packing ", file.string(), ": inconsistent packing: ", problem);
  for (const auto& [name, value] : packing.meta.quality)
    if (reserved_attributes().count(name) != 0)
      throw_runtime("write_packing ", file.string(), ": quality entry '", name,
                    "' collides with a reserved attribute on /");

  write_atomically(file, [&](const std::filesystem::path& tmp) {
    h5::File f = h5::File::create(tmp);
    f.write("/particles/position", packing.position);
    f.write("/particles/radius", packing.radius);
    f.write("/particles/on_boundary", std::span<const std::uint8_t>(packing.on_boundary));
    // The .xdmf view's vertex list lives here, so the XML stays small at any N.
    std::vector<std::int64_t> ids(static_cast<std::size_t>(packing.num_particles()));
    std::iota(ids.begin(), ids.end(), std::int64_t{0});
    f.write("/particles/vertex_ids", std::span<const std::int64_t>(ids));
    f.write("/bonds/pairs", packing.pairs);
    f.write("/shell/vertices", packing.shell.vertices);
    f.write("/shell/triangles", packing.shell.triangles);

    const PackingMeta& m = packing.meta;
    f.write_attribute("/", "seed", std::uint64_t(m.seed));
    f.write_attribute("/", "radius_mean", m.radius_mean);
    f.write_attribute("/", "radius_spread", m.radius_spread);
    f.write_attribute("/", "volume_fraction", m.volume_fraction);
    f.write_attribute("/", "coordination_mean", m.coordination_mean);
    f.write_attribute("/", "version", m.version);
    f.write_attribute("/", "config", m.config);
    for (const auto& [name, value] : m.quality) f.write_attribute("/", name, value);
    f.seal_attributes("/");
    f.close();
  });
}

Packing read_packing(const std::filesystem::path& file) {
  h5::File f = h5::File::open_read(file);
  // A sealed file was written with checksums throughout; a packing from before them
  // (packing.hpp) is still read, as it was, but cannot be checked.
  if (f.verify_attributes("/"))
    f.require_checksums();
  else
    log::warn(file.string(), ": packing written without checksums (by an older cooker): its ",
              "values cannot be checked for damage; cook it again to add them");
  Packing p;
  p.position = f.read_matrix<double, 3>("/particles/position", "N", 3);
  const Index n = p.position.rows();
  const std::vector<double> radius = f.read_vector<double>("/particles/radius", {"N", n});
  p.radius = Eigen::Map<const Eigen::VectorXd>(radius.data(), Index(radius.size()));
  p.on_boundary = f.read_vector<std::uint8_t>("/particles/on_boundary", {"N", n});
  p.pairs = f.read_matrix<std::int64_t, 2>("/bonds/pairs", "M", 2);
  p.shell.vertices = f.read_matrix<double, 3>("/shell/vertices", "V", 3);
  p.shell.triangles = f.read_matrix<std::int64_t, 3>("/shell/triangles", "T", 3);

  PackingMeta& m = p.meta;
  m.seed = f.read_attribute_uint64("/", "seed");
  m.radius_mean = f.read_attribute_double("/", "radius_mean");
  m.radius_spread = f.read_attribute_double("/", "radius_spread");
  m.volume_fraction = f.read_attribute_double("/", "volume_fraction");
  m.coordination_mean = f.read_attribute_double("/", "coordination_mean");
  m.version = f.read_attribute_string("/", "version");
  m.config = f.read_attribute_string("/", "config");
  // Every other floating-point attribute on / is a quality figure.
  for (const std::string& name : f.attribute_names("/"))
    if (reserved_attributes().count(name) == 0 &&
        f.attribute_class("/", name) == h5::ElementClass::floating)
      m.quality[name] = f.read_attribute_double("/", name);

  if (const std::string problem = content_problem(p); !problem.empty())
    throw_input(file.string(), ": ", problem);
  return p;
}

} // namespace fdem
