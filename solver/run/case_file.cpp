#include "solver/run/case_file.hpp"

#include "shared/config/parameters.hpp"

namespace fdem {

void NotchedPlateSection::declare(Section<NotchedPlateSection>& s) {
  using S = NotchedPlateSection;
  s.real("length", &S::length, Range::positive(), "x, the loading direction [m]");
  s.real("width", &S::width, Range::positive(), "y [m]");
  s.real("thickness", &S::thickness, Range::positive(), "z [m]");
  s.real("notch_depth", &S::notch_depth, Range::positive(), "along y from each notched edge [m]");
  s.real("notch_width", &S::notch_width, Range::positive(), "along x, centred on length/2 [m]");
  s.boolean("both_edges", &S::both_edges, "notches on both edges (false: one, from y = 0)");
  s.real("element_size", &S::element_size, Range::positive(), "cell size away from the notch [m]");
  s.real("notch_element_size", &S::notch_element_size, Range::positive(),
         "cell size at the notch faces [m]");
  s.integer("layers", &S::layers, Range::closed(1, 1000), "cells through the thickness");
}

void KalthoffSection::declare(Section<KalthoffSection>& s) {
  using S = KalthoffSection;
  s.real("length", &S::length, Range::positive(), "x, from the impacted edge [m]");
  s.real("height", &S::height, Range::positive(), "y, from the symmetry plane [m]");
  s.real("thickness", &S::thickness, Range::positive(), "z [m]");
  s.real("notch_offset", &S::notch_offset, Range::positive(), "y of the notch centre line [m]");
  s.real("notch_length", &S::notch_length, Range::positive(), "x of the notch tip [m]");
  s.real("notch_width", &S::notch_width, Range::positive(), "slot width along y [m]");
  s.real("element_size", &S::element_size, Range::positive(), "cell size away from the notch [m]");
  s.real("notch_element_size", &S::notch_element_size, Range::positive(),
         "cell size at the notch tip and flanks [m]");
  s.integer("layers", &S::layers, Range::closed(1, 1000), "cells through the thickness");
}

void MeshSection::declare(Section<MeshSection>& s) {
  s.choice("source", &MeshSection::source,
           {{"box", MeshSource::box},
            {"file", MeshSource::file},
            {"notched_plate", MeshSource::notched_plate},
            {"kalthoff", MeshSource::kalthoff}},
           "box: a structured block; file: a Gmsh mesh; notched_plate: the paper's Figure 19 "
           "specimen; kalthoff: the Kalthoff-Winkler half plate (Table 4)");
  s.string("file", &MeshSection::file, "file: Gmsh .msh (v2 or v4), relative to the case file");
  s.vec3("lo", &MeshSection::lo, Range::any(), "box: lower corner [m]");
  s.vec3("hi", &MeshSection::hi, Range::any(), "box: upper corner [m]");
  s.vec3("cells", &MeshSection::cells, Range::closed(1, 1e4),
         "box: elements along x, y, z (whole numbers)");
  s.choice("element", &MeshSection::element, {{"H8", ElementType::H8}, {"T4", ElementType::T4}},
           "box and generators: hexahedra, or each hexahedron split into 6 tetrahedra");
  s.section("notched_plate", &MeshSection::notched_plate, "notched_plate: its dimensions");
  s.section("kalthoff", &MeshSection::kalthoff, "kalthoff: its dimensions");
}

void MaterialSection::declare(Section<MaterialSection>& s) {
  s.real("young", &MaterialSection::young, required, Range::positive(), "Young's modulus E [Pa]");
  s.real("poisson", &MaterialSection::poisson, required, Range::open(-1, 0.5),
         "Poisson's ratio nu");
  s.real("density", &MaterialSection::density, required, Range::positive(),
         "density rho [kg/m^3]; the DEs get the mass of the FE volume they replace");
}

void TimeSection::declare(Section<TimeSection>& s) {
  s.real("end_time", &TimeSection::end_time, required, Range::positive(), "simulated time [s]");
  s.real("safety", &TimeSection::safety, Range::left_open(0, 1),
         "dt = safety * min(dt_FE, dt_DE), both guaranteed-stable bounds");
  s.integer("max_steps", &TimeSection::max_steps, Range::closed(1, 1e15),
            "refuse a run that needs more steps than this (end_time / dt, checked at the start "
            "and whenever new DEs shorten the step): a typo in end_time or in a material "
            "constant would otherwise run for years");
}

void DeSection::declare(Section<DeSection>& s) {
  s.choice(
      "initial_region", &DeSection::initial_region,
      {{"none", InitialRegion::none}, {"all", InitialRegion::all}, {"box", InitialRegion::box}},
      "elements replaced by DEs from the start: none, all, or those whose centroid is in "
      "[region_lo, region_hi]");
  s.vec3("region_lo", &DeSection::region_lo, Range::any(), "box region: lower corner [m]");
  s.vec3("region_hi", &DeSection::region_hi, Range::any(), "box region: upper corner [m]");
  s.real("radius_mean", &DeSection::radius_mean, Range::non_negative(),
         "mean DE radius [m]; required when there are DEs");
  s.real("radius_spread", &DeSection::radius_spread, Range::closed(0, 2),
         "relative radius spread (must match the calibration recipe)");
  s.choice("radius_distribution", &DeSection::radius_distribution,
           {"uniform", "normal", "lognormal"}, "radius law (must match the calibration recipe)");
  s.integer("seed", &DeSection::seed, Range::non_negative(), "packing seed");
  s.string("recipe", &DeSection::recipe, "calibration recipe name (calibrate --recipe)");
  s.string("calibration_cache", &DeSection::calibration_cache,
           "calibration cache file, relative to the case file");
  s.real("nu_mu", &DeSection::nu_mu, Range::open(-1, 0.5), "beam Poisson ratio nu_mu");
  s.choice("failure", &DeSection::failure,
           {{"none", FailureLaw::none},
            {"axial_strain", FailureLaw::axial_strain},
            {"beam_stress", FailureLaw::beam_stress}},
           "beam failure law (eq. 47 / 49)");
  s.real("failure_threshold", &DeSection::failure_threshold, Range::any(),
         "failure threshold (strain, or stress in Pa); < 0: the calibrated failure strain");
  s.boolean("contact", &DeSection::contact, "contact between DEs without an intact beam");
  s.boolean("lever_arm", &DeSection::lever_arm,
            "couple the DE's point on the FE face (v + omega x d) instead of its centre "
            "(eq. 24 exactly: false)");
  s.choice("coupling_point", &DeSection::coupling_point,
           {{"midpoint", CouplingPointRule::midpoint},
            {"face", CouplingPointRule::face},
            {"centre", CouplingPointRule::centre}},
           "where a coupled DE's row reads the FE velocity: midpoint (half way from its face "
           "point X* to its centre, the FE element's field extrapolated there from X*, with the "
           "lever arm over the other half: first-order exact in the compliance of the slab "
           "between face and centre), face (at X*, eq. 24 with lever_arm: the slab is rigid) "
           "or centre (the slab follows the FE field and pries the element across)");
  s.choice("bond_rule", &DeSection::bond_rule,
           {{"calibrated", BondRule::calibrated}, {"coordination", BondRule::coordination}},
           "bond gap factor of the parts an extend event packs: calibrated (the calibration "
           "entry's, the rule its E_mu and r_mu were fitted with) or coordination (the largest "
           "of the regions so far, each of which reaches the recipe's mean coordination); new "
           "regions always follow the coordination rule");
}

void RemeshSection::declare(Section<RemeshSection>& s) {
  s.boolean("enabled", &RemeshSection::enabled,
            "substitute FE by DE where the criterion is met during the run");
  s.choice("criterion", &RemeshSection::criterion,
           {"max_principal_strain", "equivalent_strain", "max_principal_stress",
            "strain_energy_density"},
           "substitution criterion, max over an element's Gauss points (eq. 48, 50)");
  s.real("threshold", &RemeshSection::threshold, Range::non_negative(),
         "criterion threshold (strain, Pa, or J/m^3); required > 0 when enabled");
  s.integer("check_every", &RemeshSection::check_every, Range::closed(1, 1e9),
            "steps between criterion checks");
  s.integer("grow_layers", &RemeshSection::grow_layers, Range::closed(0, 100),
            "grow each selection by this many element layers (the paper: 0)");
  s.choice("coalescence", &RemeshSection::coalescence,
           {{"extend", Coalescence::extend}, {"repack", Coalescence::repack}},
           "a new region touching a DE region: extend (keep the old DEs and their broken beams, "
           "pack the new elements, bond across the junction) or repack (the paper: repack the "
           "merged region, interpolate the old DE fields; loses the crack)");
  s.choice("packing", &RemeshSection::packing,
           {{"template", PartSource::packing_template}, {"per_region", PartSource::per_region}},
           "where the DEs of a new or extending part come from (repack events always pack "
           "anew): template (cut from one packing, so parts meet as inside one packing and "
           "junction beams are its bonds) or per_region (the cooker packs each part, an "
           "extension against the old DEs)");
  s.choice("template", &RemeshSection::template_mode,
           {{"on_demand", TemplateMode::on_demand}, {"whole", TemplateMode::whole}},
           "with packing template: on_demand (packed tile by tile where events first need "
           "DEs, each tile against the tiles packed before it and continuing the packing its "
           "neighbours' margins began, so tiles no event needs are never packed; a body of at "
           "most 150,000 DEs, a T4 mesh or a body that starts all DE is one tile) or whole (the "
           "whole mesh packed at once before the run)");
  s.real("template_tile_size", &RemeshSection::template_tile_size, Range::non_negative(),
         "m, edge of the on-demand template's tiles (0: automatic, three element sizes within "
         "4,000 to 200,000 DEs a tile, or one tile for a body of at most 150,000 DEs or a T4 "
         "mesh)");
  s.boolean("compatibility_correction", &RemeshSection::compatibility_correction,
            "sec. 5.3: move the new interface DEs where the coupling expects them");
  s.boolean("relax_new_des", &RemeshSection::relax_new_des,
            "with the compatibility correction: also bring the new DEs to the static "
            "equilibrium of their own beams between the coupled ones (false: keep the beam "
            "forces of the transferred state, the paper's eq. 45)");
  s.integer("relax_depth", &RemeshSection::relax_depth, Range::closed(0, 100),
            "with relax_new_des, on an extension: the old DEs at the junction (an end of a "
            "junction beam, or a coupling row that changed) and those up to this many beams "
            "from them are relaxed with the new part, so the junction starts balanced "
            "without loading the old DEs behind it (0: the junction DEs only)");
  s.integer("max_events", &RemeshSection::max_events, Range::closed(0, 1e9),
            "stop substituting after this many events");
}

namespace {

// The selection keys of a condition or a load. The members are SelectionKeys' and
// FunctionKeys', taken as members of S (a base's member pointer converts to the derived's).
template <class S>
void declare_selection(Section<S>& s, const std::string& what) {
  using Vec = std::array<double, 3> S::*;
  s.choice("select", static_cast<NodeSelection S::*>(&S::select),
           {{"plane", NodeSelection::plane},
            {"box", NodeSelection::box},
            {"group", NodeSelection::group},
            {"all", NodeSelection::all}},
           what);
  s.vec3("point", static_cast<Vec>(&S::point), Range::any(), "plane: a point on it [m]");
  s.vec3("normal", static_cast<Vec>(&S::normal), Range::any(), "plane: its normal");
  s.vec3("box_lo", static_cast<Vec>(&S::box_lo), Range::any(), "box: lower corner [m]");
  s.vec3("box_hi", static_cast<Vec>(&S::box_hi), Range::any(), "box: upper corner [m]");
  s.string("group", static_cast<std::string S::*>(&S::group),
           "group: physical group name of the mesh");
}

// The time function keys of a condition or a load.
template <class S>
void declare_function(Section<S>& s, const std::string& what, const std::string& constant) {
  using Real = double S::*;
  using Reals = std::vector<double> S::*;
  s.choice("function", static_cast<FunctionKind S::*>(&S::function),
           {{"constant", FunctionKind::constant},
            {"ramp", FunctionKind::ramp},
            {"sinusoid", FunctionKind::sinusoid},
            {"table", FunctionKind::table}},
           what);
  s.real("value", static_cast<Real>(&S::value), Range::any(), constant);
  s.real("amplitude", static_cast<Real>(&S::amplitude), Range::any(),
         "sinusoid: offset + amplitude sin(2 pi t / period + phase)");
  s.real("period", static_cast<Real>(&S::period), Range::positive(), "sinusoid: period [s]");
  s.real("phase", static_cast<Real>(&S::phase), Range::any(), "sinusoid: phase [rad]");
  s.real("offset", static_cast<Real>(&S::offset), Range::any(), "sinusoid: offset");
  s.real("t0", static_cast<Real>(&S::t0), Range::any(), "ramp: start time [s]");
  s.real("t1", static_cast<Real>(&S::t1), Range::any(), "ramp: end time [s]");
  s.real("v0", static_cast<Real>(&S::v0), Range::any(), "ramp: value up to t0");
  s.real("v1", static_cast<Real>(&S::v1), Range::any(), "ramp: value from t1");
  s.reals("times", static_cast<Reals>(&S::times), Range::any(), "table: times [s], increasing");
  s.reals("values", static_cast<Reals>(&S::values), Range::any(), "table: values");
}

} // namespace

void BoundarySection::declare(Section<BoundarySection>& s) {
  s.string("name", &BoundarySection::name, required, "unique name; keys /history/reaction/<name>");
  s.choice("kind", &BoundarySection::kind,
           {{"fixed", ConditionKind::fixed},
            {"symmetry", ConditionKind::symmetry},
            {"displacement", ConditionKind::displacement},
            {"velocity", ConditionKind::velocity}},
           "fixed: zero motion (DEs also lose rotation); symmetry: zero normal motion; "
           "displacement / velocity: the function on the components");
  declare_selection(
      s, "which FE nodes and DEs: near a plane, in a box, a mesh node group (FE only), all");
  s.real("tolerance", static_cast<double BoundarySection::*>(&BoundarySection::tolerance),
         Range::non_negative(),
         "plane/box distance tolerance [m] (0: 1e-9 x mesh diagonal); a DE is selected when "
         "its surface is within it, so boundary DEs one radius inside count");
  s.strings("components", &BoundarySection::components,
            "displacement/velocity/fixed: the Cartesian components (x, y, z)");
  s.integer("axis", &BoundarySection::axis, Range::closed(0, 2),
            "symmetry: the plane's normal axis (0 x, 1 y, 2 z)");
  declare_function(s, "time function of the imposed value", "constant: the value");
}

void LoadSection::declare(Section<LoadSection>& s) {
  s.string("name", &LoadSection::name, required,
           "unique name; keys /history/reaction/<name>, the force the load applies at that "
           "time (FE faces and DEs together)");
  s.choice("kind", &LoadSection::kind,
           {{"traction", LoadKind::traction}, {"pressure", LoadKind::pressure}},
           "traction: the vector `traction` times the function [Pa]; pressure: the function is "
           "p [Pa], acting against each face's outward normal in the reference configuration "
           "(a fixed direction, not a follower load; positive pushes into the body)");
  declare_selection(s, "which faces: the free faces of the mesh all of whose nodes lie near a "
                       "plane, in a box, in a mesh node group, or all free faces");
  s.real("tolerance", static_cast<double LoadSection::*>(&LoadSection::tolerance),
         Range::non_negative(), "plane/box distance tolerance [m] (0: 1e-9 x mesh diagonal)");
  s.vec3("traction", &LoadSection::traction, Range::any(),
         "traction: the traction vector [Pa] at a function value of 1");
  declare_function(s, "time function of the load",
                   "constant: the value (traction: a factor on `traction`; pressure: p [Pa])");
}

void BodyForceSection::declare(Section<BodyForceSection>& s) {
  s.vec3("acceleration", &BodyForceSection::acceleration, Range::any(),
         "a constant body force per unit mass [m/s^2] on every FE node and DE (gravity: "
         "[0, 0, -9.81]); its work counts in the energy balance");
}

void ImpactorSection::declare(Section<ImpactorSection>& s) {
  s.string("name", &ImpactorSection::name, required,
           "unique name; keys /history/series/impactor_<name> (position, velocity, and the "
           "body's force on it: 9 columns)");
  s.choice("shape", &ImpactorSection::shape,
           {{"sphere", ImpactorShape::sphere},
            {"cylinder", ImpactorShape::cylinder},
            {"half_space", ImpactorShape::half_space}},
           "a sphere, a cylinder (finite with `length`, else infinite) or a half-space (a "
           "rigid wall behind a plane)");
  s.vec3("position", &ImpactorSection::position, required, Range::any(),
         "centre of the sphere or cylinder, or a point of the half-space's plane [m]");
  s.vec3("axis", &ImpactorSection::axis, Range::any(),
         "cylinder: its axis; half-space: the plane's normal, pointing out of the wall "
         "towards the body");
  s.real("radius", &ImpactorSection::radius, Range::non_negative(),
         "sphere, cylinder: radius [m] (> 0)");
  s.real("length", &ImpactorSection::length, Range::non_negative(),
         "cylinder: length along its axis [m] (0: infinite)");
  s.real("mass", &ImpactorSection::mass, Range::non_negative(),
         "mass [kg] (> 0 unless motion is imposed)");
  s.vec3("velocity", &ImpactorSection::velocity, Range::any(), "velocity at t = 0 [m/s]");
  s.choice("motion", &ImpactorSection::motion,
           {{"free", ImpactorMotion::free}, {"imposed", ImpactorMotion::imposed}},
           "free: moved by the contact forces (momentum exchanged with the body); imposed: "
           "keeps its velocity whatever the force");
  s.real("kappa", &ImpactorSection::kappa, Range::closed(1e-3, 1.0),
         "penalty: each contact point of mass m gets the stiffness m (kappa/dt)^2, an "
         "oscillation at kappa/dt that keeps the explicit step stable");
}

void ProbeSection::declare(Section<ProbeSection>& s) {
  s.string("name", &ProbeSection::name, required,
           "unique name; keys /history/series/<name>_fe and <name>_de");
  s.vec3("point", &ProbeSection::point, required, Range::any(),
         "a point on the FE-DE interface: at the coupled DE point X* nearest to it, the FE "
         "displacement (X*_M) and the DE's (X*_m) are recorded");
}

void OutputSection::declare(Section<OutputSection>& s) {
  s.integer("frames", &OutputSection::frames, Range::closed(0, 100000),
            "snapshots in results.h5 over the run, besides the initial one");
  s.integer("history_every", &OutputSection::history_every, Range::closed(0, 1e12),
            "steps between history rows; 0: about 2000 rows over the run");
}

void CaseFile::declare(Section<CaseFile>& s) {
  s.string("title", &CaseFile::title, "free text, stored in the results");
  s.vec3("initial_velocity", &CaseFile::initial_velocity, Range::any(),
         "velocity of the whole body at t = 0 [m/s] (conditions override it where they act)");
  s.section("mesh", &CaseFile::mesh, required, "the FE mesh of the whole body");
  s.section("material", &CaseFile::material, required, "linear elastic material");
  s.section("time", &CaseFile::time, required, "time integration");
  s.section("de", &CaseFile::de, "discrete elements");
  s.section("remesh", &CaseFile::remesh, "adaptive FE to DE substitution");
  s.list("boundary_conditions", &CaseFile::boundary_conditions,
         "kinematic conditions on FE nodes and DEs");
  s.list("loads", &CaseFile::loads,
         "tractions and pressures on free faces, passed to the DEs at those faces when their "
         "elements are substituted");
  s.section("body_force", &CaseFile::body_force, "a body force on FE and DE alike");
  s.list("impactors", &CaseFile::impactors,
         "rigid bodies in penalty contact with the FE nodes and DEs");
  s.list("probes", &CaseFile::probes, "interface displacement probes");
  s.section("output", &CaseFile::output, "what results.h5 holds");
}

} // namespace fdem
