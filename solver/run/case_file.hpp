#pragma once
// The solver's case file (`solver run case.yaml -o out/ [--set k=v ...]`):
// every section and key declared once, with range and help, in case_file.cpp
// (shared/config/parameters.hpp); a key's default is the initial value of its
// member below, and only there. docs/case_file.md is generated from these
// declarations (`solver reference`).
//
// A run has one FE mesh for the whole body. DE regions replace sets of its elements:
// `de.initial_region` declares the ones present from the start (a box of element
// centroids, or all of them); the adaptive substitution adds more (sec. 3). Boundary
// conditions select FE nodes and DEs by the same geometric selectors, so one condition
// (and one reaction history) holds whichever discretisation is there.
#include "shared/geometry/types.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/coupling/coupling_interface.hpp"
#include "solver/remesh/event_plan.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fdem {

template <class T>
class Section;

// The case file's choices, bound to their names by `Section::choice` (case_file.cpp).
enum class MeshSource { box, file, notched_plate, kalthoff };
enum class InitialRegion { none, all, box };
enum class FailureLaw { none, axial_strain, beam_stress };
enum class BondRule { calibrated, coordination };
enum class ConditionKind { fixed, symmetry, displacement, velocity };
enum class NodeSelection { plane, box, group, all };
enum class FunctionKind { constant, ramp, sinusoid, table };
enum class LoadKind { traction, pressure };
enum class ImpactorShape { sphere, cylinder, half_space };
enum class ImpactorMotion { free, imposed };

struct NotchedPlateSection {
  double length = 3.0, width = 1.0, thickness = 0.1, notch_depth = 0.1, notch_width = 0.02;
  bool both_edges = true;
  double element_size = 0.1, notch_element_size = 0.1;
  std::int64_t layers = 1;
  static void declare(Section<NotchedPlateSection>& s);
};

struct KalthoffSection {
  double length = 0.1, height = 0.1, thickness = 0.009, notch_offset = 0.025, notch_length = 0.05,
         notch_width = 0.001;
  double element_size = 0.005, notch_element_size = 0.005;
  std::int64_t layers = 2;
  static void declare(Section<KalthoffSection>& s);
};

struct MeshSection {
  MeshSource source = MeshSource::box;
  std::string file; // file: Gmsh .msh (v2 or v4), relative to the case file
  std::array<double, 3> lo{0, 0, 0}, hi{1, 1, 1};
  std::array<double, 3> cells{1, 1, 1};  // box: elements along x, y, z (whole numbers)
  ElementType element = ElementType::H8; // box, generators
  NotchedPlateSection notched_plate;
  KalthoffSection kalthoff;
  static void declare(Section<MeshSection>& s);
};

struct MaterialSection {
  double young = 0, poisson = 0, density = 0;
  static void declare(Section<MaterialSection>& s);
};

struct TimeSection {
  double end_time = 0;
  double safety = 0.5;                    // dt = safety × min(dt_FE, dt_DE)
  std::int64_t max_steps = 1'000'000'000; // a run that would need more is refused
  static void declare(Section<TimeSection>& s);
};

struct DeSection {
  InitialRegion initial_region = InitialRegion::none;
  std::array<double, 3> region_lo{0, 0, 0}, region_hi{0, 0, 0};
  double radius_mean = 0;
  double radius_spread = 0.25;
  std::string radius_distribution = "uniform";
  std::int64_t seed = 1;
  std::string recipe = "default";
  std::string calibration_cache = "../calibrations.h5"; // relative to the case file
  double nu_mu = 0.3;
  FailureLaw failure = FailureLaw::none;
  double failure_threshold = -1; // < 0: the calibrated failure strain (axial_strain)
  bool contact = true;
  bool lever_arm = true;
  CouplingPointRule coupling_point = CouplingPointRule::midpoint;
  BondRule bond_rule = BondRule::calibrated;
  static void declare(Section<DeSection>& s);
};

// Adaptive substitution (sec. 3 and 5).
struct RemeshSection {
  bool enabled = false;
  std::string criterion = "max_principal_strain";
  double threshold = 0.0;
  std::int64_t check_every = 1; // steps between criterion checks
  std::int64_t grow_layers = 0;
  Coalescence coalescence = Coalescence::extend;
  PartSource packing = PartSource::packing_template;
  TemplateMode template_mode = TemplateMode::on_demand;
  double template_tile_size = 0.0; // m; 0: automatic
  bool compatibility_correction = true;
  bool relax_new_des = true;
  std::int64_t relax_depth = 4; // beam hops of old DEs relaxed with an extension's junction
  std::int64_t max_events = 1000;
  static void declare(Section<RemeshSection>& s);
};

// The keys a condition and a load share: which nodes or faces (select …) and the time
// function of the imposed value (function …).
struct SelectionKeys {
  NodeSelection select = NodeSelection::plane;
  std::array<double, 3> point{0, 0, 0}, normal{0, 0, 1};
  std::array<double, 3> box_lo{0, 0, 0}, box_hi{0, 0, 0};
  std::string group;
  double tolerance = 0; // m; 0: 1e-9 × mesh diagonal (FE); DEs add their radius
};

struct FunctionKeys {
  FunctionKind function = FunctionKind::constant;
  double value = 0;                                        // constant
  double amplitude = 0, period = 1, phase = 0, offset = 0; // sinusoid
  double t0 = 0, t1 = 1, v0 = 0, v1 = 0;                   // ramp
  std::vector<double> times, values;                       // table
};

struct BoundarySection : SelectionKeys, FunctionKeys {
  BoundarySection() = default;
  std::string name;
  ConditionKind kind = ConditionKind::fixed;
  std::vector<std::string> components{"x", "y", "z"};
  int axis = 2; // symmetry: 0, 1, 2 for a plane normal to x, y, z
  static void declare(Section<BoundarySection>& s);
};

// A traction or a pressure on the mesh's free faces (solver/fem/surface_load.hpp): the
// faces all of whose nodes the selection takes. When their elements turn into DEs, the
// load passes to the DEs at those faces (solver/model/coupled_model.hpp). The selection
// and function keys are those of BoundarySection.
struct LoadSection : SelectionKeys, FunctionKeys {
  LoadSection() { value = 1; } // a traction's factor, by default the traction itself
  std::string name;
  LoadKind kind = LoadKind::traction;
  std::array<double, 3> traction{0, 0, 0}; // Pa, at a function value of 1
  static void declare(Section<LoadSection>& s);
};

struct BodyForceSection {
  std::array<double, 3> acceleration{0, 0, 0}; // m/s², on every FE node and DE
  static void declare(Section<BodyForceSection>& s);
};

// A rigid impactor in penalty contact with the body (solver/model/impactor.hpp).
struct ImpactorSection {
  std::string name;
  ImpactorShape shape = ImpactorShape::sphere;
  std::array<double, 3> position{0, 0, 0}; // centre, or a point of the half-space's plane
  std::array<double, 3> axis{0, 0, 1};     // cylinder axis, or the half-space's outward normal
  double radius = 0, length = 0;           // m; length 0: an infinite cylinder
  double mass = 0;                         // kg
  std::array<double, 3> velocity{0, 0, 0}; // m/s at t = 0
  ImpactorMotion motion = ImpactorMotion::free;
  double kappa = 0.5;
  static void declare(Section<ImpactorSection>& s);
};

struct ProbeSection {
  std::string name;
  std::array<double, 3> point{0, 0, 0};
  static void declare(Section<ProbeSection>& s);
};

struct OutputSection {
  std::int64_t frames = 20;       // snapshots over the run (plus the initial one)
  std::int64_t history_every = 0; // steps between history rows; 0: about 2000 rows per run
  static void declare(Section<OutputSection>& s);
};

struct CaseFile {
  std::string title;
  std::array<double, 3> initial_velocity{0, 0, 0}; // of the whole body at t = 0
  MeshSection mesh;
  MaterialSection material;
  TimeSection time;
  DeSection de;
  RemeshSection remesh;
  std::vector<BoundarySection> boundary_conditions;
  std::vector<LoadSection> loads;
  BodyForceSection body_force;
  std::vector<ImpactorSection> impactors;
  std::vector<ProbeSection> probes;
  OutputSection output;
  static void declare(Section<CaseFile>& s);
};

} // namespace fdem
