#include "solver/output/model_output.hpp"

#include "solver/fem/gauss_fields.hpp"

#include <algorithm>
#include <limits>

namespace fdem {

namespace {

// The displacement of the material point X* of a coupled DE (its centre's displacement
// plus the rotation of its lever arm d = X* − X) and the FE displacement at X*.
Vec3 de_point_displacement(const DemModel& de, const CouplingPoint& cp) {
  const ParticleState& ps = de.particles();
  const Vec3 x0 = ps.reference.row(cp.particle).transpose();
  const Vec3 d = cp.point - x0;
  return ps.position.row(cp.particle).transpose() - x0 +
         ps.orientation[static_cast<std::size_t>(cp.particle)] * d - d;
}

Vec3 fe_point_displacement(const FemState& fs, const CouplingPoint& cp) {
  Vec3 u = Vec3::Zero();
  for (int a = 0; a < cp.num_nodes; ++a) u += cp.shape[a] * fs.u.row(cp.nodes[a]).transpose();
  return u;
}

void add_fe_part(const FemModel& fe, const FemState& fs, Index active, FrameData& f) {
  const int npe = fe.nodes_per_element;
  std::vector<Index> compact(static_cast<std::size_t>(fe.num_nodes()), -1);
  std::vector<Index> nodes;
  for (Index e = 0; e < fe.num_elements(); ++e)
    if (fs.element_active[static_cast<std::size_t>(e)])
      for (int a = 0; a < npe; ++a) {
        const Index i = fe.mesh.elements(e, a);
        if (compact[static_cast<std::size_t>(i)] < 0) {
          compact[static_cast<std::size_t>(i)] = 0;
          nodes.push_back(i);
        }
      }
  std::sort(nodes.begin(), nodes.end());
  for (std::size_t k = 0; k < nodes.size(); ++k)
    compact[static_cast<std::size_t>(nodes[k])] = static_cast<Index>(k);
  f.fe_nodes.resize(static_cast<Index>(nodes.size()), 3);
  f.fe_displacement.resize(static_cast<Index>(nodes.size()), 3);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    f.fe_nodes.row(static_cast<Index>(k)) = fe.mesh.nodes.row(nodes[k]);
    f.fe_displacement.row(static_cast<Index>(k)) = fs.u.row(nodes[k]);
  }
  const Eigen::VectorXd strain = element_max_principal_strain(fe, fs);
  f.fe_elements.resize(active, npe);
  f.fe_max_principal_strain.resize(active);
  Index row = 0;
  for (Index e = 0; e < fe.num_elements(); ++e) {
    if (!fs.element_active[static_cast<std::size_t>(e)]) continue;
    for (int a = 0; a < npe; ++a)
      f.fe_elements(row, a) = compact[static_cast<std::size_t>(fe.mesh.elements(e, a))];
    f.fe_max_principal_strain[row] = strain[e];
    ++row;
  }
}

void add_de_part(const DemModel& de, const CouplingInterface& iface, FrameData& f) {
  const ParticleState& ps = de.particles();
  f.de_position = ps.position;
  f.de_radius = ps.radius;
  f.de_velocity = ps.velocity;
  f.de_rotation.resize(ps.size(), 4);
  for (Index p = 0; p < ps.size(); ++p) {
    const Quat& q = ps.orientation[static_cast<std::size_t>(p)];
    f.de_rotation.row(p) << q.w(), q.x(), q.y(), q.z();
  }
  f.de_coupled.assign(static_cast<std::size_t>(ps.size()), 0);
  for (const CouplingPoint& c : iface.points)
    f.de_coupled[static_cast<std::size_t>(c.particle)] = 1;
  const BeamSet& beams = de.beams();
  f.beam_pairs = beams.pairs;
  f.beam_broken = beams.broken;
  f.beam_axial_strain.resize(beams.size());
  for (Index b = 0; b < beams.size(); ++b) {
    const double l =
        (ps.position.row(beams.pairs(b, 1)) - ps.position.row(beams.pairs(b, 0))).norm();
    const double l0 = beams.section[static_cast<std::size_t>(b)].length;
    // A broken beam has no strain: NaN, which a viewer's colour map leaves out (its ends'
    // distance after the break would swamp the scale; docs/results_format.md).
    f.beam_axial_strain[b] = beams.broken[static_cast<std::size_t>(b)]
                                 ? std::numeric_limits<double>::quiet_NaN()
                                 : (l - l0) / l0;
  }
}

} // namespace

FrameData frame_of(const CoupledModel& m) {
  FrameData f;
  f.time = m.time();
  f.fe_type = m.fe().mesh.type;
  if (m.fe_active() > 0) add_fe_part(m.fe(), m.fe_state(), m.fe_active(), f);
  if (m.de()) add_de_part(*m.de(), m.coupling().interface(), f);
  return f;
}

HistoryRow history_row_of(const CoupledModel& m, std::span<const std::string> condition_names,
                          std::span<const ProbePoint> probes) {
  HistoryRow row;
  row.time = m.time();
  const EnergyBudget b = m.budget();
  row.energy_kinetic = b.kinetic;
  row.energy_elastic = b.elastic;
  row.energy_dissipated = b.dissipated;
  row.work_external = b.external;
  const FemState& fs = m.fe_state();
  const DemModel* de = m.de();
  for (std::size_t k = 0; k < condition_names.size(); ++k) {
    Vec3 r = Vec3::Zero();
    if (m.fe_active() > 0 && k < fs.reaction.size()) r += fs.reaction[k];
    if (de && m.de_condition(k) >= 0) r += de->reaction(m.de_condition(k));
    row.reaction.emplace_back(condition_names[k], r);
  }
  for (std::size_t k = 0; k < m.fe().surface_loads.size(); ++k)
    row.reaction.emplace_back(m.fe().surface_loads[k].name, m.load_resultant(k));
  for (const Impactor& imp : m.impactors())
    row.series.emplace_back("impactor_" + imp.name,
                            std::vector<double>{imp.position.x(), imp.position.y(),
                                                imp.position.z(), imp.velocity.x(),
                                                imp.velocity.y(), imp.velocity.z(), imp.force.x(),
                                                imp.force.y(), imp.force.z()});
  row.series.emplace_back("work_coupling", std::vector<double>{b.coupling});
  row.series.emplace_back("energy_residual", std::vector<double>{b.residual});
  row.series.emplace_back(
      "fe_de_counts", std::vector<double>{static_cast<double>(m.fe_active()),
                                          de ? static_cast<double>(de->num_particles()) : 0.0,
                                          de ? static_cast<double>(de->num_broken_beams()) : 0.0});
  double gap = 0.0, scale = 0.0;
  const auto& pts = m.coupling().interface().points;
  if (m.coupled())
    for (const CouplingPoint& cp : pts) {
      const Vec3 uf = fe_point_displacement(fs, cp);
      gap = std::max(gap, (uf - de_point_displacement(*de, cp)).norm());
      scale = std::max(scale, uf.norm());
    }
  row.series.emplace_back("interface_gap", std::vector<double>{gap, scale});
  for (const ProbePoint& p : probes) {
    // The coupled DE whose face point X* is nearest the probe: the paper's virtual points
    // X*_m (DE side) and X*_M (FE side) of Figure 15 are the same material point seen
    // from both sides.
    Vec3 uf = Vec3::Zero(), ud = Vec3::Zero();
    if (m.coupled() && m.coupling().num_points() > 0) {
      std::size_t best = 0;
      for (std::size_t k = 1; k < pts.size(); ++k)
        if ((pts[k].point - p.point).norm() < (pts[best].point - p.point).norm()) best = k;
      uf = fe_point_displacement(fs, pts[best]);
      ud = de_point_displacement(*de, pts[best]);
    }
    row.series.emplace_back(p.name + "_fe", std::vector<double>{uf.x(), uf.y(), uf.z()});
    row.series.emplace_back(p.name + "_de", std::vector<double>{ud.x(), ud.y(), ud.z()});
  }
  return row;
}

} // namespace fdem
