// The paper's coupled-bar test (sec. 6.1) at reduced size, through the solver's case
// files (data/cases/small/01_coupled_bar*.yaml): FE only, DE only and half/half coupled,
// and the solver's handling of bad cases.
#include "shared/io/h5.hpp"
#include "shared/mesh/gmsh_reader.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "shared/util/error.hpp"
#include "solver/run/run_case.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include <cmath>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

using namespace fdem;
namespace fs = std::filesystem;

namespace {

const fs::path kCases = fs::path(FDEM_DATA_DIR) / "cases";
const fs::path kTmp = fs::path(FDEM_TEST_TMP) / "solver_run";

struct CaseRun {
  RunSummary summary;
  Eigen::VectorXd time;
  MatX3d reaction;
  Eigen::MatrixXd gap, probe_fe, probe_de, work;
  std::vector<double> layer_strain; // FE layers from the lowest node plane up
};

CaseRun run(const std::string& name, const std::string& coupling_point = "") {
  RunOptions o;
  o.case_file = kCases / "small" / (name + ".yaml");
  o.output = kTmp / (coupling_point.empty() ? name : name + "_" + coupling_point);
  if (!coupling_point.empty()) o.overrides.push_back("de.coupling_point=" + coupling_point);
  CaseRun r;
  r.summary = run_case(o);
  const auto f = h5::File::open_read(o.output / "results.h5");
  r.time = Eigen::Map<const Eigen::VectorXd>(f.read_vector<double>("/history/time").data(),
                                             f.shape("/history/time")[0]);
  r.reaction = f.read_matrix<double, 3>("/history/reaction/clamp", h5::Dim("T"), h5::Dim(3));
  if (f.exists("/history/series/interface_centre_fe")) {
    r.gap = f.read_matrix<double>("/history/series/interface_gap", h5::Dim("T"), h5::Dim(2));
    r.probe_fe =
        f.read_matrix<double>("/history/series/interface_centre_fe", h5::Dim("T"), h5::Dim(3));
    r.probe_de =
        f.read_matrix<double>("/history/series/interface_centre_de", h5::Dim("T"), h5::Dim(3));
  }
  // Axial strain of the first FE element layers past the interface, at the middle frame:
  // mean u_z of each node plane of the FE part, differenced.
  const std::vector<std::string> frames = f.children("/frames");
  const std::string mid = std::to_string(frames.size() / 2);
  if (f.exists("/frames/" + mid + "/fe/nodes")) {
    const MatX3d x = f.read_matrix<double, 3>("/frames/" + mid + "/fe/nodes", h5::Dim("N"), 3);
    const MatX3d u =
        f.read_matrix<double, 3>("/frames/" + mid + "/fe/displacement", h5::Dim("N"), 3);
    std::map<long, std::pair<double, int>> plane; // z in µm → (Σ u_z, count)
    for (Index i = 0; i < x.rows(); ++i) {
      auto& p = plane[std::lround(x(i, 2) * 1e6)];
      p.first += u(i, 2);
      ++p.second;
    }
    std::vector<std::pair<double, double>> zu;
    for (const auto& [z, p] : plane) zu.emplace_back(z * 1e-6, p.first / p.second);
    for (std::size_t k = 0; k + 1 < zu.size() && k < 3; ++k)
      r.layer_strain.push_back((zu[k + 1].second - zu[k].second) / (zu[k + 1].first - zu[k].first));
  }
  return r;
}

double peak(const CaseRun& r) {
  return r.reaction.col(2).cwiseAbs().maxCoeff();
}

} // namespace

// The coupled bar's reaction lies between those of the two references (paper Fig. 17:
// "a reassuring and somehow intuitive result"); its deviations from them are printed
// for the record. The FE and DE references differ by the calibration's transfer to a
// slender bar six DEs across (measured 6.4 %); the test bounds that at 10 %.
TEST(CoupledBarCase, ReactionLiesBetweenFeAndDeReferences) {
  const CaseRun fe = run("01_coupled_bar_fe");
  const CaseRun de = run("01_coupled_bar_de");
  const CaseRun cp = run("01_coupled_bar");
  const double pf = peak(fe), pd = peak(de), pc = peak(cp);
  std::printf(
      "peak reaction: FE %.1f N, DE %.1f N, coupled %.1f N (vs FE %.2f %%, vs DE %.2f %%)\n", pf,
      pd, pc, 100 * std::abs(pc - pf) / pf, 100 * std::abs(pc - pd) / pd);
  EXPECT_LT(std::abs(pf - pd) / pf, 0.10);
  EXPECT_GT(pc, std::min(pf, pd));
  EXPECT_LT(pc, std::max(pf, pd));
  // The peak is where the end displacement peaks (T/2 = 50 us), within the wave transit.
  Index k = 0;
  cp.reaction.col(2).cwiseAbs().maxCoeff(&k);
  EXPECT_NEAR(cp.time[k], 5e-5, 1.2e-5);

  // Interface continuity (paper Fig. 18: 0.0039 %): the two sides of the interface at
  // the probe, and at every coupled DE.
  ASSERT_GT(cp.gap.rows(), 10);
  const double scale = cp.gap.col(1).maxCoeff();
  ASSERT_GT(scale, 1e-6);
  EXPECT_LT(cp.gap.col(0).maxCoeff() / scale, 1e-4);
  EXPECT_LT((cp.probe_fe - cp.probe_de).rowwise().norm().maxCoeff() / scale, 1e-4);

  // Energy balance of each run, the coupled one across the interface.
  for (const CaseRun* r : {&fe, &de, &cp}) EXPECT_LT(r->summary.energy_balance_error, 5e-3);
}

TEST(SolverCase, MissingCalibrationNamesTheCommandToRun) {
  RunOptions o;
  o.case_file = kCases / "small" / "01_coupled_bar.yaml";
  o.output = kTmp / "missing_calibration";
  o.overrides = {"material.young=123e9"};
  try {
    run_case(o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("calibrate --E 1.23e+11"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(o.output / "results.h5"));
}

TEST(SolverCase, BadCasesAreInputErrors) {
  const std::vector<std::vector<std::string>> bad = {
      {"time.end_time=-1"},
      {"mesh.cells=[5, 5, 2.5]"},
      {"boundary_conditions.clamp.point=[0, 0, 0.5]"}, // selects nothing
      {"boundary_conditions.pull.components=[w]"},
      {"de.region_hi=[1, 1, -0.5]"}, // no element in the region
      {"de.radius_spread=0.1"},      // not the recipe's spread
  };
  for (const auto& set : bad) {
    RunOptions o;
    o.case_file = kCases / "small" / "01_coupled_bar.yaml";
    o.output = kTmp / "bad";
    o.overrides = set;
    EXPECT_THROW(run_case(o), InputError) << set.front();
  }
}

TEST(SolverProgram, ExitCodes) {
  const std::string bin = FDEM_SOLVER_BIN;
  auto status = [&](const std::string& args) {
    const int s = std::system((bin + " " + args + " > /dev/null 2>&1").c_str());
    return WEXITSTATUS(s);
  };
  fs::create_directories(kTmp);
  const fs::path bad = kTmp / "unknown_key.yaml";
  {
    std::ifstream in(kCases / "small" / "01_coupled_bar_fe.yaml");
    std::ofstream out(bad);
    out << in.rdbuf() << "\nunknown_section: 1\n";
  }
  EXPECT_EQ(status("run " + bad.string() + " -o " + (kTmp / "u").string()), 2);
  EXPECT_EQ(status("run /nonexistent.yaml -o " + (kTmp / "u").string()), 2);
  EXPECT_EQ(status("frobnicate"), 2);
  EXPECT_EQ(status("--help"), 0);
  EXPECT_EQ(status("check " + (kCases / "small" / "01_coupled_bar.yaml").string()), 0);
}

// Where a coupled DE's row reads the FE field (de.coupling_point). The slab between the FE
// face and the DE centres has no material of its own: at the face point it is rigid, and
// the first FE layer past the interface is stretched less than the next; at the centre the
// element's field is extrapolated over the whole slab, the DE forces pry the element, and
// that layer is stretched more. Half way, the row is first-order exact in the compliance
// (docs/coupling.md): the strain runs on smoothly from the second layer to the first.
TEST(CoupledBarCase, MidpointRowsLeaveTheFeStrainSmoothAtTheInterface) {
  std::map<std::string, double> jump;
  for (const std::string point : {"face", "midpoint", "centre"}) {
    const CaseRun r = run("01_coupled_bar", point);
    ASSERT_EQ(r.layer_strain.size(), 3u);
    // First layer over the second, against the trend of the second over the third.
    jump[point] = (r.layer_strain[0] / r.layer_strain[1]) / (r.layer_strain[1] / r.layer_strain[2]);
    std::printf("%s rows: FE layer strains %.3g %.3g %.3g, first layer off the trend by %+.1f %%; "
                "peak reaction %.1f N\n",
                point.c_str(), r.layer_strain[0], r.layer_strain[1], r.layer_strain[2],
                100 * (jump[point] - 1), peak(r));
    EXPECT_LT(r.summary.energy_balance_error, 5e-3);
  }
  EXPECT_LT(jump["face"], 0.95);
  EXPECT_GT(jump["centre"], 1.05);
  EXPECT_LT(std::abs(jump["midpoint"] - 1), 0.02);
}

// Every shipped case file resolves (schema, ranges, choices), and the Charpy case's Gmsh
// part is the bar it describes: 55 x 10 x 10 mm less a 2 mm V-notch, T4, with the named
// surfaces its conditions stand on.
TEST(ShippedCases, EveryCaseResolvesAndTheCharpyMeshIsTheNotchedBar) {
  Index cases = 0;
  for (const fs::path& dir : {kCases, kCases / "small"})
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".yaml") {
        EXPECT_NO_THROW((void)resolve_case(e.path(), {})) << e.path();
        ++cases;
      }
  EXPECT_GE(cases, 10);
  const VolumeMesh m = read_gmsh(fs::path(FDEM_DATA_DIR) / "meshes" / "charpy_t4.msh");
  EXPECT_EQ(m.type, ElementType::T4);
  EXPECT_GE(m.num_elements(), 2000);
  // The notch: a 45° V (half opening depth × tan 22.5° at the face) 2 mm deep, 10 mm thick.
  const double notch = 0.002 * (0.002 * std::tan(std::numbers::pi / 8.0)) * 0.010;
  EXPECT_NEAR(mesh_volume(m), 0.055 * 0.010 * 0.010 - notch, 1e-12);
  for (const char* g : {"striker", "anvil_left", "anvil_right", "notch"})
    EXPECT_TRUE(m.node_groups.count(g) > 0) << g;
}
