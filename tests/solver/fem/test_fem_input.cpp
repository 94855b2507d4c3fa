// Bad input is an InputError with one line that says what, where and what is
// allowed; never a crash.

#include "shared/util/error.hpp"
#include "solver/fem/central_difference.hpp"
#include "tests/solver/fem/fem_test_meshes.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace fdem {
namespace {

// Runs f, expects an InputError whose message contains every one of `parts`.
void expect_input_error(const std::function<void()>& f, std::initializer_list<const char*> parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const char* p : parts)
      EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
  }
}

VolumeMesh small_box(ElementType type = ElementType::H8) {
  return make_box(Vec3::Zero(), Vec3(1, 1, 1), {2, 2, 2}, type);
}

const ElasticMaterial ok = elastic_material(1e9, 0.3, 1000.0);

TEST(FemInput, MaterialOutOfRange) {
  expect_input_error([] { elastic_material(-1e9, 0.3, 1000.0); }, {"Young", "-1000000000", "> 0"});
  expect_input_error([] { elastic_material(1e9, 0.5, 1000.0); },
                     {"Poisson", "0.5", "-1 < nu < 0.5"});
  expect_input_error([] { elastic_material(1e9, 0.7, 1000.0); }, {"Poisson", "0.7"});
  expect_input_error([] { elastic_material(1e9, -1.0, 1000.0); }, {"Poisson"});
  expect_input_error([] { elastic_material(1e9, 0.3, 0.0); }, {"density"});
  expect_input_error([] { elastic_material(NAN, 0.3, 1.0); }, {"Young"});
  // A material filled by hand is checked by the model too.
  expect_input_error(
      [] {
        make_fem_model(small_box(), ElasticMaterial{1e9, 0.5, 1.0});
      },
      {"FE material", "Poisson"});
}

TEST(FemInput, MissingGroupNamesTheGroupsThereAre) {
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok,
                       {BoundaryCondition::fixed("clamp", NodeSelector::named("left"))});
      },
      {"boundary condition 'clamp'", "no node group 'left'", "xmin", "zmax"});
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok, {},
                       {InitialVelocity{NodeSelector::named("nope"), Vec3(1, 0, 0)}});
      },
      {"initial velocity 0", "'nope'"});
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok, {}, {},
                       {NodalLoad{"push", NodeSelector::named("top"), Vec3(1, 0, 0)}});
      },
      {"load 'push'", "'top'"});
}

TEST(FemInput, SelectorsThatSelectNothingOrAreDegenerate) {
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok,
                       {BoundaryCondition::fixed(
                           "far", NodeSelector::in_box(Box3{Vec3(5, 5, 5), Vec3(6, 6, 6)}))});
      },
      {"'far'", "selects no node"});
  expect_input_error(
      [] {
        make_fem_model(
            small_box(), ok,
            {BoundaryCondition::fixed("p", NodeSelector::on_plane(Vec3(0, 0, 0), Vec3(0, 0, 0)))});
      },
      {"'p'", "zero normal"});
}

TEST(FemInput, BoundaryConditionConflictsAndNames) {
  const auto sine = TimeFunction::sinusoid(1e-3, 1.0);
  expect_input_error(
      [&] {
        make_fem_model(small_box(), ok,
                       {BoundaryCondition::fixed("a", NodeSelector::named("xmin")),
                        BoundaryCondition::displacement("b", NodeSelector::named("zmin"),
                                                        {true, false, false}, sine)});
      },
      {"'b'", "already constrained", "'a'"});
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok,
                       {BoundaryCondition::fixed("a", NodeSelector::named("xmin")),
                        BoundaryCondition::fixed("a", NodeSelector::named("xmax"))});
      },
      {"'a'", "used twice"});
  expect_input_error([] { BoundaryCondition::symmetry("s", NodeSelector::named("xmin"), 3); },
                     {"'s'", "axis 3", "0, 1 or 2"});
  expect_input_error(
      [] {
        make_fem_model(small_box(), ok,
                       {BoundaryCondition::symmetry("s", NodeSelector::named("xmin"), 1)});
      },
      {"'s'", "one plane"});
  expect_input_error(
      [] {
        make_fem_model(
            small_box(), ok,
            {BoundaryCondition::fixed("none", NodeSelector::named("xmin"), {false, false, false})});
      },
      {"'none'", "no component"});
  // Two zero conditions on one dof are fine (the corner of two clamped faces).
  EXPECT_NO_THROW(
      make_fem_model(small_box(), ok,
                     {BoundaryCondition::fixed("a", NodeSelector::named("xmin")),
                      BoundaryCondition::symmetry("b", NodeSelector::named("ymin"), 1)}));
}

TEST(FemInput, BrokenMeshes) {
  VolumeMesh inverted = small_box();
  std::swap(inverted.elements(3, 0), inverted.elements(3, 1));
  std::swap(inverted.elements(3, 4), inverted.elements(3, 5));
  expect_input_error([&] { make_fem_model(inverted, ok); }, {"H8 element 3", "inverted"});

  VolumeMesh flat_tet = small_box(ElementType::T4);
  std::swap(flat_tet.elements(7, 1), flat_tet.elements(7, 2));
  expect_input_error([&] { make_fem_model(flat_tet, ok); }, {"T4 element 7", "inverted"});

  VolumeMesh out_of_range = small_box();
  out_of_range.elements(2, 5) = 1000;
  expect_input_error([&] { make_fem_model(out_of_range, ok); }, {"element 2", "node 1000"});

  VolumeMesh repeated = small_box();
  repeated.elements(1, 2) = repeated.elements(1, 0);
  expect_input_error([&] { make_fem_model(repeated, ok); }, {"element 1", "twice"});

  VolumeMesh wrong_type = small_box();
  wrong_type.type = ElementType::T4;
  expect_input_error([&] { make_fem_model(wrong_type, ok); }, {"T4", "4 node indices", "8"});

  VolumeMesh bad_group = small_box();
  bad_group.node_groups["xmin"].push_back(999);
  expect_input_error(
      [&] {
        make_fem_model(bad_group, ok, {BoundaryCondition::fixed("c", NodeSelector::named("xmin"))});
      },
      {"'xmin'", "node 999"});
}

TEST(FemInput, BadTimeStep) {
  const FemModel model = make_fem_model(small_box(), ok);
  FemState s = make_state(model);
  expect_input_error([&] { step(model, s, 0.0); }, {"dt = 0", "> 0"});
  expect_input_error([&] { step(model, s, -1e-6); }, {"dt"});
}

} // namespace
} // namespace fdem
