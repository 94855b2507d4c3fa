#include "solver/remesh/remesher.hpp"

#include "cooker/radius_distribution.hpp"
#include "cooker/resource_guard.hpp"
#include "shared/util/log.hpp"
#include "shared/util/scoped_timer.hpp"
#include "solver/common/state_archive.hpp"
#include "solver/remesh/junction.hpp"
#include "solver/remesh/transfer.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace fdem {

namespace {

// The region map after the event: the packed elements and the merged regions' become
// `region`.
std::vector<Index> region_map_after(std::span<const Index> element_region, const EventPlan& plan,
                                    Index region) {
  std::vector<Index> out(element_region.begin(), element_region.end());
  for (const Index e : plan.pack_elements) out[static_cast<std::size_t>(e)] = region;
  for (Index& r : out)
    if (plan.merged.count(r)) r = region;
  return out;
}

// The DEs after the event: the kept old ones (all, or with repack those outside the merged
// regions), then the new ones. old_to_new: each old DE's index after the event, or −1.
DeSet combined_des(const DeSet& old, const EventPlan& plan, Index region, const DeSet& fresh,
                   std::vector<Index>& old_to_new) {
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(old.size()));
  for (Index q = 0; q < old.size(); ++q)
    keep[static_cast<std::size_t>(q)] =
        !plan.repack || !plan.merged.count(old.region[static_cast<std::size_t>(q)]);
  DeSet all = old.select(keep, old_to_new);
  for (Index& r : all.region)
    if (plan.merged.count(r)) r = region;
  all.append(fresh);
  return all;
}

void log_junction_strains(const DemModel& de, std::span<const Index> junction) {
  if (junction.empty()) return;
  double worst = 0.0, sum = 0.0;
  for (const Index b : junction) {
    const double e = de.beam_response(b).elongation / de.beams().section[b].length;
    worst = std::max(worst, std::abs(e));
    sum += std::abs(e);
  }
  log::info("junction beams start at axial strains up to ", worst, " (mean |strain| ",
            sum / static_cast<double>(junction.size()), ")");
}

} // namespace

Remesher::Remesher(RemeshSettings settings, std::optional<SubstitutionCriterion> criterion)
    : s_(std::move(settings)), criterion_(std::move(criterion)), pack_seed_(s_.packing.seed) {}

CookConfig cook_config_of(const PackingSettings& packing, std::uint64_t seed) {
  CookConfig cook;
  cook.radii.kind = radius_kind_from_string(packing.radius_distribution);
  cook.radii.mean = packing.radius_mean;
  cook.radii.spread = packing.radius_spread;
  cook.seed = seed;
  cook.coordination = packing.coordination_target;
  // The run's own thread count: the cooker's automatic choice, the cores idle now, reads
  // the load the run itself (or the run before it) made and would pack on one.
  cook.threads = omp_get_max_threads();
  return cook;
}

PackingCost packing_cost(const PackingSettings& packing, const VolumeMesh& mesh, double tile_size) {
  const CookConfig cook = cook_config_of(packing, packing.seed);
  cook.radii.validate();
  PackingCost c;
  c.spheres_per_volume = cook.volume_fraction / cook.radii.mean_volume();
  c.bytes_per_sphere = cooker::sphere_cost(cook).bytes;
  c.one_tile = (tile_size > 0.0 ? tile_size : automatic_tile_size(mesh, cook)) == whole_mesh_tile;
  return c;
}

CookConfig Remesher::cook_config(std::uint64_t seed) const {
  return cook_config_of(s_.packing, seed);
}

void Remesher::make_template(CoupledModel& model) {
  if (s_.template_on_demand) {
    const CookConfig cook = cook_config(s_.packing.seed);
    const double size = s_.template_tile_size > 0.0 ? s_.template_tile_size
                                                    : automatic_tile_size(model.fe().mesh, cook);
    // The bond rule of one packing of the whole mesh: the first tile's automatic ε.
    template_ = make_tiled_template(model.fe().mesh, model.adjacency(), cook, size, std::nullopt);
    model.use_template_elements(template_->element);
    if (size == whole_mesh_tile)
      log::info("packing template on demand: one tile, the whole mesh (",
                model.fe().mesh.type == ElementType::T4 ? "a T4 mesh" : "at most 150,000 DEs",
                "; remesh.template_tile_size sets tiles)");
    else
      log::info("packing template on demand: ", template_->tiles.num_tiles(), " tiles of ", size,
                " m");
    return;
  }
  try {
    // The case's seed, not the event counter: a resumed run makes the same template.
    template_ =
        make_packing_template(model.fe().mesh, model.adjacency(), cook_config(s_.packing.seed));
  } catch (const InputError& e) {
    throw_input("remesh.packing template (one packing of the whole mesh): ", e.what(),
                "; remesh.packing per_region packs only the substituted parts");
  }
  model.use_template_elements(template_->element);
  pack_seconds_ += template_->seconds;
  log::info("packing template: ", template_->size(), " DEs, ", template_->packing.num_bonds(),
            " bonds over the whole mesh in ", template_->seconds, " s");
}

Filling Remesher::fill(CoupledModel& model, const EventPlan& plan, const DeSet& old, bool initial) {
  if (plan.from_template) {
    if (!template_) make_template(model);
    const double before = template_->seconds;
    const std::vector<Index> tiles =
        pack_tiles_for(*template_, model.fe().mesh, model.adjacency(), plan.pack_elements);
    if (!tiles.empty()) {
      model.use_template_elements(template_->element);
      log::info("packing template: ", tiles.size(), " tiles packed in ",
                template_->seconds - before, " s (", template_->tile_order.size(), " of ",
                template_->tiles.num_tiles(), ", ", template_->size(), " DEs, ",
                template_->packing.num_bonds(), " bonds)");
    }
    return fill_from_template(*template_, model.fe().mesh, model.adjacency(), plan,
                              s_.packing.fe_density, model.fe_state().element_active, initial);
  }
  const JunctionGap gap{s_.packing.calibrated_bond_rule, s_.packing.calibrated_gap_factor,
                        bond_gap_factor_};
  return fill_with_cooker(model.fe().mesh, model.adjacency(), plan, cook_config(pack_seed_++),
                          s_.packing.fe_density, old, model.element_region(), gap, initial);
}

EventRecord Remesher::initial_region(CoupledModel& model, const std::vector<Index>& elements) {
  return substitute(model, elements, {}, 0.0, /*initial=*/true);
}

EventRecord Remesher::substitute(CoupledModel& m, const std::vector<Index>& new_elements,
                                 const std::vector<Index>& merged_regions, double dt,
                                 bool initial) {
  const ScopedTimer t_all;
  EventRecord rec;
  rec.time = m.time();
  const EventPlan plan = plan_event(m.fe().mesh, m.adjacency(), m.element_region(), new_elements,
                                    merged_regions, s_.coalescence, s_.source, m.time());
  const double energy_before =
      m.fe_mechanical_energy() +
      (m.de() ? m.de()->energies().kinetic() + m.de()->energies().elastic() : 0.0);
  const DeSet old = m.de_set();

  // Filler.
  const ScopedTimer t_pack;
  const Filling filling = fill(m, plan, old, initial);
  const PackedRegion& region = filling.region;
  if (bond_gap_factor_ <= 0.0 || plan.repack || plan.merged.empty())
    bond_gap_factor_ = std::max(bond_gap_factor_, region.report.quality.gap_factor);
  for (const auto& w : region.report.warnings) log::warn(w);
  rec.seconds_packing = t_pack.seconds();
  pack_seconds_ += rec.seconds_packing;
  const Packing& pk = region.packing;

  // Transfer.
  const ScopedTimer t_transfer;
  TransferredFields tf = transfer_fields(m.fe(), m.fe_state(), m.element_region(), plan, pk, old);
  rec.seconds_transfer = t_transfer.seconds();
  match_momentum(m.fe(), m.fe_state(), plan, pk, region.density, old, tf);

  // The new region id: the lowest of the merged ones, or a fresh one.
  const Index region_id = plan.merged.empty() ? next_region_++ : *plan.merged.begin();
  std::vector<Index> element_region = region_map_after(m.element_region(), plan, region_id);
  std::vector<Index> old_to_new;
  DeSet all =
      combined_des(old, plan, region_id,
                   new_des(pk, tf, region.density, region_id, filling.template_ids), old_to_new);
  const Index first_new = all.size() - pk.num_particles();

  const std::vector<Index> junction_beams =
      add_junction(m, plan, filling, element_region, region_id, first_new, all);

  // Model update: the coupling rows before it, by the DEs' indices after it, tell the
  // correction which old DEs changed rows.
  std::vector<CouplingRow> old_rows;
  for (const CouplingPoint& cp : m.coupling().interface().points)
    if (const Index p = old_to_new[static_cast<std::size_t>(cp.particle)]; p >= 0)
      old_rows.emplace_back(p, cp.point);
  rec.seconds_factorisation =
      m.replace(plan.new_elements, std::move(element_region), all, first_new, initial);

  // Correction.
  bool junction_relaxed = false;
  if (s_.compatibility_correction && m.coupling().num_points() > 0) {
    const ScopedTimer t_correct;
    junction_relaxed = correct_new_des(m, all, first_new, junction_beams, old_rows, s_.correction);
    rec.seconds_correction = t_correct.seconds();
  }
  if (!junction_beams.empty() && !junction_relaxed)
    m.rebond_beams(corrected_junction_rests(std::span(all.rest).last(junction_beams.size()), all,
                                            m.de()->particles().position,
                                            m.de()->particles().orientation));
  if (!initial) m.start(dt);

  // Event record.
  const DemModel& de = *m.de();
  const Index junction = static_cast<Index>(junction_beams.size());
  log_junction_strains(de, junction_beams);
  rec.elements_removed = static_cast<Index>(plan.new_elements.size());
  rec.des_added = pk.num_particles();
  rec.beams_added = pk.num_bonds() + junction;
  const double energy_after =
      m.fe_mechanical_energy() + de.energies().kinetic() + de.energies().elastic();
  rec.energy_jump = energy_before > 0 ? (energy_after - energy_before) / energy_before : 0.0;
  if (!initial) {
    ++num_events_;
    event_times_.push_back(m.time());
    worst_energy_jump_ = std::max(worst_energy_jump_, std::abs(rec.energy_jump));
  }
  log::info(initial ? "initial DE region: " : "substitution at t = ",
            initial ? "" : std::to_string(m.time()),
            initial ? "" : " s: ", plan.new_elements.size(), " elements -> ", rec.des_added,
            " DEs, ", rec.beams_added, " beams (", junction,
            " across the junction), merged regions ", merged_regions.size(),
            plan.repack ? " (repacked)" : "", ", energy jump ", rec.energy_jump, ", ",
            t_all.seconds(), " s");
  return rec;
}

std::vector<Index> Remesher::add_junction(const CoupledModel& m, const EventPlan& plan,
                                          const Filling& filling,
                                          std::span<const Index> element_region, Index region,
                                          Index first_new, DeSet& all) const {
  BondList bonds;
  if (!plan.repack && (plan.from_template ? first_new > 0 : !plan.merged.empty()))
    bonds = plan.from_template
                ? template_junction(*template_, all, first_new, filling.template_ids)
                : gap_junction(m.fe().mesh, m.adjacency(), element_region, plan.new_elements,
                               region, all, first_new, filling.region.report.quality.gap_factor);
  const Index begin = all.num_beams();
  all.append_beams(bonds, junction_rests(bonds,
                                         fe_relaxed_ends(m.fe(), m.fe_state(), plan.new_elements,
                                                         bonds, first_new, all),
                                         all));
  std::vector<Index> beams(bonds.size());
  for (std::size_t k = 0; k < bonds.size(); ++k) beams[k] = begin + static_cast<Index>(k);
  return beams;
}

std::vector<EventRecord> Remesher::substitute_plan(CoupledModel& m, const RegionPlan& plan,
                                                   double dt, bool stop_at_unpackable_piece) {
  const std::vector<std::vector<Index>> pieces =
      s_.coalescence == Coalescence::extend && !plan.merged_regions.empty()
          ? extend_pieces(m.fe().mesh, m.adjacency(), plan.new_elements)
          : std::vector<std::vector<Index>>{plan.new_elements};
  std::vector<EventRecord> out{substitute(m, pieces.front(), plan.merged_regions, dt, false)};
  // The other pieces extend the region just made.
  for (std::size_t k = 1; k < pieces.size(); ++k) {
    const Index region = m.element_region()[static_cast<std::size_t>(pieces.front().front())];
    try {
      out.push_back(substitute(m, pieces[k], {region}, dt, false));
    } catch (const RegionNotPackable& e) {
      if (!stop_at_unpackable_piece) throw;
      // The state has changed, so this plan cannot be grown and retried: the piece waits
      // for the next round.
      log::info("piece of ", pieces[k].size(), " elements not packable (", e.what(),
                "); left to the next round");
      break;
    }
  }
  return out;
}

EventRecord Remesher::substitute_now(CoupledModel& m, std::span<const Index> elements, double dt) {
  SelectionRule rule;
  rule.grow_layers = s_.grow_layers;
  rule.new_part_manifold = s_.coalescence == Coalescence::extend;
  const std::vector<RegionPlan> plans = select_regions(
      m.fe().mesh, m.adjacency(), elements, m.fe_state().element_active, m.element_region(), rule);
  if (plans.size() != 1)
    throw_input("substitute_now: the ", elements.size(), " elements form ", plans.size(),
                " regions (allowed: one)");
  const std::vector<EventRecord> records = substitute_plan(m, plans.front(), dt, false);
  // The pieces as one record.
  EventRecord all = records.front();
  for (std::size_t k = 1; k < records.size(); ++k) all.merge(records[k]);
  return all;
}

std::vector<EventRecord> Remesher::apply(CoupledModel& m, double dt) {
  std::vector<EventRecord> out;
  if (!criterion_ || m.fe_active() == 0) return out;
  constexpr int kMaxExtraLayers = 4;
  for (int round = 0; round < 16 && num_events_ < s_.max_events; ++round) {
    const std::vector<Index> seeds = criterion_->elements_meeting(m.fe(), m.fe_state());
    if (seeds.empty()) break;
    // A region thinner than the particles cannot be packed: grow it by one layer at a time
    // (elements smaller than the DEs, at a notch for instance).
    for (int extra = 0;; ++extra) {
      SelectionRule rule;
      rule.grow_layers = s_.grow_layers + extra;
      rule.new_part_manifold = s_.coalescence == Coalescence::extend;
      const std::vector<RegionPlan> plans = select_regions(
          m.fe().mesh, m.adjacency(), seeds, m.fe_state().element_active, m.element_region(), rule);
      if (plans.empty()) return out;
      try {
        for (EventRecord& r : substitute_plan(m, plans.front(), dt, true)) out.push_back(r);
        break;
      } catch (const RegionNotPackable& e) {
        if (extra == kMaxExtraLayers)
          throw_runtime("substitution at t = ", m.time(), " s: the region of ",
                        plans.front().new_elements.size(),
                        " elements cannot be packed even grown by ", extra, " layers: ", e.what());
        log::info("region of ", plans.front().new_elements.size(), " elements not packable (",
                  e.what(), "); growing it by one layer");
      }
    }
    if (m.fe_active() == 0) break;
  }
  return out;
}

void Remesher::save_state(StateArchive& a) const {
  const std::string p = "sim/";
  a.put_index(p + "next_region", next_region_);
  a.put_index(p + "pack_seed", static_cast<Index>(pack_seed_));
  a.put_scalar(p + "bond_gap_factor", bond_gap_factor_);
  a.put_scalar(p + "pack_seconds", pack_seconds_);
  a.put_index(p + "num_events", num_events_);
  a.put(p + "event_times", std::span<const double>(event_times_));
  a.put_scalar(p + "worst_energy_jump", worst_energy_jump_);
  if (template_ && template_->on_demand())
    a.put(p + "template_tiles", std::span<const std::int64_t>(template_->tile_order));
}

void Remesher::restore_state(const StateArchive& a, CoupledModel& model) {
  const std::string p = "sim/";
  if (template_ && template_->on_demand()) {
    const std::vector<std::int64_t> tiles = a.integers(p + "template_tiles");
    // Those the case's initial region needed are packed already, first.
    const std::size_t made = template_->tile_order.size();
    if (tiles.size() < made ||
        !std::equal(template_->tile_order.begin(), template_->tile_order.end(), tiles.begin()))
      throw_input("checkpoint: its template tiles do not begin with the ", made,
                  " this case packs at the start (the checkpoint is from another case or "
                  "version)");
    for (const std::int64_t u : std::span(tiles).subspan(made)) {
      if (u < 0 || u >= template_->tiles.num_tiles() ||
          template_->tile_packed[static_cast<std::size_t>(u)])
        throw_input("checkpoint: template tile ", u, " of ", template_->tiles.num_tiles(),
                    " (the checkpoint is from another case or version)");
      pack_tile(*template_, model.fe().mesh, model.adjacency(), static_cast<Index>(u));
    }
    model.use_template_elements(template_->element);
  }
  next_region_ = a.index(p + "next_region");
  pack_seed_ = static_cast<std::uint64_t>(a.index(p + "pack_seed"));
  bond_gap_factor_ = a.scalar(p + "bond_gap_factor");
  pack_seconds_ = a.scalar(p + "pack_seconds");
  num_events_ = a.index(p + "num_events");
  event_times_ = a.doubles(p + "event_times");
  worst_energy_jump_ = a.scalar(p + "worst_energy_jump");
}

} // namespace fdem
