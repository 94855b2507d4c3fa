#include "solver/remesh/transfer.hpp"

#include "solver/remesh/de_interpolation.hpp"

#include <cmath>
#include <numbers>

namespace fdem {

TransferredFields transfer_fields(const FemModel& fe, const FemState& fs,
                                  std::span<const Index> element_region, const EventPlan& plan,
                                  const Packing& pk, const DeSet& old) {
  TransferredFields tf = transfer_from_fe(fe, fs, plan.pack_elements, pk.position);
  if (!plan.repack) return tf;
  const Index n_new = pk.num_particles();
  std::vector<Index> from_de;
  for (Index p = 0; p < n_new; ++p)
    if (plan.merged.count(
            element_region[static_cast<std::size_t>(tf.element[static_cast<std::size_t>(p)])]))
      from_de.push_back(p);
  std::vector<Index> old_ids;
  for (Index q = 0; q < old.size(); ++q)
    if (plan.merged.count(old.region[static_cast<std::size_t>(q)])) old_ids.push_back(q);
  if (from_de.empty() || old_ids.size() < 4) return tf;
  MatX3d old_ref(static_cast<Index>(old_ids.size()), 3),
      query(static_cast<Index>(from_de.size()), 3);
  Eigen::MatrixXd values(static_cast<Index>(old_ids.size()), 12);
  for (std::size_t k = 0; k < old_ids.size(); ++k) {
    const Index q = old_ids[k];
    old_ref.row(static_cast<Index>(k)) = old.reference.row(q);
    values.row(static_cast<Index>(k)) << old.position.row(q) - old.reference.row(q),
        old.velocity.row(q),
        rotation_vector_from_quat(old.orientation[static_cast<std::size_t>(q)]).transpose(),
        old.angular_velocity.row(q);
  }
  for (std::size_t k = 0; k < from_de.size(); ++k)
    query.row(static_cast<Index>(k)) = pk.position.row(from_de[k]);
  const DeInterpolator interp(old_ref);
  const Eigen::MatrixXd v = interpolate(interp.weights(query), values);
  for (std::size_t k = 0; k < from_de.size(); ++k) {
    const Index p = from_de[k];
    tf.displacement.row(p) = v.row(static_cast<Index>(k)).segment<3>(0);
    tf.velocity.row(p) = v.row(static_cast<Index>(k)).segment<3>(3);
    tf.orientation[static_cast<std::size_t>(p)] =
        quat_from_rotation_vector(v.row(static_cast<Index>(k)).segment<3>(6).transpose());
    tf.angular_velocity.row(p) = v.row(static_cast<Index>(k)).segment<3>(9);
  }
  return tf;
}

void match_momentum(const FemModel& fe, const FemState& fs, const EventPlan& plan,
                    const Packing& pk, double density, const DeSet& old, TransferredFields& tf) {
  const Index n_new = pk.num_particles();
  const Eigen::VectorXd new_mass =
      density * 4.0 / 3.0 * std::numbers::pi * pk.radius.array().cube();
  Vec3 p_replaced = Vec3::Zero();
  const int npe = fe.nodes_per_element;
  for (const Index e : plan.new_elements)
    for (int a = 0; a < npe; ++a)
      p_replaced += fe.element_node_mass[static_cast<std::size_t>(e * npe + a)] *
                    fs.v.row(fe.mesh.elements(e, a)).transpose();
  if (plan.repack)
    for (Index q = 0; q < old.size(); ++q)
      if (plan.merged.count(old.region[static_cast<std::size_t>(q)]))
        p_replaced += old.density[q] * 4.0 / 3.0 * std::numbers::pi * std::pow(old.radius[q], 3) *
                      old.velocity.row(q).transpose();
  Vec3 p_new = Vec3::Zero();
  for (Index p = 0; p < n_new; ++p) p_new += new_mass[p] * tf.velocity.row(p).transpose();
  const Vec3 dv = (p_replaced - p_new) / new_mass.sum();
  for (Index p = 0; p < n_new; ++p) tf.velocity.row(p) += dv.transpose();
}

DeSet new_des(const Packing& pk, const TransferredFields& tf, double density, Index region,
              std::span<const Index> template_ids) {
  const Index n = pk.num_particles();
  DeSet d;
  d.resize(n);
  for (Index p = 0; p < n; ++p) {
    d.reference.row(p) = pk.position.row(p);
    d.position.row(p) = pk.position.row(p) + tf.displacement.row(p);
    d.velocity.row(p) = tf.velocity.row(p);
    d.angular_velocity.row(p) = tf.angular_velocity.row(p);
    d.radius[p] = pk.radius[p];
    d.density[p] = density;
    d.on_boundary[static_cast<std::size_t>(p)] = pk.on_boundary[static_cast<std::size_t>(p)];
    d.orientation[static_cast<std::size_t>(p)] = tf.orientation[static_cast<std::size_t>(p)];
    d.region[static_cast<std::size_t>(p)] = region;
    d.template_id[static_cast<std::size_t>(p)] =
        template_ids.empty() ? -1 : template_ids[static_cast<std::size_t>(p)];
  }
  d.pairs = pk.pairs;
  d.broken.assign(static_cast<std::size_t>(pk.num_bonds()), 0);
  return d;
}

} // namespace fdem
