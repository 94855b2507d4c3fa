#pragma once
// The transfer stage (sec. 5.1 and 5.2): the fields of an event's new DEs, and their
// momentum. Each new DE takes the FE fields at its reference position (field_transfer.hpp,
// eq. 26–27, θ = ½ ∇×u); in a repack event the DEs inside the old regions' elements take
// the old DEs' fields instead, through a Delaunay tetrahedralisation of the old centres
// (de_interpolation.hpp). A uniform velocity change then gives the new DEs exactly the
// linear momentum of what they replace: the FE shares of the replaced elements at vⁿ and,
// repacking, the dropped DEs.
#include "shared/io/packing.hpp"
#include "solver/fem/fem_model.hpp"
#include "solver/model/de_set.hpp"
#include "solver/remesh/event_plan.hpp"
#include "solver/remesh/field_transfer.hpp"

#include <span>

namespace fdem {

// element_region (e): the regions before the event. `old`: the DEs before it.
TransferredFields transfer_fields(const FemModel& fe, const FemState& fs,
                                  std::span<const Index> element_region, const EventPlan& plan,
                                  const Packing& packing, const DeSet& old);

// Adds one velocity to every new DE so Σ m v equals the replaced momentum. The new DEs
// weigh density · 4/3 π r³.
void match_momentum(const FemModel& fe, const FemState& fs, const EventPlan& plan,
                    const Packing& packing, double density, const DeSet& old,
                    TransferredFields& fields);

// The new DEs as a set: reference = packed centres, position = reference + u, the
// transferred velocities and orientations, `density`, `region`, and their template ids
// (empty: packed on their own); the packing's bonds as beams.
DeSet new_des(const Packing& packing, const TransferredFields& fields, double density, Index region,
              std::span<const Index> template_ids);

} // namespace fdem
