// The solver's case file (solver/run/case_file.hpp): every key's default is declared once,
// as the member initialiser of its section struct, so the declared defaults (what
// docs/case_file.md lists and an absent key takes) are the values a default-constructed
// CaseFile holds.
#include "solver/run/case_file.hpp"

#include "shared/config/parameters.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using fdem::Key;
using fdem::Kind;
using fdem::SectionSpec;

// Walks the spec over a value-initialised object: each key that is not required has a
// declared default equal to the member's value. Lists are walked over one
// value-initialised entry. Returns the number of keys compared.
int expect_defaults_are_initial_values(const SectionSpec& spec, void* obj,
                                       const std::string& path) {
  int compared = 0;
  for (const Key& k : spec.keys()) {
    const std::string name = path.empty() ? k.name : path + "." + k.name;
    if (k.kind == Kind::section) {
      compared += expect_defaults_are_initial_values(*k.sub, k.sub_object(obj), name);
    } else if (k.kind == Kind::section_list) {
      k.list_resize(obj, 1);
      compared += expect_defaults_are_initial_values(*k.sub, k.list_element(obj, 0), name + "[]");
      k.list_resize(obj, 0);
    } else if (k.required) {
      EXPECT_FALSE(k.default_value.has_value()) << name;
    } else {
      EXPECT_TRUE(k.default_value.has_value()) << name;
      if (!k.default_value) continue;
      EXPECT_EQ(fdem::detail::format_value(k, k.get(obj)),
                fdem::detail::format_value(k, *k.default_value))
          << name;
      EXPECT_TRUE(k.get(obj) == *k.default_value) << name; // exactly, not only as printed
      ++compared;
    }
  }
  return compared;
}

} // namespace

TEST(CaseFileDefaults, EveryDeclaredDefaultIsTheStructInitialiser) {
  fdem::CaseFile c{};
  const int compared = expect_defaults_are_initial_values(*fdem::spec_of<fdem::CaseFile>(), &c, "");
  // Every key but the required ones: title and initial_velocity, mesh 6 (+ notched_plate 9,
  // kalthoff 9), material 0, time 2, de 16, remesh 13, a boundary condition 22, a load 21,
  // body_force 1, an impactor 8, a probe 0, output 2.
  EXPECT_EQ(compared, 2 + 24 + 0 + 2 + 16 + 13 + 22 + 21 + 1 + 8 + 0 + 2);
}

TEST(CaseFileDefaults, FillingTheDefaultsGivesTheDefaultConstructedCase) {
  // A case whose optional keys are all off their defaults: filling the declared defaults
  // over it gives back CaseFile{} (required keys are not filled and stay as set).
  fdem::CaseFile c;
  c.title = "changed";
  c.initial_velocity = {1, 2, 3};
  c.mesh.source = fdem::MeshSource::kalthoff;
  c.mesh.kalthoff.layers = 5;
  c.mesh.notched_plate.both_edges = false;
  c.time.safety = 0.9;
  c.de.radius_spread = 0.1;
  c.de.coupling_point = fdem::CouplingPointRule::face;
  c.remesh.enabled = true;
  c.remesh.relax_depth = 0;
  c.output.frames = 3;
  c.boundary_conditions.resize(2);
  fdem::detail::fill_defaults(*fdem::spec_of<fdem::CaseFile>(), &c);
  EXPECT_EQ(fdem::to_yaml(c), fdem::to_yaml(fdem::CaseFile{}));
  EXPECT_EQ(fdem::to_yaml(fdem::defaults<fdem::CaseFile>()), fdem::to_yaml(fdem::CaseFile{}));
}
