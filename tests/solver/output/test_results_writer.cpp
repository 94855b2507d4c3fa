// Results writer (docs/results_format.md): every dataset reads back through h5::File as
// written, frames are numbered in time order, history and events have the promised
// shapes (even when empty), the .xdmf points at datasets that exist with the declared
// shapes, summary.json parses, files appear only at finish(), a run that stops early
// leaves the previous results intact, and two identical runs give identical bytes.

#include "solver/output/results_writer.hpp"

#include "shared/io/h5.hpp"
#include "shared/util/error.hpp"
#include "tests/shared/io/io_test_util.hpp"

#include <gtest/gtest.h>

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

namespace fdem {
namespace {

using namespace fdem::testing;
using QuatRows = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;

fs::path results_dir(const std::string& test) {
  const fs::path dir = fs::path(FDEM_TEST_TMP) / "test_results_writer" / test;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

ResultsMeta meta() {
  return {"1.2.3-test", "case: bar\nmesh:\n  n: 4\n", 42};
}

// `s` varies every value so frames are told apart. FE: two unit hexahedra along x
// (VTK ordering) or one tetrahedron; DE: five spheres in a chain of four beams.
void fill_fe(FrameData& f, ElementType type, double s) {
  f.fe_type = type;
  if (type == ElementType::H8) {
    f.fe_nodes.resize(12, 3);
    auto id = [](int i, int j, int k) { return Index(i + 3 * (j + 2 * k)); };
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i) f.fe_nodes.row(id(i, j, k)) = Vec3(i, j, k);
    f.fe_elements.resize(2, 8);
    for (int e = 0; e < 2; ++e)
      f.fe_elements.row(e) << id(e, 0, 0), id(e + 1, 0, 0), id(e + 1, 1, 0), id(e, 1, 0),
          id(e, 0, 1), id(e + 1, 0, 1), id(e + 1, 1, 1), id(e, 1, 1);
  } else {
    f.fe_nodes.resize(4, 3);
    f.fe_nodes << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
    f.fe_elements.resize(1, 4);
    f.fe_elements << 0, 1, 2, 3;
  }
  const Index n = f.fe_nodes.rows(), e = f.fe_elements.rows();
  f.fe_displacement.resize(n, 3);
  for (Index i = 0; i < n; ++i) f.fe_displacement.row(i) = Vec3(1e-3 * s * i, -2e-4 * i, 0.1 * s);
  f.fe_max_principal_strain.resize(e);
  for (Index i = 0; i < e; ++i) f.fe_max_principal_strain[i] = 1e-4 * (s + 1) * (i + 1);
}

void fill_de(FrameData& f, double s, bool with_beams = true) {
  const Index n = 5;
  f.de_position.resize(n, 3);
  f.de_radius.resize(n);
  f.de_velocity.resize(n, 3);
  f.de_rotation.resize(n, 4);
  for (Index i = 0; i < n; ++i) {
    f.de_position.row(i) = Vec3(2.0 + 0.2 * i, 0.1 * s, -0.3 * i);
    f.de_radius[i] = 0.1 + 0.01 * i + 1e-3 * s;
    f.de_velocity.row(i) = Vec3(s, -1.5 * i, 0.25);
    const Quat q = quat_from_rotation_vector(Vec3(0.1 * i, 0.05 * s, -0.2));
    f.de_rotation.row(i) << q.w(), q.x(), q.y(), q.z();
  }
  f.de_coupled = {1, 0, std::uint8_t(s > 0.5), 0, 1};
  if (!with_beams) return;
  f.beam_pairs.resize(4, 2);
  f.beam_pairs << 0, 1, 1, 2, 2, 3, 3, 4;
  f.beam_broken = {0, std::uint8_t(s > 0.5), 0, 1};
  f.beam_axial_strain.resize(4);
  f.beam_axial_strain << 1e-4 * s, -2e-3, 0.0, 5e-3;
}

FrameData both_frame(double t, double s) {
  FrameData f;
  f.time = t;
  fill_fe(f, ElementType::H8, s);
  fill_de(f, s);
  return f;
}

HistoryRow history_row(double t) {
  HistoryRow r;
  r.time = t;
  r.energy_kinetic = 1.0 + t;
  r.energy_elastic = 2.0 * t;
  r.energy_dissipated = t * t;
  r.work_external = 3.0 + 4.0 * t;
  r.reaction = {{"top", Vec3(t, -t, 0.5)}, {"bottom", Vec3(-t, t, -0.5)}};
  r.series = {{"probe", {t, 2 * t}}, {"coupling_work", {-t}}};
  return r;
}

EventRecord event(double t, Index k) {
  return {t, 10 + k, 200 + k, 900 + k, 0.5 + k, 0.25, 0.125, 0.0625 + k, 1e-3 * k};
}

Summary summary() {
  Summary s;
  s.numbers = {{"n_fe_initial", 5600}, {"dt", 1.25e-7}, {"energy_balance_error", 0.003}};
  s.strings = {{"case", "bar \"quoted\"\n\\path"}};
  s.arrays = {{"substitution_times", {1e-5, 2.5e-5}}, {"empty", {}}};
  s.objects = {{"wall_time_s", {{"total", 12.5}, {"packing", 3}}}};
  return s;
}

template <int Cols>
using Rows = Eigen::Matrix<double, Eigen::Dynamic, Cols, Eigen::RowMajor>;

// --- a small strict JSON reader: flattens to "a.b[2]" -> token text ---------------

struct Json {
  std::string text;
  std::size_t at = 0;
  std::map<std::string, std::string> values; // strings unescaped, numbers verbatim
  std::vector<std::string> order;            // top-level keys in file order

  void ws() {
    while (at < text.size() && std::strchr(" \t\r\n", text[at]) != nullptr) ++at;
  }
  void expect(char c) {
    ws();
    if (at >= text.size() || text[at] != c)
      throw std::runtime_error(cat("JSON: expected '", c, "' at ", at));
    ++at;
  }
  bool peek(char c) {
    ws();
    return at < text.size() && text[at] == c;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (true) {
      if (at >= text.size()) throw std::runtime_error("JSON: unterminated string");
      const char c = text[at++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) throw std::runtime_error("JSON: raw control");
      if (c != '\\') {
        out += c;
        continue;
      }
      const char e = text.at(at++);
      const std::map<char, char> simple{{'"', '"'},  {'\\', '\\'}, {'/', '/'},  {'n', '\n'},
                                        {'r', '\r'}, {'t', '\t'},  {'b', '\b'}, {'f', '\f'}};
      if (simple.count(e) != 0) {
        out += simple.at(e);
      } else if (e == 'u') {
        out += char(std::stoi(text.substr(at, 4), nullptr, 16));
        at += 4;
      } else {
        throw std::runtime_error("JSON: bad escape");
      }
    }
  }
  void value(const std::string& path) {
    ws();
    if (peek('{')) {
      expect('{');
      if (peek('}')) return expect('}');
      do {
        const std::string key = string();
        if (path.empty()) order.push_back(key);
        expect(':');
        value(path.empty() ? key : path + "." + key);
      } while (peek(',') && (expect(','), true));
      return expect('}');
    }
    if (peek('[')) {
      expect('[');
      values[path + "#"] = "array";
      if (peek(']')) return expect(']');
      int i = 0;
      do value(cat(path, "[", i++, "]"));
      while (peek(',') && (expect(','), true));
      return expect(']');
    }
    if (peek('"')) {
      values[path] = string();
      return;
    }
    if (text.compare(at, 4, "null") == 0) {
      values[path] = "null";
      at += 4;
      return;
    }
    double v = 0;
    const auto res = std::from_chars(text.data() + at, text.data() + text.size(), v);
    if (res.ec != std::errc() || text[at] == '+')
      throw std::runtime_error(cat("JSON: bad value at ", at));
    values[path] = text.substr(at, std::size_t(res.ptr - (text.data() + at)));
    at = std::size_t(res.ptr - text.data());
  }
  static Json parse(std::string s) {
    Json j;
    j.text = std::move(s);
    j.value("");
    j.ws();
    if (j.at != j.text.size()) throw std::runtime_error("JSON: trailing text");
    return j;
  }
};

double number(const Json& j, const std::string& path) {
  EXPECT_EQ(j.values.count(path), 1u) << path;
  return j.values.count(path) ? std::stod(j.values.at(path)) : std::nan("");
}

// --- XDMF: every HDF reference, and the time steps ---------------------------------

struct XdmfItem {
  std::vector<Index> dims;
  std::string number, ref;
};

std::string xml_attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t at = tag.find(key);
  if (at == std::string::npos) return {};
  const std::size_t from = at + key.size();
  return tag.substr(from, tag.find('"', from) - from);
}

std::vector<XdmfItem> hdf_items(const std::string& xml) {
  std::vector<XdmfItem> items;
  for (std::size_t at = xml.find("<DataItem "); at != std::string::npos;
       at = xml.find("<DataItem ", at + 1)) {
    const std::size_t tag_end = xml.find('>', at);
    const std::string tag = xml.substr(at, tag_end - at);
    if (xml_attribute(tag, "Format") != "HDF") continue;
    XdmfItem item;
    std::istringstream ds(xml_attribute(tag, "Dimensions"));
    for (Index d; ds >> d;) item.dims.push_back(d);
    item.number = xml_attribute(tag, "NumberType");
    item.ref = xml.substr(tag_end + 1, xml.find("</DataItem>", tag_end) - tag_end - 1);
    items.push_back(item);
  }
  return items;
}

// The times of each top-level temporal collection (one per part: fe, de, beams), by name.
std::map<std::string, std::vector<double>> xdmf_part_times(const std::string& xml) {
  std::map<std::string, std::vector<double>> out;
  std::string part;
  for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    const std::string tag = xml.substr(at, xml.find('>', at) - at);
    if (tag.rfind("<Grid ", 0) == 0 && xml_attribute(tag, "CollectionType") == "Temporal")
      part = xml_attribute(tag, "Name");
    else if (tag.rfind("<Time ", 0) == 0)
      out[part].push_back(std::stod(xml_attribute(tag, "Value")));
  }
  return out;
}

// The frame times, the same for every part.
std::vector<double> xdmf_times(const std::string& xml) {
  const auto parts = xdmf_part_times(xml);
  EXPECT_EQ(parts.size(), 3u);
  for (const auto& [name, times] : parts) EXPECT_EQ(times, parts.begin()->second) << name;
  return parts.empty() ? std::vector<double>{} : parts.begin()->second;
}

// Per part, the number of its nodes and cells in each frame, from the XML.
std::map<std::string, std::vector<std::array<Index, 2>>> xdmf_part_sizes(const std::string& xml) {
  std::map<std::string, std::vector<std::array<Index, 2>>> out;
  std::string part;
  for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
    const std::string tag = xml.substr(at, xml.find('>', at) - at);
    if (tag.rfind("<Grid ", 0) == 0 && xml_attribute(tag, "CollectionType") == "Temporal")
      part = xml_attribute(tag, "Name");
    if (tag.rfind("<Topology ", 0) == 0)
      out[part].push_back({-1, std::stol(xml_attribute(tag, "NumberOfElements"))});
    if (tag.rfind("<Geometry ", 0) == 0) {
      const std::size_t item = xml.find("<DataItem ", at);
      std::istringstream dims(
          xml_attribute(xml.substr(item, xml.find('>', item) - item), "Dimensions"));
      dims >> out[part].back()[0];
    }
  }
  return out;
}

// Every reference is "results.h5:/...", relative, and names a dataset of that
// shape and number type. Returns the number of references.
int check_references(const fs::path& dir) {
  const std::string xml = read_bytes(dir / "results.xdmf");
  const h5::File f = h5::File::open_read(dir / "results.h5");
  int count = 0;
  for (const XdmfItem& item : hdf_items(xml)) {
    ++count;
    const std::size_t colon = item.ref.find(":/");
    EXPECT_EQ(item.ref.substr(0, colon), "results.h5") << item.ref;
    const std::string dataset = item.ref.substr(colon + 1);
    EXPECT_TRUE(f.is_dataset(dataset)) << item.ref;
    if (!f.is_dataset(dataset)) continue;
    EXPECT_EQ(f.shape(dataset), item.dims) << item.ref;
    const h5::ElementType t = f.element_type(dataset);
    if (item.number == "Float")
      EXPECT_EQ(t.element_class, h5::ElementClass::floating) << item.ref;
    else if (item.number == "Int")
      EXPECT_EQ(t.element_class, h5::ElementClass::integer) << item.ref;
    else
      EXPECT_TRUE(item.number == "UChar" && t.bytes == 1) << item.ref;
  }
  return count;
}

// --- tests -------------------------------------------------------------------------

TEST(ResultsWriter, EveryDatasetRoundTrips) {
  const fs::path dir = results_dir("round_trip");
  const FrameData frame = both_frame(0.25, 1.0);
  {
    ResultsWriter w(dir, meta());
    w.add_frame(frame);
    for (double t : {0.0, 0.1, 0.3}) w.add_history(history_row(t));
    w.add_event(event(0.05, 0));
    w.add_event(event(0.2, 1));
    w.finish(summary());
  }
  const h5::File f = h5::File::open_read(dir / "results.h5");
  EXPECT_EQ(f.read_attribute_string("/", "format"), "fdem solver results");
  EXPECT_EQ(f.read_attribute_int64("/", "format_version"), 1);
  EXPECT_EQ(f.read_attribute_string("/", "version"), meta().version);
  EXPECT_EQ(f.read_attribute_string("/", "config"), meta().config);
  EXPECT_EQ(f.read_attribute_uint64("/", "seed"), 42u);

  EXPECT_EQ(f.children("/frames"), std::vector<std::string>{"0"});
  EXPECT_EQ(f.read_attribute_double("/frames/0", "time"), 0.25);
  EXPECT_EQ(f.read_matrix<double>("/frames/0/fe/nodes", 12, 3), frame.fe_nodes);
  EXPECT_EQ(f.read_matrix<double>("/frames/0/fe/displacement", 12, 3), frame.fe_displacement);
  EXPECT_EQ(f.element_type("/frames/0/fe/elements").element_class, h5::ElementClass::integer);
  EXPECT_EQ(f.element_type("/frames/0/fe/elements").bytes, 8u);
  EXPECT_EQ((f.read_matrix<std::int64_t>("/frames/0/fe/elements", 2, 8)), frame.fe_elements);
  const std::vector<double> strain = f.read_vector<double>("/frames/0/fe/max_principal_strain", 2);
  EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(strain.data(), 2), frame.fe_max_principal_strain);
  EXPECT_EQ((f.read_matrix<double, 3>("/frames/0/de/position", 5, 3)), frame.de_position);
  const std::vector<double> radius = f.read_vector<double>("/frames/0/de/radius", 5);
  EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(radius.data(), 5), frame.de_radius);
  EXPECT_EQ((f.read_matrix<double, 3>("/frames/0/de/velocity", 5, 3)), frame.de_velocity);
  EXPECT_EQ((f.read_matrix<double, 4>("/frames/0/de/rotation", 5, 4)), frame.de_rotation);
  EXPECT_EQ((f.read_matrix<std::int64_t, 2>("/frames/0/beams/pairs", 4, 2)), frame.beam_pairs);
  EXPECT_EQ(f.element_type("/frames/0/beams/broken").bytes, 1u);
  EXPECT_FALSE(f.element_type("/frames/0/beams/broken").is_signed);
  EXPECT_EQ(f.read_vector<std::uint8_t>("/frames/0/beams/broken", 4), frame.beam_broken);
  EXPECT_EQ(f.read_vector<std::uint8_t>("/frames/0/de/coupled", 5), frame.de_coupled);
  const std::vector<double> axial = f.read_vector<double>("/frames/0/beams/axial_strain", 4);
  EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(axial.data(), 4), frame.beam_axial_strain);
  // For viewers: the current FE geometry, DE diameters and rotation vectors θ = angle·axis.
  EXPECT_EQ(f.read_matrix<double>("/frames/0/fe/position", 12, 3),
            MatX3d(frame.fe_nodes + frame.fe_displacement));
  const std::vector<double> diameter = f.read_vector<double>("/frames/0/de/diameter", 5);
  EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(diameter.data(), 5),
            Eigen::VectorXd(2.0 * frame.de_radius));
  const auto theta = f.read_matrix<double, 3>("/frames/0/de/rotation_vector", 5, 3);
  for (Index p = 0; p < 5; ++p) {
    const auto& q = frame.de_rotation;
    const Quat back = quat_from_rotation_vector(theta.row(p).transpose());
    EXPECT_NEAR(std::abs(back.dot(Quat(q(p, 0), q(p, 1), q(p, 2), q(p, 3)))), 1.0, 1e-14) << p;
  }

  EXPECT_EQ(f.read_vector<double>("/history/time", 3), (std::vector<double>{0.0, 0.1, 0.3}));
  const std::map<std::string, double HistoryRow::*> energies{
      {"energy_kinetic", &HistoryRow::energy_kinetic},
      {"energy_elastic", &HistoryRow::energy_elastic},
      {"energy_dissipated", &HistoryRow::energy_dissipated},
      {"work_external", &HistoryRow::work_external}};
  for (const auto& [name, member] : energies) {
    std::vector<double> want;
    for (double t : {0.0, 0.1, 0.3}) want.push_back(history_row(t).*member);
    EXPECT_EQ(f.read_vector<double>("/history/" + name, 3), want) << name;
  }
  EXPECT_EQ(f.children("/history/reaction"), (std::vector<std::string>{"bottom", "top"}));
  const MatX3d top = f.read_matrix<double, 3>("/history/reaction/top", 3, 3);
  const MatX3d bottom = f.read_matrix<double, 3>("/history/reaction/bottom", 3, 3);
  const h5::RowMatrix<double> probe = f.read_matrix<double>("/history/series/probe", 3, 2);
  const h5::RowMatrix<double> work = f.read_matrix<double>("/history/series/coupling_work", 3, 1);
  int r = 0;
  for (double t : {0.0, 0.1, 0.3}) {
    const HistoryRow row = history_row(t);
    EXPECT_EQ(Vec3(top.row(r).transpose()), row.reaction[0].second);
    EXPECT_EQ(Vec3(bottom.row(r).transpose()), row.reaction[1].second);
    EXPECT_EQ(probe(r, 0), row.series[0].second[0]);
    EXPECT_EQ(probe(r, 1), row.series[0].second[1]);
    EXPECT_EQ(work(r, 0), row.series[1].second[0]);
    ++r;
  }

  EXPECT_EQ(f.read_vector<double>("/events/time", 2), (std::vector<double>{0.05, 0.2}));
  EXPECT_EQ(f.read_vector<std::int64_t>("/events/elements_removed", 2),
            (std::vector<std::int64_t>{10, 11}));
  EXPECT_EQ(f.read_vector<std::int64_t>("/events/des_added", 2),
            (std::vector<std::int64_t>{200, 201}));
  EXPECT_EQ(f.read_vector<std::int64_t>("/events/beams_added", 2),
            (std::vector<std::int64_t>{900, 901}));
  EXPECT_EQ(f.read_vector<double>("/events/seconds_packing", 2), (std::vector<double>{0.5, 1.5}));
  EXPECT_EQ(f.read_vector<double>("/events/seconds_transfer", 2),
            (std::vector<double>{0.25, 0.25}));
  EXPECT_EQ(f.read_vector<double>("/events/seconds_correction", 2),
            (std::vector<double>{0.125, 0.125}));
  EXPECT_EQ(f.read_vector<double>("/events/seconds_factorisation", 2),
            (std::vector<double>{0.0625, 1.0625}));
  EXPECT_EQ(f.read_vector<double>("/events/energy_jump", 2), (std::vector<double>{0.0, 1e-3}));
  for (const char* c : {"elements_removed", "des_added", "beams_added"})
    EXPECT_EQ(f.element_class(cat("/events/", c)), h5::ElementClass::integer) << c;
}

TEST(ResultsWriter, FramesAreNumberedInTimeOrderWithTheirTime) {
  const fs::path dir = results_dir("frame_order");
  std::vector<double> times;
  {
    ResultsWriter w(dir, meta());
    // More than ten frames, so numbering cannot hide behind lexical order ("10" < "2").
    for (int k = 0; k < 12; ++k) {
      times.push_back(1e-6 * k * k + 0.1 * k);
      FrameData f;
      f.time = times.back();
      fill_de(f, double(k));
      w.add_frame(f);
      EXPECT_EQ(w.num_frames(), k + 1);
    }
    w.finish({});
  }
  const h5::File f = h5::File::open_read(dir / "results.h5");
  EXPECT_EQ(f.children("/frames").size(), 12u);
  for (int k = 0; k < 12; ++k) {
    const std::string g = cat("/frames/", k);
    EXPECT_EQ(f.read_attribute_double(g, "time"), times[std::size_t(k)]) << g;
    // The frame's own data, not a neighbour's: velocity x is the fill parameter.
    EXPECT_EQ((f.read_matrix<double, 3>(g + "/de/velocity", 5, 3)(0, 0)), double(k)) << g;
  }
  const std::string xml = read_bytes(dir / "results.xdmf");
  EXPECT_EQ(xdmf_times(xml), times);
  // fe (empty): position, 3 attributes; de: position, vertex ids, 6 attributes; beams:
  // position again, pairs, broken, axial strain.
  EXPECT_EQ(check_references(dir), 12 * (4 + 8 + 4));
}

// Frames with only FE, only DEs, both, or nothing left: every frame holds the three parts,
// empty where there is nothing, and so does the .xdmf, so a viewer's pipeline set up on one
// frame finds the same blocks in every other.
TEST(ResultsWriter, EveryFrameHoldsTheThreePartsEmptyWhereThereIsNothing) {
  const fs::path dir = results_dir("mixed");
  {
    ResultsWriter w(dir, meta());
    FrameData fe_only;
    fe_only.time = 0.0;
    fill_fe(fe_only, ElementType::T4, 0.0);
    w.add_frame(fe_only);
    FrameData de_only;
    de_only.time = 1.0;
    fill_de(de_only, 1.0, /*with_beams=*/false);
    w.add_frame(de_only);
    w.add_frame(both_frame(2.0, 2.0));
    FrameData nothing; // no FE and no DE left at all
    nothing.time = 3.0;
    w.add_frame(nothing);
    w.finish({});
  }
  const h5::File f = h5::File::open_read(dir / "results.h5");
  using Names = std::vector<std::string>;
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(f.children(cat("/frames/", k)), (Names{"beams", "de", "fe"})) << k;
  EXPECT_EQ((f.read_matrix<std::int64_t>("/frames/0/fe/elements", 1, 4)).row(0),
            (Eigen::RowVector<Index, 4>(0, 1, 2, 3)));
  EXPECT_EQ(f.shape("/frames/0/de/position"), (std::vector<Index>{0, 3}));
  EXPECT_EQ(f.shape("/frames/1/fe/elements"), (std::vector<Index>{0, 8}));
  EXPECT_EQ(f.shape("/frames/1/beams/pairs"), (std::vector<Index>{0, 2}));
  EXPECT_EQ(f.shape("/frames/1/beams/broken"), (std::vector<Index>{0}));
  EXPECT_EQ(f.shape("/frames/3/fe/position"), (std::vector<Index>{0, 3}));
  EXPECT_EQ(f.read_attribute_double("/frames/3", "time"), 3.0);

  const std::string xml = read_bytes(dir / "results.xdmf");
  EXPECT_EQ(xdmf_times(xml), (std::vector<double>{0.0, 1.0, 2.0, 3.0}));
  using Sizes = std::vector<std::array<Index, 2>>;
  const auto sizes = xdmf_part_sizes(xml);
  EXPECT_EQ(sizes.at("fe"), (Sizes{{4, 1}, {0, 0}, {12, 2}, {0, 0}}));
  EXPECT_EQ(sizes.at("de"), (Sizes{{0, 0}, {5, 5}, {5, 5}, {0, 0}}));
  EXPECT_EQ(sizes.at("beams"), (Sizes{{0, 0}, {5, 0}, {5, 4}, {0, 0}}));
  EXPECT_NE(xml.find("TopologyType=\"Tetrahedron\""), std::string::npos);
  EXPECT_NE(xml.find("TopologyType=\"Hexahedron\""), std::string::npos);
  EXPECT_NE(xml.find("TopologyType=\"Polyline\""), std::string::npos);
  // Frame by frame: fe 5 references with elements (position, elements, 3 attributes), 4
  // without; de 8 with DEs (position, vertex ids, 6 attributes), 7 without; beams 4 with
  // beams (position, pairs, broken, axial strain), 3 without.
  EXPECT_EQ(check_references(dir), (5 + 7 + 3) + (4 + 8 + 3) + (5 + 8 + 4) + (4 + 7 + 3));
  // One file per part, each the part's series alone.
  for (const char* part : {"fe", "de", "beams"}) {
    const std::string one = read_bytes(dir / cat("results_", part, ".xdmf"));
    const auto times = xdmf_part_times(one);
    ASSERT_EQ(times.size(), 1u) << part;
    EXPECT_EQ(times.begin()->first, part);
    EXPECT_EQ(times.begin()->second, (std::vector<double>{0.0, 1.0, 2.0, 3.0})) << part;
    EXPECT_EQ(one.find("CollectionType=\"Spatial\""), std::string::npos) << part;
  }
  EXPECT_NE(xml.find("Name=\"max_principal_strain\" AttributeType=\"Scalar\" Center=\"Cell\""),
            std::string::npos);
  EXPECT_NE(xml.find("Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\""),
            std::string::npos);
  EXPECT_NE(xml.find("Name=\"broken\" AttributeType=\"Scalar\" Center=\"Cell\""),
            std::string::npos);
  EXPECT_NE(xml.find("Name=\"rotation\" AttributeType=\"Matrix\" Center=\"Node\""),
            std::string::npos);
}

TEST(ResultsWriter, RefusesInconsistentFrames) {
  const fs::path dir = results_dir("bad_frames");
  ResultsWriter w(dir, meta());
  w.add_frame(both_frame(1.0, 0.0));
  const auto refused = [&](FrameData f, const std::string& says) {
    EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.add_frame(f); }), says);
  };
  refused(both_frame(1.0, 0.0), "increase strictly");
  refused(both_frame(0.5, 0.0), "increase strictly");
  FrameData f = both_frame(2.0, 0.0);
  f.fe_displacement.conservativeResize(11, 3);
  refused(f, "fe_displacement");
  f = both_frame(2.0, 0.0);
  f.fe_type = ElementType::T4;
  refused(f, "columns, expected 4");
  f = both_frame(2.0, 0.0);
  f.fe_elements(1, 7) = 12;
  refused(f, "fe_elements row 1 holds node 12");
  f = both_frame(2.0, 0.0);
  f.fe_max_principal_strain.resize(3);
  refused(f, "fe_max_principal_strain");
  f = both_frame(2.0, 0.0);
  f.de_rotation.conservativeResize(4, 4);
  refused(f, "DE arrays disagree");
  f = both_frame(2.0, 0.0);
  f.beam_broken.pop_back();
  refused(f, "beam_broken has 3");
  f = both_frame(2.0, 0.0);
  f.beam_axial_strain.resize(5);
  refused(f, "beam_axial_strain has 5");
  f = both_frame(2.0, 0.0);
  f.de_coupled.pop_back();
  refused(f, "de_coupled has 4");
  f = both_frame(2.0, 0.0);
  f.beam_pairs(2, 1) = 5;
  refused(f, "beam_pairs row 2");
  f = both_frame(2.0, 0.0);
  f.beam_broken[0] = 2;
  refused(f, "expected 0 or 1");
  EXPECT_EQ(w.num_frames(), 1); // refused frames leave no trace
  w.add_frame(both_frame(2.0, 0.0));
  w.finish({});
  EXPECT_EQ(h5::File::open_read(dir / "results.h5").children("/frames"),
            (std::vector<std::string>{"0", "1"}));
}

TEST(ResultsWriter, HistoryRowsMustMatchTheFirst) {
  const fs::path dir = results_dir("bad_history");
  ResultsWriter w(dir, meta());
  w.add_history(history_row(0.0));
  const auto refused = [&](HistoryRow r, const std::string& says) {
    EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.add_history(r); }), says);
  };
  refused(history_row(0.0), "increase strictly");
  HistoryRow r = history_row(1.0);
  std::swap(r.reaction[0], r.reaction[1]);
  refused(r, "reaction 0 is 'bottom', the first row has 'top'");
  r = history_row(1.0);
  r.reaction[1].first = "side";
  refused(r, "reaction 1 is 'side'");
  r = history_row(1.0);
  r.reaction.pop_back();
  refused(r, "1 reactions, the first row has 2");
  r = history_row(1.0);
  r.series[0].second.push_back(7.0);
  refused(r, "series 'probe' has 3 values, the first row has 2");
  r = history_row(1.0);
  r.series[1].first = "other";
  refused(r, "series 1 is 'other'");
  r = history_row(1.0);
  r.series.clear();
  refused(r, "0 series");
  r = history_row(1.0);
  r.reaction[1].first = "top";
  refused(r, "repeated");
  r = history_row(1.0);
  r.reaction[1].first = "a/b";
  refused(r, "holds '/'");
  w.add_history(history_row(1.0));
  w.finish({});
  const h5::File f = h5::File::open_read(dir / "results.h5");
  EXPECT_EQ(f.shape("/history/time"), (std::vector<Index>{2}));
  EXPECT_EQ(f.shape("/history/reaction/top"), (std::vector<Index>{2, 3}));
  EXPECT_EQ(f.shape("/history/series/probe"), (std::vector<Index>{2, 2}));
  EXPECT_EQ(f.shape("/history/series/coupling_work"), (std::vector<Index>{2, 1}));
}

TEST(ResultsWriter, EmptyRunStillHasEveryTable) {
  const fs::path dir = results_dir("empty");
  ResultsWriter w(dir, meta());
  w.finish({});
  const h5::File f = h5::File::open_read(dir / "results.h5");
  for (const char* c :
       {"time", "elements_removed", "des_added", "beams_added", "seconds_packing",
        "seconds_transfer", "seconds_correction", "seconds_factorisation", "energy_jump"})
    EXPECT_EQ(f.shape(cat("/events/", c)), (std::vector<Index>{0})) << c;
  for (const char* h :
       {"time", "energy_kinetic", "energy_elastic", "energy_dissipated", "work_external"})
    EXPECT_EQ(f.shape(cat("/history/", h)), (std::vector<Index>{0})) << h;
  EXPECT_TRUE(f.children("/history/reaction").empty());
  EXPECT_TRUE(f.children("/history/series").empty());
  EXPECT_TRUE(f.children("/frames").empty());
  EXPECT_EQ(read_bytes(dir / "summary.json"), "{}\n");
  EXPECT_EQ(check_references(dir), 0);
}

TEST(ResultsWriter, EventsMustNotGoBackInTime) {
  const fs::path dir = results_dir("bad_events");
  ResultsWriter w(dir, meta());
  w.add_event(event(1.0, 0));
  w.add_event(event(1.0, 1)); // two substitutions in one step
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.add_event(event(0.5, 2)); }),
                     "before the previous");
  EventRecord e = event(2.0, 0);
  e.des_added = -1;
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.add_event(e); }), "negative count");
  w.finish({});
  EXPECT_EQ(h5::File::open_read(dir / "results.h5").shape("/events/time"), (std::vector<Index>{2}));
}

TEST(ResultsWriter, SummaryJsonParsesWithTheGivenValues) {
  Summary s = summary();
  s.numbers.push_back({"nan", std::nan("")});
  s.numbers.push_back({"inf", -std::numeric_limits<double>::infinity()});
  s.numbers.push_back({"third", 1.0 / 3.0});
  const std::string text = summary_json(s);
  const Json j = Json::parse(text);
  EXPECT_EQ(j.order, (std::vector<std::string>{"n_fe_initial", "dt", "energy_balance_error", "nan",
                                               "inf", "third", "case", "substitution_times",
                                               "empty", "wall_time_s"}));
  EXPECT_EQ(j.values.at("n_fe_initial"), "5600");
  EXPECT_EQ(number(j, "dt"), 1.25e-7);
  EXPECT_EQ(number(j, "third"), 1.0 / 3.0); // shortest round-trip form loses nothing
  EXPECT_EQ(j.values.at("nan"), "null");
  EXPECT_EQ(j.values.at("inf"), "null");
  EXPECT_EQ(j.values.at("case"), "bar \"quoted\"\n\\path");
  EXPECT_EQ(number(j, "substitution_times[0]"), 1e-5);
  EXPECT_EQ(number(j, "substitution_times[1]"), 2.5e-5);
  EXPECT_EQ(j.values.count("substitution_times[2]"), 0u);
  EXPECT_EQ(j.values.at("empty#"), "array");
  EXPECT_EQ(number(j, "wall_time_s.total"), 12.5);
  EXPECT_EQ(number(j, "wall_time_s.packing"), 3.0);

  Summary twice = summary();
  twice.strings.push_back({"dt", "x"});
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { summary_json(twice); }), "'dt' appears twice");

  // The file is that text.
  const fs::path dir = results_dir("summary");
  ResultsWriter w(dir, meta());
  w.finish(s);
  EXPECT_EQ(read_bytes(dir / "summary.json"), text);
}

TEST(ResultsWriter, FilesAppearOnlyAtFinish) {
  const fs::path dir = results_dir("atomic") / "nested" / "out"; // created by the writer
  ResultsWriter w(dir, meta());
  EXPECT_EQ(w.directory(), dir);
  w.add_frame(both_frame(0.0, 0.0));
  w.add_history(history_row(0.0));
  EXPECT_EQ(listing(dir), std::vector<std::string>{"results.h5.partial"});
  w.finish(summary());
  EXPECT_EQ(listing(dir),
            (std::vector<std::string>{"results.h5", "results.xdmf", "results_beams.xdmf",
                                      "results_de.xdmf", "results_fe.xdmf", "summary.json"}));
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.finish(summary()); }), "after finish()");
  EXPECT_MESSAGE_HAS(message_of<RuntimeError>([&] { w.add_frame(both_frame(1.0, 0.0)); }),
                     "after finish()");
}

TEST(ResultsWriter, UnfinishedRunLeavesThePreviousResults) {
  const fs::path dir = results_dir("keep_previous");
  {
    ResultsWriter w(dir, meta());
    w.add_frame(both_frame(0.0, 0.0));
    w.add_frame(both_frame(1.0, 1.0));
    w.finish(summary());
  }
  const std::string h5_before = read_bytes(dir / "results.h5");
  const std::string xdmf_before = read_bytes(dir / "results.xdmf");
  const std::string json_before = read_bytes(dir / "summary.json");
  {
    ResultsWriter w(dir, meta());
    w.add_frame(both_frame(5.0, 0.0)); // then the run stops
  }
  EXPECT_EQ(read_bytes(dir / "results.h5"), h5_before);
  EXPECT_EQ(read_bytes(dir / "results.xdmf"), xdmf_before);
  EXPECT_EQ(read_bytes(dir / "summary.json"), json_before);
  // Its frames are no results: they went with it.
  EXPECT_FALSE(fs::exists(dir / "results.h5.partial"));

  // The next writer starts afresh over a stale .partial of a killed run (even one that
  // is not HDF5), and its finish replaces the old results.
  write_bytes(dir / "results.h5.partial", "garbage from a crash");
  {
    ResultsWriter w(dir, meta());
    w.add_frame(both_frame(7.0, 0.0));
    w.finish({});
  }
  EXPECT_EQ(listing(dir),
            (std::vector<std::string>{"results.h5", "results.xdmf", "results_beams.xdmf",
                                      "results_de.xdmf", "results_fe.xdmf", "summary.json"}));
  const h5::File f = h5::File::open_read(dir / "results.h5");
  EXPECT_EQ(f.children("/frames"), std::vector<std::string>{"0"});
  EXPECT_EQ(f.read_attribute_double("/frames/0", "time"), 7.0);
  EXPECT_EQ(xdmf_times(read_bytes(dir / "results.xdmf")), std::vector<double>{7.0});
  EXPECT_EQ(read_bytes(dir / "summary.json"), "{}\n");
}

TEST(ResultsWriter, OutputDirectoryThatCannotBeCreatedIsAnInputError) {
  const fs::path dir = results_dir("not_a_dir");
  write_bytes(dir / "file", "x");
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { ResultsWriter w(dir / "file", meta()); }),
                     (dir / "file").string());
  EXPECT_MESSAGE_HAS(message_of<InputError>([&] { ResultsWriter w(dir / "file" / "sub", meta()); }),
                     (dir / "file" / "sub").string());
}

void write_run(const fs::path& dir) {
  ResultsWriter w(dir, meta());
  FrameData first;
  first.time = 0.0;
  fill_fe(first, ElementType::H8, 0.0);
  w.add_frame(first);
  w.add_frame(both_frame(0.5, 1.0));
  for (double t : {0.0, 0.25, 0.5}) w.add_history(history_row(t));
  w.add_event(event(0.3, 0));
  w.finish(summary());
}

TEST(ResultsWriter, IdenticalRunsGiveIdenticalBytes) {
  const fs::path a = results_dir("reproducible_a"), b = results_dir("reproducible_b");
  write_run(a);
  // HDF5's object times have a resolution of one second: without switching them off
  // the two files would differ.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_run(b);
  for (const char* name : {"results.h5", "results.xdmf", "summary.json"}) {
    const std::string bytes = read_bytes(a / name);
    EXPECT_GT(bytes.size(), 100u) << name;
    EXPECT_TRUE(bytes == read_bytes(b / name)) << name << " differs between identical runs";
  }
}

} // namespace
} // namespace fdem
