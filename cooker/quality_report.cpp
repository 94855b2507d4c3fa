#include "cooker/quality_report.hpp"

#include "cooker/cell_list.hpp"
#include "cooker/random.hpp"
#include "cooker/relaxation.hpp"
#include "cooker/threads.hpp"
#include "shared/util/error.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

namespace fdem {

namespace {

std::string key(const char* name, std::size_t k) {
  std::ostringstream os;
  os << name << '_' << std::setw(2) << std::setfill('0') << k;
  return os.str();
}

} // namespace

std::map<std::string, double> QualityReport::attributes() const {
  std::map<std::string, double> a;
  const auto d = [](Index v) { return static_cast<double>(v); };
  a["particles"] = d(particles);
  a["bonds"] = d(bonds);
  a["shell_volume"] = shell_volume;
  a["volume_fraction_overall"] = volume_fraction_overall;
  a["volume_fraction_bulk"] = volume_fraction_bulk;
  a["volume_fraction_bulk_error"] = volume_fraction_bulk_error;
  a["bulk_depth"] = bulk_depth;
  a["samples"] = d(samples);
  a["bulk_samples"] = d(bulk_samples);
  a["profile_bin_width"] = profile_bin_width;
  for (std::size_t k = 0; k < profile_phi.size(); ++k) a[key("profile_phi", k)] = profile_phi[k];
  a["coordination_mean_bonded"] = coordination_mean_bonded;
  a["rattlers"] = d(rattlers);
  for (std::size_t z = 0; z < coordination_histogram.size(); ++z)
    a[key("coordination_hist", z)] = d(coordination_histogram[z]);
  a["bulk_particles"] = d(bulk_particles);
  a["coordination_mean_bulk"] = coordination_mean_bulk;
  a["coordination_scope_bulk"] = coordination_scope == "bulk" ? 1.0 : 0.0;
  a["gap_factor"] = gap_factor;
  a["fabric_deviator"] = fabric_deviator;
  a["fabric_deviator_bulk"] = fabric_deviator_bulk;
  a["overlap_max"] = overlap_max;
  a["overlap_mean"] = overlap_mean;
  a["wall_overlap_max"] = wall_overlap_max;
  for (std::size_t k = 0; k < radius_bin_edges.size(); ++k)
    a[key("radius_bin_edge", k)] = radius_bin_edges[k];
  for (std::size_t k = 0; k < radius_histogram.size(); ++k) {
    a[key("radius_hist", k)] = d(radius_histogram[k]);
    a[key("radius_expected", k)] = radius_expected[k];
  }
  a["radius_ks"] = radius_ks;
  a["on_boundary"] = d(on_boundary);
  a["outside"] = d(outside);
  a["wall_violations"] = d(wall_violations);
  a["sweeps"] = d(sweeps);
  a["radius_redraws"] = d(radius_redraws);
  return a;
}

std::string QualityReport::to_text() const {
  std::ostringstream os;
  os << std::setprecision(4);
  os << "particles " << particles << ", bonds " << bonds << ", on the wall " << on_boundary
     << ", outside the shell " << outside << ", wall violations " << wall_violations << '\n';
  os << "volume fraction: bulk " << volume_fraction_bulk << " ± " << volume_fraction_bulk_error
     << " (depth >= " << bulk_depth << " m, " << bulk_samples << " of " << samples
     << " samples), overall " << volume_fraction_overall << '\n';
  os << "density by depth (bins of " << profile_bin_width << " m):";
  for (double p : profile_phi) os << ' ' << std::fixed << std::setprecision(3) << p;
  os << std::defaultfloat << std::setprecision(4) << '\n';
  const char* how = coordination_scope == "bulk"  ? "automatic, from the bulk mean"
                    : coordination_scope == "all" ? "automatic, from the mean of all spheres"
                                                  : "fixed";
  os << "coordination: mean " << coordination_mean << " (bonded spheres "
     << coordination_mean_bonded << ", rattlers " << rattlers << "), bulk "
     << coordination_mean_bulk << " (" << bulk_particles << " spheres), gap factor " << gap_factor
     << " (" << how << "), histogram:";
  for (std::size_t z = 0; z < coordination_histogram.size(); ++z)
    if (coordination_histogram[z]) os << ' ' << z << ':' << coordination_histogram[z];
  os << '\n';
  os << "fabric deviator: " << fabric_deviator << " (bulk " << fabric_deviator_bulk << ")\n";
  os << "overlap / r: max " << overlap_max << ", mean " << overlap_mean << ", wall max "
     << wall_overlap_max << '\n';
  os << "radii: KS distance " << radius_ks << ", redraws " << radius_redraws << ", histogram"
     << " (observed/expected):";
  for (std::size_t k = 0; k < radius_histogram.size(); ++k)
    os << ' ' << radius_histogram[k] << '/' << std::fixed << std::setprecision(0)
       << radius_expected[k] << std::defaultfloat << std::setprecision(4);
  os << '\n' << "relaxation sweeps " << sweeps << '\n';
  return os.str();
}

namespace cooker {

QualityReport measure_quality(const QualityInput& in, const ShellQuery& query,
                              const CellGrid& grid) {
  const int threads = threads_for(in.samples, in.threads, 10000);
  const MatX3d& x = *in.position;
  const Eigen::VectorXd& r = *in.radius;
  const MatX2i& pairs = *in.pairs;
  const Index n = x.rows(), m = pairs.rows();
  const ShellGeometry& geometry = query.geometry();
  const double r_mean = in.radii->mean_radius();

  QualityReport q;
  q.particles = n;
  q.bonds = m;
  q.shell_volume = geometry.volume();
  q.bulk_depth = in.bulk_depth;
  q.gap_factor = in.gap_factor;
  q.coordination_scope = in.coordination_scope;
  double solid = 0.0;
  for (Index i = 0; i < n; ++i) solid += 4.0 / 3.0 * std::numbers::pi * r[i] * r[i] * r[i];
  q.volume_fraction_overall = solid / q.shell_volume;

  // Monte-Carlo density profile.
  q.profile_bin_width = 0.25 * r_mean;
  const auto nbins = static_cast<std::size_t>(std::ceil(in.bulk_depth / q.profile_bin_width));
  std::vector<Index> cells;
  for (Index c = 0; c < grid.num_cells(); ++c)
    if (grid.label[c] != CellLabel::outside) cells.push_back(c);
  if (n > 0 && !cells.empty() && in.samples > 0) {
    const CellList centres(x, r.maxCoeff());
    const double reach_boundary = grid.band + std::sqrt(3.0) * grid.h;
    const Index chunk = 4096, nchunks = (in.samples + chunk - 1) / chunk;
    // Per chunk and bin (the last bin is the bulk): points, covered points.
    std::vector<std::vector<Index>> hits(nchunks, std::vector<Index>(2 * (nbins + 1), 0));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (Index ch = 0; ch < nchunks; ++ch) {
      Rng rng(in.seed, stream(Stream::quality, ch));
      auto& h = hits[ch];
      for (Index s = ch * chunk; s < std::min(in.samples, (ch + 1) * chunk); ++s) {
        const Index c = cells[rng.below(cells.size())];
        const Vec3 p =
            grid.centre(c) +
            grid.h * Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        double depth = std::numeric_limits<double>::infinity();
        if (grid.label[c] == CellLabel::boundary) {
          const auto cl = query.closest(p, reach_boundary);
          if (!cl.found || !cl.inside) continue;
          depth = cl.distance;
        } else {
          const auto cl = query.closest(p, in.bulk_depth);
          if (cl.found) depth = cl.distance;
        }
        const std::size_t bin =
            depth >= in.bulk_depth
                ? nbins
                : std::min(nbins - 1, static_cast<std::size_t>(depth / q.profile_bin_width));
        bool covered = false;
        centres.for_each_near(p, [&](Index j) {
          if (!covered && (p - x.row(j).transpose()).squaredNorm() < r[j] * r[j]) covered = true;
        });
        ++h[2 * bin];
        if (covered) ++h[2 * bin + 1];
      }
    }
    std::vector<Index> total(2 * (nbins + 1), 0);
    for (const auto& h : hits)
      for (std::size_t k = 0; k < h.size(); ++k) total[k] += h[k];
    q.profile_phi.resize(nbins);
    for (std::size_t b = 0; b < nbins; ++b)
      q.profile_phi[b] = total[2 * b] ? double(total[2 * b + 1]) / double(total[2 * b]) : 0.0;
    q.bulk_samples = total[2 * nbins];
    const double nb = static_cast<double>(total[2 * nbins]);
    if (nb > 0) {
      q.volume_fraction_bulk = double(total[2 * nbins + 1]) / nb;
      q.volume_fraction_bulk_error =
          std::sqrt(q.volume_fraction_bulk * (1.0 - q.volume_fraction_bulk) / nb);
    }
    for (std::size_t k = 0; k < total.size(); k += 2) q.samples += total[k];
  }

  // Coordination.
  std::vector<Index> z(n, 0);
  for (Index b = 0; b < m; ++b) {
    ++z[pairs(b, 0)];
    ++z[pairs(b, 1)];
  }
  const Index zmax = n ? *std::max_element(z.begin(), z.end()) : 0;
  q.coordination_histogram.assign(zmax + 1, 0);
  for (Index zi : z) ++q.coordination_histogram[zi];
  q.rattlers = n ? q.coordination_histogram[0] : 0;
  q.coordination_mean = n ? 2.0 * m / n : 0.0;
  q.coordination_mean_bonded = n > q.rattlers ? 2.0 * m / double(n - q.rattlers) : 0.0;
  Index bulk_ends = 0;
  for (Index i = 0; i < n; ++i)
    if ((*in.depth)[i] >= in.bulk_depth) {
      ++q.bulk_particles;
      bulk_ends += z[i];
    }
  q.coordination_mean_bulk = q.bulk_particles ? double(bulk_ends) / double(q.bulk_particles) : 0.0;

  // Fabric.
  const auto deviator = [](const Mat3& f, Index count) {
    if (count == 0) return 0.0;
    const Mat3 a = f / double(count);
    return (a - a.trace() / 3.0 * Mat3::Identity()).norm();
  };
  Mat3 fabric = Mat3::Zero(), fabric_bulk = Mat3::Zero();
  Index m_bulk = 0;
  const std::vector<double>& depth = *in.depth;
  for (Index b = 0; b < m; ++b) {
    const Index i = pairs(b, 0), j = pairs(b, 1);
    const Vec3 d = (x.row(j) - x.row(i)).transpose().normalized();
    const Mat3 dd = d * d.transpose();
    fabric += dd;
    if (depth[i] >= in.bulk_depth && depth[j] >= in.bulk_depth) {
      fabric_bulk += dd;
      ++m_bulk;
    }
  }
  q.fabric_deviator = deviator(fabric, m);
  q.fabric_deviator_bulk = deviator(fabric_bulk, m_bulk);

  // Overlaps and the wall.
  const OverlapStats ov = measure_overlaps(x, r, grid, geometry);
  q.overlap_max = ov.max_pair;
  q.overlap_mean = ov.mean_pair;
  for (Index i = 0; i < n; ++i) {
    const double wall = (r[i] - depth[i]) / r[i];
    q.wall_overlap_max = std::max(q.wall_overlap_max, wall);
    if (wall > in.overlap_tolerance * (1.0 + 1e-9)) ++q.wall_violations;
    q.outside += (*in.outside)[i] ? 1 : 0;
    q.on_boundary += (*in.on_boundary)[i] ? 1 : 0;
  }

  // Radii against the law.
  const RadiusDistribution& law = *in.radii;
  const int bins = law.r_max() > law.r_min() ? 10 : 1;
  q.radius_bin_edges.resize(bins + 1);
  for (int k = 0; k <= bins; ++k)
    q.radius_bin_edges[k] = law.r_min() + (law.r_max() - law.r_min()) * k / bins;
  q.radius_histogram.assign(bins, 0);
  q.radius_expected.resize(bins);
  for (int k = 0; k < bins; ++k)
    q.radius_expected[k] =
        bins == 1 ? double(n)
                  : n * (law.cdf(q.radius_bin_edges[k + 1]) - law.cdf(q.radius_bin_edges[k]));
  std::vector<double> sorted(r.data(), r.data() + n);
  std::sort(sorted.begin(), sorted.end());
  for (double ri : sorted) {
    const double u = bins == 1 ? 0.0 : (ri - law.r_min()) / (law.r_max() - law.r_min()) * bins;
    ++q.radius_histogram[std::clamp(static_cast<int>(u), 0, bins - 1)];
  }
  if (law.r_max() > law.r_min())
    for (Index k = 0; k < n; ++k) {
      const double f = law.cdf(sorted[k]);
      q.radius_ks = std::max({q.radius_ks, f - double(k) / n, double(k + 1) / n - f});
    }
  return q;
}

} // namespace cooker
} // namespace fdem
