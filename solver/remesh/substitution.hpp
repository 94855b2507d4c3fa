#pragma once
// When and where finite elements are replaced by discrete elements (sec. 3): the substitution
// criterion that marks elements (eq. 48, 50), and the selection that turns the marked elements
// into packable regions, coalesced with the DE regions they touch (sec. 3, 5.2).
//
// Substitution criteria are strategies with one documented signature,
//   double point_value(const double strain[6], const double stress[6]) const,
// the criterion's quantity at one Gauss point (Voigt order and tensor shear components of
// element_kernels.hpp). An element's value is the max over its Gauss points, and it meets the
// criterion when that value is strictly above the threshold, as in eq. 48 (max ε > 0.008).
//
//   "max_principal_strain"   ε₁ = largest eigenvalue of ε                     (eq. 48, 50; default)
//   "equivalent_strain"      ε_eq = √(⅔ e:e), e = ε − ⅓ tr(ε) I              (von Mises; equals
//                            ε for uniaxial stress at ν = ½, ⅔(1+ν)ε at any ν)
//   "max_principal_stress"   σ₁ = largest eigenvalue of σ  [Pa]
//   "strain_energy_density"  W = ½ σ:ε  [J/m³]

#include "shared/mesh/boundary_shell.hpp"
#include "shared/mesh/volume_mesh.hpp"
#include "solver/fem/fem_model.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fdem {

class SubstitutionCriterion {
public:
  enum class Kind { max_principal_strain, equivalent_strain, max_principal_stress, energy_density };

  static constexpr std::string_view default_name = "max_principal_strain";

  // The paper's notched-plate criterion, max ε₁ > 0.008 (eq. 48).
  SubstitutionCriterion() = default;

  // threshold > 0 and finite (a strain, Pa or J/m³ depending on the criterion); an unknown name
  // or a bad threshold throws InputError listing what is allowed.
  static SubstitutionCriterion from_name(std::string_view name, double threshold);
  static std::vector<std::string> names();

  double point_value(const double strain[6], const double stress[6]) const;

  // (e): the max over each active element's Gauss points; −∞ for inactive elements, so that
  // they never meet any threshold. The overload with `out` reuses its storage (no allocation
  // once it has the right size): the criterion is evaluated every few steps on every element.
  Eigen::VectorXd element_values(const FemModel& model, const FemState& state) const;
  void element_values(const FemModel& model, const FemState& state, Eigen::VectorXd& out) const;

  // Ascending ids of the active elements whose value is > threshold. The overload with `out`
  // reuses its capacity. It decides without computing the values (no eigen-solve), 3× faster
  // than element_values for the principal criteria on H8 (4.3e6 against 1.3e6 elements/s on
  // one core, test_substitution.cpp): the hot path of a run. The overload taking `values` (as
  // element_values gives them) serves a caller that stores the values anyway.
  std::vector<Index> elements_meeting(const FemModel& model, const FemState& state) const;
  void elements_meeting(const FemModel& model, const FemState& state,
                        std::vector<Index>& out) const;
  std::vector<Index> elements_meeting(const Eigen::VectorXd& values) const;

  Kind kind() const { return kind_; }
  double threshold() const { return threshold_; }
  const std::string& name() const;
  std::string describe() const; // "max_principal_strain: max eps_1 > 0.008"

private:
  SubstitutionCriterion(Kind kind, double threshold) : kind_(kind), threshold_(threshold) {}
  Kind kind_ = Kind::max_principal_strain;
  double threshold_ = 0.008;
};

// How the marked elements are grown before packing.
struct SelectionRule {
  // Layers of face neighbours (among active FE) added around the marked elements, so that a
  // crack starting in a marked element has DE room to run before it meets the FE interface.
  int grow_layers = 0;
  // For the `extend` coalescence, where the new elements are packed on their own against the
  // kept DEs: make the new elements alone packable too (step 3b below), so that an event does
  // not have to repack the merged region (which loses its crack and interpolates the old DE
  // fields across the notch and the crack faces).
  bool new_part_manifold = false;
};

// One substitution region: the FE elements to replace now, and the existing DE regions it
// coalesces with. The DE region to pack is new_elements ∪ the elements of merged_regions.
struct RegionPlan {
  std::vector<Index> new_elements;   // ascending, active FE elements
  std::vector<Index> merged_regions; // ascending region ids (values of element_region)
};

// From the elements meeting the criterion to the regions to pack:
//   1. the seeds (duplicates allowed, any order) are grown by rule.grow_layers layers of face
//      neighbours among active elements;
//   2. every existing DE region sharing at least one node with the selection is merged with
//      it. Node contact, not only face contact: the paper always merges neighbouring DE
//      domains (sec. 3) so that no junction of two packings becomes a preferential crack
//      plane, and two DE regions touching along an edge or at a corner would leave a sliver
//      of FE between them that a crack could not cross. New parts touching each other at a
//      node are joined for the same reason;
//   3. the union U = selection ∪ merged regions is made packable (its boundary a closed
//      2-manifold, extract_boundary_shell): at each non-manifold node, every active element
//      and every DE region using that node joins, then 2–3 repeat until U is manifold. Filling
//      the whole star of the node is the simple rule that always works on a manifold mesh
//      (the node becomes interior to U or a regular boundary point); it adds at most the
//      elements around a few nodes;
//   3b. with rule.new_part_manifold: the new elements alone (the selection) are made packable
//      too, with active elements only (DE regions cannot join a new part): those holding two
//      of the non-manifold nodes (along an edge contact), or where there are none the whole
//      star of each non-manifold node (a corner contact); then 2–3b repeat. Where no active
//      element is left to add (the node's star is new elements and DE regions only) the plan
//      is returned as it is: its new elements then touch each other only across kept DEs, and
//      the caller packs their face-connected pieces one after the other (or repacks);
//   4. U is split into face-connected components (elements of one DE region count as
//      connected); since U is manifold, components share no node. One plan per component,
//      in ascending order of its smallest new element.
// element_active (e): 1 for FE elements still computed (FemState::element_active);
// element_region (e): the DE region an inactive element was replaced by, −1 for FE (and for
// removed elements that belong to no region: never selected).
// InputError: sizes not matching the mesh, a seed out of range or not an active FE element, an
// active element with a region, grow_layers < 0. RuntimeError (naming the node) when a
// non-manifold node has no element left to add, which needs removed elements without a region
// or a mesh that is itself non-manifold there.
std::vector<RegionPlan> select_regions(const VolumeMesh& mesh, const FaceAdjacency& adjacency,
                                       std::span<const Index> seeds,
                                       std::span<const std::uint8_t> element_active,
                                       std::span<const Index> element_region,
                                       const SelectionRule& rule = {});

} // namespace fdem
