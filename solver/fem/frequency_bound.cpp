#include "solver/fem/frequency_bound.hpp"

#include <algorithm>

namespace fdem::detail {

namespace {

double element_frequency(const FemModel& model, Index e, const double* split) {
  const auto se = static_cast<std::size_t>(e);
  const double lambda = model.material.lambda(), mu = model.material.mu();
  return model.mesh.type == ElementType::H8 ? h8_max_frequency(model.h8[se], split, lambda, mu)
                                            : t4_max_frequency(model.t4[se], split, lambda, mu);
}

// Splits node i's mass among its active elements with weights share · ω_e².
void split_node(const FemModel& model, FemState& s, Index i) {
  const int npe = model.nodes_per_element;
  const auto begin = model.node_offsets[static_cast<std::size_t>(i)];
  const auto end = model.node_offsets[static_cast<std::size_t>(i + 1)];
  double total = 0.0;
  for (Index k = begin; k < end; ++k) {
    const auto slot = static_cast<std::size_t>(model.node_slots[static_cast<std::size_t>(k)]);
    const auto e = slot / static_cast<std::size_t>(npe);
    if (!s.element_active[e]) continue;
    const double w = s.element_frequency[e];
    total += model.element_node_mass[slot] * w * w;
  }
  for (Index k = begin; k < end; ++k) {
    const auto slot = static_cast<std::size_t>(model.node_slots[static_cast<std::size_t>(k)]);
    const auto e = slot / static_cast<std::size_t>(npe);
    if (!s.element_active[e]) continue;
    const double w = s.element_frequency[e];
    s.frequency_mass_split[slot] = s.mass[i] * model.element_node_mass[slot] * w * w / total;
  }
}

} // namespace

void compute_frequency_bound(const FemModel& model, FemState& s) {
  const Index ne = model.num_elements();
  const Index n = model.num_nodes();
  const int npe = model.nodes_per_element;
  s.element_frequency.assign(static_cast<std::size_t>(ne), 0.0);
  s.frequency_mass_split = model.element_node_mass;
#pragma omp parallel for schedule(dynamic, 64)
  for (Index e = 0; e < ne; ++e)
    if (s.element_active[static_cast<std::size_t>(e)])
      s.element_frequency[static_cast<std::size_t>(e)] =
          element_frequency(model, e, &model.element_node_mass[static_cast<std::size_t>(e * npe)]);
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < n; ++i)
    if (s.node_active[static_cast<std::size_t>(i)]) split_node(model, s, i);
#pragma omp parallel for schedule(dynamic, 64)
  for (Index e = 0; e < ne; ++e)
    if (s.element_active[static_cast<std::size_t>(e)])
      s.element_frequency[static_cast<std::size_t>(e)] =
          element_frequency(model, e, &s.frequency_mass_split[static_cast<std::size_t>(e * npe)]);
}

void update_frequency_bound(const FemModel& model, FemState& s, const std::vector<Index>& nodes) {
  const int npe = model.nodes_per_element;
  std::vector<Index> elements;
  for (const Index i : nodes) {
    if (s.node_active[static_cast<std::size_t>(i)]) split_node(model, s, i);
    for (Index k = model.node_offsets[static_cast<std::size_t>(i)];
         k < model.node_offsets[static_cast<std::size_t>(i + 1)]; ++k) {
      const Index e = model.node_slots[static_cast<std::size_t>(k)] / npe;
      if (s.element_active[static_cast<std::size_t>(e)]) elements.push_back(e);
    }
  }
  std::sort(elements.begin(), elements.end());
  elements.erase(std::unique(elements.begin(), elements.end()), elements.end());
  for (const Index e : elements)
    s.element_frequency[static_cast<std::size_t>(e)] =
        element_frequency(model, e, &s.frequency_mass_split[static_cast<std::size_t>(e * npe)]);
}

} // namespace fdem::detail
