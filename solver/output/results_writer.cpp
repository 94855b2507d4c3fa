#include "solver/output/results_writer.hpp"

#include "shared/io/atomic_file.hpp"
#include "shared/io/h5.hpp"
#include "shared/io/text.hpp"
#include "shared/io/xdmf.hpp"
#include "shared/util/error.hpp"
#include "solver/common/state_archive.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <span>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace fdem {

namespace fs = std::filesystem;

namespace {

constexpr const char* format_name = "fdem solver results";
constexpr std::int64_t format_version = 1;

// A name becomes an HDF5 link name (/history/reaction/<name>), so it must be one.
bool valid_link_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

std::string frame_group(Index k) {
  return "/frames/" + std::to_string(k);
}

constexpr const char* vertex_ids_dataset = "/xdmf/vertex_ids";

// What the .xdmf needs to know of a frame besides what the file says.
struct FrameInfo {
  double time = 0.0;
  ElementType fe_type = ElementType::H8;
  bool has_fe = false;
  bool has_de = false;
  bool has_beams = false;
};

} // namespace

struct ResultsWriter::Impl {
  fs::path dir;
  fs::path partial;
  ResultsMeta meta;
  std::optional<h5::File> file;
  std::vector<FrameInfo> frames;
  std::vector<HistoryRow> history;
  std::vector<EventRecord> events;
  bool finished = false;

  std::string where() const { return cat("results writer ", dir.string()); }

  void check_open(const char* what) const {
    if (finished) throw_runtime(where(), ": ", what, " after finish()");
  }

  void check_frame(const FrameData& f) const {
    const std::string at = cat(where(), ": frame ", frames.size(), " (t=", f.time, ")");
    if (!std::isfinite(f.time)) throw_runtime(at, ": time is not finite");
    if (!frames.empty() && !(f.time > frames.back().time))
      throw_runtime(at, ": time does not follow the previous frame's t=", frames.back().time,
                    ", frame times must increase strictly");

    const Index n = f.fe_nodes.rows(), e = f.fe_elements.rows();
    const int npe = nodes_per_element(f.fe_type);
    if (f.fe_displacement.rows() != n)
      throw_runtime(at, ": fe_displacement has ", f.fe_displacement.rows(),
                    " rows, expected one per FE node (", n, ")");
    if (e > 0 && f.fe_elements.cols() != npe)
      throw_runtime(at, ": fe_elements has ", f.fe_elements.cols(), " columns, expected ", npe,
                    " for ", to_string(f.fe_type));
    if (f.fe_max_principal_strain.size() != e)
      throw_runtime(at, ": fe_max_principal_strain has ", f.fe_max_principal_strain.size(),
                    " values, expected one per FE element (", e, ")");
    for (Index i = 0; i < e; ++i)
      for (int c = 0; c < npe; ++c)
        if (const Index v = f.fe_elements(i, c); v < 0 || v >= n)
          throw_runtime(at, ": fe_elements row ", i, " holds node ", v,
                        ", expected 0 <= node < n=", n);

    const Index nd = f.de_position.rows(), m = f.beam_pairs.rows();
    if (f.de_radius.size() != nd || f.de_velocity.rows() != nd || f.de_rotation.rows() != nd)
      throw_runtime(at, ": DE arrays disagree: ", nd, " positions, ", f.de_radius.size(),
                    " radii, ", f.de_velocity.rows(), " velocities, ", f.de_rotation.rows(),
                    " rotations");
    if (Index(f.de_coupled.size()) != nd)
      throw_runtime(at, ": de_coupled has ", f.de_coupled.size(), " flags, expected one per DE (",
                    nd, ")");
    if (Index(f.beam_broken.size()) != m)
      throw_runtime(at, ": beam_broken has ", f.beam_broken.size(),
                    " flags, expected one per beam (", m, ")");
    if (f.beam_axial_strain.size() != m)
      throw_runtime(at, ": beam_axial_strain has ", f.beam_axial_strain.size(),
                    " values, expected one per beam (", m, ")");
    for (Index b = 0; b < m; ++b) {
      const Index i = f.beam_pairs(b, 0), j = f.beam_pairs(b, 1);
      if (i < 0 || i >= nd || j < 0 || j >= nd || i == j)
        throw_runtime(at, ": beam_pairs row ", b, " is (", i, ", ", j,
                      "), expected two different DEs in [0, N=", nd, ")");
      if (f.beam_broken[std::size_t(b)] > 1)
        throw_runtime(at, ": beam_broken holds ", int(f.beam_broken[std::size_t(b)]), " for beam ",
                      b, ", expected 0 or 1");
    }
  }

  void check_history(const HistoryRow& row) const {
    const std::string at = cat(where(), ": history row ", history.size(), " (t=", row.time, ")");
    if (!std::isfinite(row.time)) throw_runtime(at, ": time is not finite");
    if (!history.empty() && !(row.time > history.back().time))
      throw_runtime(at, ": time does not follow the previous row's t=", history.back().time,
                    ", history times must increase strictly");
    std::set<std::string> seen;
    for (const auto& [name, force] : row.reaction)
      if (!valid_link_name(name) || !seen.insert(name).second)
        throw_runtime(at, ": reaction name '", name,
                      "' is empty, repeated or holds '/' (it names a dataset)");
    seen.clear();
    for (const auto& [name, values] : row.series)
      if (!valid_link_name(name) || !seen.insert(name).second)
        throw_runtime(at, ": series name '", name,
                      "' is empty, repeated or holds '/' (it names a dataset)");
    if (history.empty()) return;

    // Every row has the first row's columns, so each name is one (T, k) dataset.
    const HistoryRow& first = history.front();
    if (row.reaction.size() != first.reaction.size())
      throw_runtime(at, ": ", row.reaction.size(), " reactions, the first row has ",
                    first.reaction.size());
    for (std::size_t i = 0; i < row.reaction.size(); ++i)
      if (row.reaction[i].first != first.reaction[i].first)
        throw_runtime(at, ": reaction ", i, " is '", row.reaction[i].first,
                      "', the first row has '", first.reaction[i].first, "'");
    if (row.series.size() != first.series.size())
      throw_runtime(at, ": ", row.series.size(), " series, the first row has ",
                    first.series.size());
    for (std::size_t i = 0; i < row.series.size(); ++i) {
      const auto& [name, values] = row.series[i];
      if (name != first.series[i].first)
        throw_runtime(at, ": series ", i, " is '", name, "', the first row has '",
                      first.series[i].first, "'");
      if (values.size() != first.series[i].second.size())
        throw_runtime(at, ": series '", name, "' has ", values.size(),
                      " values, the first row has ", first.series[i].second.size());
    }
  }

  void write_frame(const FrameData& f) {
    h5::File& h = *file;
    const std::string g = frame_group(Index(frames.size()));
    h.create_group(g);
    h.write_attribute(g, "time", f.time);
    FrameInfo info{f.time, f.fe_type, f.fe_elements.rows() > 0, f.de_position.rows() > 0,
                   f.beam_pairs.rows() > 0};
    // Every frame holds all three parts, empty where there is nothing, so a viewer's
    // pipeline set up on one frame finds the same blocks in the next.
    const MatX3d fe_position = f.fe_nodes + f.fe_displacement;
    MatXi elements = f.fe_elements;
    if (elements.rows() == 0) elements.resize(0, f.fe_type == ElementType::H8 ? 8 : 4);
    h.write(g + "/fe/nodes", f.fe_nodes);
    h.write(g + "/fe/displacement", f.fe_displacement);
    h.write(g + "/fe/position", fe_position);
    h.write(g + "/fe/elements", elements);
    h.write(g + "/fe/max_principal_strain", f.fe_max_principal_strain);
    h.write(g + "/de/position", f.de_position);
    h.write(g + "/de/radius", f.de_radius);
    h.write(g + "/de/diameter", Eigen::VectorXd(2.0 * f.de_radius));
    h.write(g + "/de/velocity", f.de_velocity);
    h.write(g + "/de/rotation", f.de_rotation);
    h.write(g + "/de/rotation_vector", rotation_vectors(f.de_rotation));
    h.write(g + "/de/coupled", std::span<const std::uint8_t>(f.de_coupled));
    h.write(g + "/beams/pairs", f.beam_pairs);
    h.write(g + "/beams/broken", std::span<const std::uint8_t>(f.beam_broken));
    h.write(g + "/beams/axial_strain", f.beam_axial_strain);
    frames.push_back(info);
  }

  // θ = angle × axis of each unit quaternion row (w, x, y, z).
  static MatX3d
  rotation_vectors(const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& q) {
    MatX3d theta(q.rows(), 3);
    for (Index p = 0; p < q.rows(); ++p)
      theta.row(p) =
          rotation_vector_from_quat(Quat(q(p, 0), q(p, 1), q(p, 2), q(p, 3))).transpose();
    return theta;
  }

  // The ids 0, 1, 2, … the .xdmf lists DE vertices from (a hyperslab per frame, not a
  // list per frame), as many as the largest DE count of a frame.
  void write_vertex_ids() {
    h5::File& h = *file;
    Index most = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const std::string d = frame_group(Index(k)) + "/de/position";
      if (h.exists(d)) most = std::max(most, h.shape(d)[0]);
    }
    std::vector<std::int64_t> ids(static_cast<std::size_t>(most));
    for (Index i = 0; i < most; ++i) ids[static_cast<std::size_t>(i)] = i;
    h.write(vertex_ids_dataset, std::span<const std::int64_t>(ids));
  }

  void write_history() {
    h5::File& h = *file;
    const Index t = Index(history.size());
    std::vector<double> time, kinetic, elastic, dissipated, work;
    for (const HistoryRow& r : history) {
      time.push_back(r.time);
      kinetic.push_back(r.energy_kinetic);
      elastic.push_back(r.energy_elastic);
      dissipated.push_back(r.energy_dissipated);
      work.push_back(r.work_external);
    }
    h.write("/history/time", std::span<const double>(time));
    h.write("/history/energy_kinetic", std::span<const double>(kinetic));
    h.write("/history/energy_elastic", std::span<const double>(elastic));
    h.write("/history/energy_dissipated", std::span<const double>(dissipated));
    h.write("/history/work_external", std::span<const double>(work));
    h.create_group("/history/reaction");
    h.create_group("/history/series");
    if (history.empty()) return;
    const HistoryRow& first = history.front();
    for (std::size_t i = 0; i < first.reaction.size(); ++i) {
      MatX3d force(t, 3);
      for (Index r = 0; r < t; ++r) force.row(r) = history[std::size_t(r)].reaction[i].second;
      h.write("/history/reaction/" + first.reaction[i].first, force);
    }
    for (std::size_t i = 0; i < first.series.size(); ++i) {
      const Index k = Index(first.series[i].second.size());
      h5::RowMatrix<double> values(t, k);
      for (Index r = 0; r < t; ++r)
        for (Index c = 0; c < k; ++c)
          values(r, c) = history[std::size_t(r)].series[i].second[std::size_t(c)];
      h.write("/history/series/" + first.series[i].first, values);
    }
  }

  void write_events() {
    h5::File& h = *file;
    const auto column = [&](const char* name, auto member) {
      using T = std::decay_t<decltype(events.front().*member)>;
      using Stored = std::conditional_t<std::is_floating_point_v<T>, double, std::int64_t>;
      std::vector<Stored> values;
      for (const EventRecord& e : events) values.push_back(Stored(e.*member));
      h.write(cat("/events/", name), std::span<const Stored>(values));
    };
    h.create_group("/events");
    column("time", &EventRecord::time);
    column("elements_removed", &EventRecord::elements_removed);
    column("des_added", &EventRecord::des_added);
    column("beams_added", &EventRecord::beams_added);
    column("seconds_packing", &EventRecord::seconds_packing);
    column("seconds_transfer", &EventRecord::seconds_transfer);
    column("seconds_correction", &EventRecord::seconds_correction);
    column("seconds_factorisation", &EventRecord::seconds_factorisation);
    column("energy_jump", &EventRecord::energy_jump);
  }

  // References are read back from the finished file (xdmf_ref), so the XML cannot
  // disagree with the data.
  // The XML for `xdmf_path`, read from the closed .partial, naming `h5_path` (which the
  // .partial becomes).
  // The grids of every frame, read back from the closed .partial, naming `h5_path` (which
  // the .partial becomes). Frames written before every frame held all three parts (a run
  // resumed from an older checkpoint) show what they hold.
  XdmfWriter xdmf_grids(const fs::path& h5_path) const {
    const h5::File h = h5::File::open_read(partial);
    const auto ref = [&](const std::string& dataset) {
      XdmfDataRef r = fdem::xdmf_ref(h, dataset);
      r.file = h5_path;
      return r;
    };
    const auto attribute = [&](XdmfGrid& grid, const char* name, XdmfCenter center,
                               const std::string& dataset, const char* unit) {
      if (h.exists(dataset)) grid.attributes.push_back({name, center, ref(dataset), unit});
    };
    const std::optional<XdmfDataRef> vertex_ids =
        h.exists(vertex_ids_dataset) ? std::optional(ref(vertex_ids_dataset)) : std::nullopt;
    XdmfWriter w;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const FrameInfo& info = frames[k];
      const std::string g = frame_group(Index(k));
      w.begin_time_step(info.time);
      if (h.exists(g + "/fe/elements")) {
        XdmfGrid fe{"fe",
                    info.fe_type == ElementType::H8 ? XdmfTopology::hexahedron
                                                    : XdmfTopology::tetrahedron,
                    ref(h.exists(g + "/fe/position") ? g + "/fe/position" : g + "/fe/nodes"),
                    ref(g + "/fe/elements"),
                    {},
                    {}};
        attribute(fe, "displacement", XdmfCenter::node, g + "/fe/displacement", "m");
        attribute(fe, "reference_position", XdmfCenter::node, g + "/fe/nodes", "m");
        attribute(fe, "max_principal_strain", XdmfCenter::cell, g + "/fe/max_principal_strain",
                  "1");
        w.add_grid(std::move(fe));
      }
      if (h.exists(g + "/de/position")) {
        const XdmfDataRef centres = ref(g + "/de/position");
        XdmfGrid de{"de", XdmfTopology::polyvertex, centres, std::nullopt, {}, vertex_ids};
        attribute(de, "radius", XdmfCenter::node, g + "/de/radius", "m");
        attribute(de, "diameter", XdmfCenter::node, g + "/de/diameter", "m");
        attribute(de, "velocity", XdmfCenter::node, g + "/de/velocity", "m/s");
        attribute(de, "rotation", XdmfCenter::node, g + "/de/rotation", "1");
        attribute(de, "rotation_vector", XdmfCenter::node, g + "/de/rotation_vector", "rad");
        attribute(de, "coupled", XdmfCenter::node, g + "/de/coupled", "1");
        w.add_grid(std::move(de));
        if (h.exists(g + "/beams/pairs") && (info.has_beams || h.exists(g + "/de/diameter"))) {
          XdmfGrid beams{"beams", XdmfTopology::polyline, centres, ref(g + "/beams/pairs"), {}, {}};
          attribute(beams, "broken", XdmfCenter::cell, g + "/beams/broken", "1");
          attribute(beams, "axial_strain", XdmfCenter::cell, g + "/beams/axial_strain", "1");
          w.add_grid(std::move(beams));
        }
      }
    }
    return w;
  }
};

// The .xdmf files of a run: results.xdmf with the three parts as named blocks, and one
// file per part (results_fe.xdmf, …), which every ParaView reader opens as one dataset.
std::vector<std::pair<fs::path, std::string>> xdmf_files(const XdmfWriter& w, const fs::path& dir) {
  std::vector<std::pair<fs::path, std::string>> out;
  const bool complete = w.num_time_steps() > 0 && w.every_step_has("fe") &&
                        w.every_step_has("de") && w.every_step_has("beams");
  out.emplace_back(
      dir / "results.xdmf",
      w.xml(dir / "results.xdmf", complete ? XdmfLayout::by_grid : XdmfLayout::by_step));
  if (complete)
    for (const char* part : {"fe", "de", "beams"}) {
      const fs::path file = dir / cat("results_", part, ".xdmf");
      out.emplace_back(file, w.xml_of_grid(file, part));
    }
  return out;
}

ResultsWriter::ResultsWriter(fs::path out_dir, ResultsMeta meta) : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir))
    throw_input("cannot create output directory ", out_dir.string(), ": ",
                ec ? ec.message() : std::string("a file of that name is in the way"));
  impl_->dir = std::move(out_dir);
  impl_->partial = impl_->dir / "results.h5.partial";
  impl_->meta = std::move(meta);
  // A stopped run's frames; previous complete results stay until finish() replaces them.
  fs::remove(impl_->partial, ec);
  impl_->file.emplace(h5::File::create(impl_->partial));
  try {
    h5::File& h = *impl_->file;
    h.write_attribute("/", "format", format_name);
    h.write_attribute("/", "format_version", format_version);
    h.write_attribute("/", "version", impl_->meta.version);
    h.write_attribute("/", "config", impl_->meta.config);
    h.write_attribute("/", "seed", impl_->meta.seed);
    h.create_group("/frames");
  } catch (...) { // the destructor does not run for a constructor that throws
    impl_->file.reset();
    fs::remove(impl_->partial, ec);
    throw;
  }
}

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += n + '\n';
  return out;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t k = 0; k < text.size(); ++k)
    if (text[k] == '\n') {
      out.push_back(text.substr(start, k - start));
      start = k + 1;
    }
  return out;
}

constexpr int event_columns = 9;

} // namespace

void ResultsWriter::save_progress(StateArchive& a, const std::string& p) const {
  const Impl& w = *impl_;
  const auto t = static_cast<Index>(w.history.size());
  std::vector<std::string> reaction_names, series_names;
  std::vector<std::int64_t> series_lengths;
  if (t > 0) {
    for (const auto& [name, v] : w.history.front().reaction) reaction_names.push_back(name);
    for (const auto& [name, v] : w.history.front().series) {
      series_names.push_back(name);
      series_lengths.push_back(static_cast<std::int64_t>(v.size()));
    }
  }
  std::vector<double> scalars, reactions, series;
  for (const HistoryRow& r : w.history) {
    scalars.insert(scalars.end(), {r.time, r.energy_kinetic, r.energy_elastic, r.energy_dissipated,
                                   r.work_external});
    for (const auto& [name, v] : r.reaction)
      reactions.insert(reactions.end(), {v.x(), v.y(), v.z()});
    for (const auto& [name, v] : r.series) series.insert(series.end(), v.begin(), v.end());
  }
  a.put_text(p + "history/reaction_names", joined(reaction_names));
  a.put_text(p + "history/series_names", joined(series_names));
  a.put(p + "history/series_lengths", std::span<const std::int64_t>(series_lengths));
  a.put(p + "history/scalars", std::span<const double>(scalars));
  a.put(p + "history/reaction", std::span<const double>(reactions));
  a.put(p + "history/series", std::span<const double>(series));
  a.put_index(p + "history/rows", t);
  std::vector<double> events;
  for (const EventRecord& e : w.events)
    events.insert(events.end(), {e.time, double(e.elements_removed), double(e.des_added),
                                 double(e.beams_added), e.seconds_packing, e.seconds_transfer,
                                 e.seconds_correction, e.seconds_factorisation, e.energy_jump});
  a.put(p + "events", std::span<const double>(events));
  std::vector<double> frames;
  for (const FrameInfo& f : w.frames)
    frames.insert(frames.end(), {f.time, double(static_cast<int>(f.fe_type)), double(f.has_fe),
                                 double(f.has_de), double(f.has_beams)});
  a.put(p + "frames", std::span<const double>(frames));
}

void ResultsWriter::copy_frames(h5::File& dst, const std::string& group) const {
  impl_->check_open("copy_frames");
  dst.create_group(group);
  for (std::size_t k = 0; k < impl_->frames.size(); ++k)
    dst.copy_object(*impl_->file, frame_group(Index(k)), group + "/" + std::to_string(k));
}

ResultsWriter::ResultsWriter(fs::path out_dir, ResultsMeta meta, const StateArchive& a,
                             const std::string& p, const h5::File& frames_file,
                             const std::string& group)
    : ResultsWriter(std::move(out_dir), std::move(meta)) {
  Impl& w = *impl_;
  const Index t = a.index(p + "history/rows");
  const std::vector<std::string> reaction_names = split_lines(a.text(p + "history/reaction_names"));
  const std::vector<std::string> series_names = split_lines(a.text(p + "history/series_names"));
  const std::vector<std::int64_t> lengths = a.integers(p + "history/series_lengths");
  const std::vector<double> scalars = a.doubles(p + "history/scalars");
  const std::vector<double> reactions = a.doubles(p + "history/reaction");
  const std::vector<double> series = a.doubles(p + "history/series");
  std::int64_t row_series = 0;
  for (std::int64_t l : lengths) row_series += l;
  if (t < 0 || lengths.size() != series_names.size() ||
      scalars.size() != static_cast<std::size_t>(5 * t) ||
      reactions.size() != static_cast<std::size_t>(3 * t) * reaction_names.size() ||
      series.size() != static_cast<std::size_t>(t * row_series))
    throw_input("checkpoint: the history arrays do not fit together");
  std::size_t ir = 0, is = 0;
  for (Index k = 0; k < t; ++k) {
    HistoryRow r;
    const double* s = scalars.data() + 5 * k;
    r.time = s[0];
    r.energy_kinetic = s[1];
    r.energy_elastic = s[2];
    r.energy_dissipated = s[3];
    r.work_external = s[4];
    for (const std::string& name : reaction_names) {
      r.reaction.emplace_back(name, Vec3(reactions[ir], reactions[ir + 1], reactions[ir + 2]));
      ir += 3;
    }
    for (std::size_t q = 0; q < series_names.size(); ++q) {
      const auto l = static_cast<std::size_t>(lengths[q]);
      r.series.emplace_back(
          series_names[q],
          std::vector<double>(series.begin() + static_cast<std::ptrdiff_t>(is),
                              series.begin() + static_cast<std::ptrdiff_t>(is + l)));
      is += l;
    }
    w.history.push_back(std::move(r));
  }
  const std::vector<double> events = a.doubles(p + "events");
  if (events.size() % event_columns != 0) throw_input("checkpoint: the events array is ragged");
  for (std::size_t k = 0; k < events.size(); k += event_columns) {
    const double* e = events.data() + k;
    EventRecord r;
    r.time = e[0];
    r.elements_removed = static_cast<Index>(e[1]);
    r.des_added = static_cast<Index>(e[2]);
    r.beams_added = static_cast<Index>(e[3]);
    r.seconds_packing = e[4];
    r.seconds_transfer = e[5];
    r.seconds_correction = e[6];
    r.seconds_factorisation = e[7];
    r.energy_jump = e[8];
    w.events.push_back(r);
  }
  const std::vector<double> frames = a.doubles(p + "frames");
  if (frames.size() % 5 != 0) throw_input("checkpoint: the frames index is ragged");
  for (std::size_t k = 0; k < frames.size(); k += 5) {
    const double* f = frames.data() + k;
    const std::size_t index = k / 5;
    const std::string src = group + "/" + std::to_string(index);
    if (!frames_file.is_group(src))
      throw_input("checkpoint: frame ", index, " is missing from ", frames_file.path().string());
    w.file->copy_object(frames_file, src, frame_group(Index(index)));
    // The checkpoint seals each frame's attributes (solver/run/checkpoint.hpp); results.h5
    // holds the frames as an uninterrupted run writes them, without the seal.
    if (w.file->has_attribute(frame_group(Index(index)), h5::attributes_checksum))
      w.file->remove_attribute(frame_group(Index(index)), h5::attributes_checksum);
    w.frames.push_back(FrameInfo{f[0], static_cast<ElementType>(static_cast<int>(f[1])),
                                 f[2] != 0.0, f[3] != 0.0, f[4] != 0.0});
  }
}

// An unfinished run's frames are no results: they would only fill the disk (the state
// of a failed run is in last_good.h5).
ResultsWriter::~ResultsWriter() {
  if (!impl_ || impl_->finished) return;
  impl_->file.reset();
  std::error_code ec;
  fs::remove(impl_->partial, ec);
}

void ResultsWriter::add_frame(const FrameData& frame) {
  impl_->check_open("add_frame");
  impl_->check_frame(frame);
  impl_->write_frame(frame);
}

void ResultsWriter::add_history(HistoryRow row) {
  impl_->check_open("add_history");
  impl_->check_history(row);
  impl_->history.push_back(std::move(row));
}

void ResultsWriter::add_event(const EventRecord& event) {
  impl_->check_open("add_event");
  const std::string at =
      cat(impl_->where(), ": event ", impl_->events.size(), " (t=", event.time, ")");
  if (!std::isfinite(event.time)) throw_runtime(at, ": time is not finite");
  if (!impl_->events.empty() && event.time < impl_->events.back().time)
    throw_runtime(at, ": time is before the previous event's t=", impl_->events.back().time);
  if (event.elements_removed < 0 || event.des_added < 0 || event.beams_added < 0)
    throw_runtime(at, ": negative count (", event.elements_removed, " elements removed, ",
                  event.des_added, " DEs added, ", event.beams_added, " beams added)");
  impl_->events.push_back(event);
}

Index ResultsWriter::num_frames() const {
  return Index(impl_->frames.size());
}

void ResultsWriter::finish(const Summary& summary) {
  impl_->check_open("finish");
  const std::string json = summary_json(summary); // a bad summary leaves the writer usable
  // A failure below is not retried; the destructor removes the .partial.
  impl_->write_history();
  impl_->write_events();
  impl_->write_vertex_ids();
  impl_->file->close();
  impl_->file.reset();
  impl_->finished = true;
  const fs::path h5_path = impl_->dir / "results.h5";
  try {
    const std::vector<std::pair<fs::path, std::string>> xdmf =
        xdmf_files(impl_->xdmf_grids(h5_path), impl_->dir);
    // The .partial becomes results.h5's temporary; the files are replaced together once
    // all are complete, so a full disk leaves the previous results as they were.
    std::vector<AtomicWrite> files{
        {h5_path,
         [&](const fs::path& tmp) {
           std::error_code ec;
           fs::rename(impl_->partial, tmp, ec);
           if (ec)
             throw_runtime("cannot rename ", impl_->partial.string(), " to ", tmp.string(), ": ",
                           ec.message());
         }},
        {impl_->dir / "summary.json", [&](const fs::path& tmp) { write_text_file(tmp, json); }}};
    for (const auto& [path, xml] : xdmf)
      files.push_back({path, [&xml](const fs::path& tmp) { write_text_file(tmp, xml); }});
    write_atomically_together(files);
  } catch (...) {
    std::error_code ec;
    fs::remove(impl_->partial, ec);
    throw;
  }
}

const fs::path& ResultsWriter::directory() const {
  return impl_->dir;
}

std::string summary_json(const Summary& s) {
  std::set<std::string> keys;
  const auto key = [&](const std::string& k) {
    if (!keys.insert(k).second) throw_runtime("summary.json: key '", k, "' appears twice");
    return json_string(k) + ": ";
  };
  std::vector<std::string> members;
  for (const auto& [k, v] : s.numbers) members.push_back(key(k) + json_number(v));
  for (const auto& [k, v] : s.strings) members.push_back(key(k) + json_string(v));
  for (const auto& [k, values] : s.arrays) {
    std::string a = key(k) + "[";
    for (std::size_t i = 0; i < values.size(); ++i) a += (i ? ", " : "") + json_number(values[i]);
    members.push_back(a + "]");
  }
  for (const auto& [k, entries] : s.objects) {
    std::string o = key(k) + "{";
    std::set<std::string> inner;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const auto& [name, v] = entries[i];
      if (!inner.insert(name).second)
        throw_runtime("summary.json: key '", name, "' appears twice in '", k, "'");
      o += cat(i ? ", " : "", json_string(name), ": ", json_number(v));
    }
    members.push_back(o + "}");
  }
  std::string out = "{";
  for (std::size_t i = 0; i < members.size(); ++i) out += (i ? ",\n  " : "\n  ") + members[i];
  return out + (members.empty() ? "}\n" : "\n}\n");
}

} // namespace fdem
