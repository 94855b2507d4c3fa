#include "cooker/relaxation.hpp"

#include "cooker/threads.hpp"
#include "cooker/wall_contact.hpp"
#include "shared/util/error.hpp"
#include "shared/util/log.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

namespace fdem::cooker {

namespace {

// Spheres per block of the deterministic reductions; independent of threads.
constexpr Index block_size = 512;

// FIRE 2.0 parameters (Guénolé et al. 2020, Table 1), times in units of
// sqrt(m/k) = 1; dt_max and alpha_start raised from 0.25 and 0.1, which took
// ~30 % fewer sweeps on the four reference parts (bench/cooker); at dt_max =
// 0.6 one run took 3× the sweeps (near the explicit limit 2/ω, ω ≈ sqrt(2 z) for
// z contacts).
struct Fire {
  double dt_start = 0.05, dt_max = 0.45, dt_min = 0.002;
  double f_inc = 1.1, f_dec = 0.5, alpha_start = 0.2, f_alpha = 0.99;
  int n_delay = 5;
};

struct State {
  Index n = 0;
  std::vector<double> xr; // x, y, z, r of each sphere: one load brings a neighbour
  std::vector<double> v, f, x_ref;
  std::vector<Index> id;            // caller's index of each (cell-sorted) sphere
  std::vector<std::uint8_t> frozen; // a fixed sphere (Surroundings), after the moving ones
  std::vector<Index> cell;          // CellGrid cell, for the wall lists
  Vec3 sort_origin;
  double sort_h = 0.0;
  // Cells searched each way (sort_h · sort_reach ≥ the cut-off): 1, with 27
  // cells of the full cut-off, built lists fastest (2 and 3 took 15 and 25 %
  // longer: the rows are shorter but many more).
  Index sort_reach = 1;
  std::array<Index, 3> sort_dims{};
  std::vector<Index> sort_cell, sort_start;
  std::vector<Index> nb_offset;
  std::vector<int> nb;
  std::vector<Index> wall_offset;
  std::vector<Index> wall_triangle;
};

Vec3 pos(const std::vector<double>& xr, Index i) {
  return Vec3(xr[4 * i], xr[4 * i + 1], xr[4 * i + 2]);
}

template <class T>
void permute(std::vector<T>& a, const std::vector<Index>& order, int width) {
  std::vector<T> b(a.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    for (int c = 0; c < width; ++c) b[width * k + c] = a[width * order[k] + c];
  a.swap(b);
}

// Sorts spheres by sorting cell (counting sort, stable) and rebuilds the
// neighbour and wall lists. Blocks of spheres fill their own lists, which are
// then joined in block order: any thread count gives the same lists.
void rebuild(State& s, const CellGrid& grid, const ShellGeometry& geometry, double skin,
             int threads) {
  const Index n = s.n;
  const auto& d = s.sort_dims;
  const Index nc = d[0] * d[1] * d[2];
  const auto sort_coords = [&](const Vec3& p) {
    std::array<Index, 3> c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp<Index>(static_cast<Index>(std::floor((p[k] - s.sort_origin[k]) / s.sort_h)),
                               0, d[k] - 1);
    return c;
  };
  s.sort_cell.resize(n);
  for (Index i = 0; i < n; ++i) {
    const auto c = sort_coords(pos(s.xr, i));
    s.sort_cell[i] = c[0] + d[0] * (c[1] + d[1] * c[2]);
  }
  s.sort_start.assign(nc + 1, 0);
  for (Index i = 0; i < n; ++i) ++s.sort_start[s.sort_cell[i] + 1];
  for (Index c = 0; c < nc; ++c) s.sort_start[c + 1] += s.sort_start[c];
  std::vector<Index> order(n), fill(s.sort_start.begin(), s.sort_start.end() - 1);
  for (Index i = 0; i < n; ++i) order[fill[s.sort_cell[i]]++] = i;
  permute(s.xr, order, 4);
  permute(s.v, order, 3);
  permute(s.id, order, 1);
  permute(s.frozen, order, 1);
  permute(s.sort_cell, order, 1);
  s.cell.resize(n);
  s.x_ref.resize(3 * n);
  for (Index i = 0; i < n; ++i) {
    s.cell[i] = grid.cell_of(pos(s.xr, i));
    for (int k = 0; k < 3; ++k) s.x_ref[3 * i + k] = s.xr[4 * i + k];
  }

  constexpr Index chunk = 256;
  const Index nchunks = (n + chunk - 1) / chunk;
  std::vector<std::vector<int>> nb_part(nchunks);
  std::vector<std::vector<Index>> wall_part(nchunks);
  std::vector<Index> nb_count(n), wall_count(n);
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
  for (Index ch = 0; ch < nchunks; ++ch) {
    auto& nbl = nb_part[ch];
    auto& wl = wall_part[ch];
    for (Index i = ch * chunk; i < std::min(n, (ch + 1) * chunk); ++i) {
      if (s.frozen[i]) { // moves not, so needs no lists of its own
        nb_count[i] = wall_count[i] = 0;
        continue;
      }
      const double xi = s.xr[4 * i], yi = s.xr[4 * i + 1], zi = s.xr[4 * i + 2],
                   ri = s.xr[4 * i + 3];
      const Index c = s.sort_cell[i];
      const Index cx = c % d[0], cy = (c / d[0]) % d[1], cz = c / (d[0] * d[1]);
      const std::size_t before = nbl.size();
      const Index m = s.sort_reach;
      const Index x0 = std::max<Index>(cx - m, 0), x1 = std::min(cx + m, d[0] - 1);
      for (Index z = std::max<Index>(cz - m, 0); z <= std::min(cz + m, d[2] - 1); ++z)
        for (Index y = std::max<Index>(cy - m, 0); y <= std::min(cy + m, d[1] - 1); ++y) {
          // Cells x0..x1 of one row are contiguous in the sorted order.
          const Index row = d[0] * (y + d[1] * z);
          const Index j0 = s.sort_start[row + x0], j1 = s.sort_start[row + x1 + 1];
          for (Index j = j0; j < j1; ++j) {
            const double dx = xi - s.xr[4 * j], dy = yi - s.xr[4 * j + 1],
                         dz = zi - s.xr[4 * j + 2];
            const double cut = ri + s.xr[4 * j + 3] + skin;
            if (dx * dx + dy * dy + dz * dz < cut * cut && j != i)
              nbl.push_back(static_cast<int>(j));
          }
        }
      nb_count[i] = static_cast<Index>(nbl.size() - before);
      const std::size_t wbefore = wl.size();
      const Index gc = s.cell[i];
      if (grid.label[gc] == CellLabel::boundary) {
        const double reach = ri + skin;
        const Vec3 p(xi, yi, zi);
        for (Index k = grid.near_offset[gc]; k < grid.near_offset[gc + 1]; ++k) {
          const Index t = grid.near_triangle[k];
          if (geometry.closest_on_triangle(t, p).distance2 <= reach * reach) wl.push_back(t);
        }
      }
      wall_count[i] = static_cast<Index>(wl.size() - wbefore);
    }
  }
  s.nb_offset.assign(n + 1, 0);
  s.wall_offset.assign(n + 1, 0);
  for (Index i = 0; i < n; ++i) {
    s.nb_offset[i + 1] = s.nb_offset[i] + nb_count[i];
    s.wall_offset[i + 1] = s.wall_offset[i] + wall_count[i];
  }
  s.nb.resize(s.nb_offset[n]);
  s.wall_triangle.resize(s.wall_offset[n]);
#pragma omp parallel for schedule(static, 16) num_threads(threads)
  for (Index ch = 0; ch < nchunks; ++ch) {
    const Index i0 = ch * chunk;
    std::copy(nb_part[ch].begin(), nb_part[ch].end(), s.nb.begin() + s.nb_offset[i0]);
    std::copy(wall_part[ch].begin(), wall_part[ch].end(),
              s.wall_triangle.begin() + s.wall_offset[i0]);
  }
}

// How far from the wall a sphere's centre must stay: its radius, or at an open triangle only
// a clearance.
double wall_radius(const Surroundings& around, const WallContact& c, double r) {
  return around.open(c.triangle) ? Surroundings::open_clearance * r : r;
}

} // namespace

RelaxStats relax_packing(MatX3d& position, const Eigen::VectorXd& radius, const CellGrid& grid,
                         const ShellGeometry& geometry, const RelaxSettings& settings,
                         const Surroundings& around) {
  const Index n_move = position.rows(), n_fixed = around.fixed_radius.size();
  const Index n = n_move + n_fixed;
  const int threads = threads_for(n_move, settings.threads);
  RelaxStats stats;
  if (n_move == 0) {
    stats.converged = true;
    return stats;
  }
  FDEM_ASSERT(radius.size() == n_move && around.fixed_position.rows() == n_fixed);
  FDEM_ASSERT(around.open_triangle.empty() ||
              static_cast<Index>(around.open_triangle.size()) == geometry.num_triangles());
  FDEM_ASSERT(grid.h >= 2.0 * radius.maxCoeff() + settings.skin * (1.0 - 1e-12));
  FDEM_ASSERT(grid.band >= radius.maxCoeff() + settings.skin * (1.0 - 1e-12));
  const double r_max =
      n_fixed > 0 ? std::max(radius.maxCoeff(), around.fixed_radius.maxCoeff()) : radius.maxCoeff();

  State s;
  s.n = n;
  s.xr.resize(4 * n);
  s.frozen.assign(n, 0);
  for (Index i = 0; i < n; ++i) {
    const bool fixed = i >= n_move;
    for (int k = 0; k < 3; ++k)
      s.xr[4 * i + k] = fixed ? around.fixed_position(i - n_move, k) : position(i, k);
    s.xr[4 * i + 3] = fixed ? around.fixed_radius[i - n_move] : radius[i];
    s.frozen[i] = fixed ? 1 : 0;
  }
  s.v.assign(3 * n, 0.0);
  s.f.assign(3 * n, 0.0);
  s.id.resize(n);
  s.sort_origin = grid.origin;
  s.sort_h = (2.0 * r_max + settings.skin) / double(s.sort_reach);
  for (int k = 0; k < 3; ++k)
    s.sort_dims[k] = static_cast<Index>(std::ceil(grid.dims[k] * grid.h / s.sort_h)) + 1;
  std::iota(s.id.begin(), s.id.end(), Index{0});

  const double tol = settings.overlap_tolerance;
  const double half_skin2 = 0.25 * settings.skin * settings.skin;
  const double max_step2 = settings.max_step * settings.max_step;
  const Index nblocks = (n + block_size - 1) / block_size;
  // Per block: F·v, F·F, v·v, max pair overlap, max wall overlap, max move².
  std::vector<std::array<double, 6>> part(nblocks);

  const Fire fire;
  double dt = fire.dt_start, alpha = fire.alpha_start;
  int n_positive = 0;
  bool need_rebuild = true;

  for (int sweep = 0;; ++sweep) {
    if (need_rebuild) {
      const auto t0 = std::chrono::steady_clock::now();
      rebuild(s, grid, geometry, settings.skin, threads);
      log::debug("relaxation: lists rebuilt at sweep ", sweep, ", ",
                 double(s.nb.size()) / double(n), " neighbours and ",
                 double(s.wall_triangle.size()) / double(n), " wall triangles per sphere");
      stats.seconds_lists +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++stats.rebuilds;
      need_rebuild = false;
    }

    // Forces and the sums FIRE needs.
#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (Index b = 0; b < nblocks; ++b) {
      double p = 0, ff = 0, vv = 0, ov = 0, wov = 0;
      const Index i1 = std::min(n, (b + 1) * block_size);
      for (Index i = b * block_size; i < i1; ++i) {
        if (s.frozen[i]) {
          for (int k = 0; k < 3; ++k) s.f[3 * i + k] = 0.0;
          continue;
        }
        const double* __restrict xr = s.xr.data();
        const int* __restrict nb = s.nb.data();
        const double xi = xr[4 * i], yi = xr[4 * i + 1], zi = xr[4 * i + 2], ri = xr[4 * i + 3];
        double fx = 0, fy = 0, fz = 0;
        for (Index k = s.nb_offset[i]; k < s.nb_offset[i + 1]; ++k) {
          const double* q = xr + 4 * nb[k];
          const double dx = xi - q[0], dy = yi - q[1], dz = zi - q[2];
          const double sum = ri + q[3], d2 = dx * dx + dy * dy + dz * dz;
          if (d2 >= sum * sum) continue;
          const double dist = std::sqrt(d2), delta = sum - dist;
          if (dist > 0.0) {
            const double w = delta / dist;
            fx += w * dx;
            fy += w * dy;
            fz += w * dz;
          } else { // coincident centres: apart along x, by index
            fx += s.id[i] < s.id[nb[k]] ? delta : -delta;
          }
          const double r_small = std::min(ri, q[3]);
          if (delta > ov * r_small) ov = delta / r_small; // divides only for a new maximum
        }
        const Vec3 xi3(xi, yi, zi);
        Vec3 fi(fx, fy, fz);
        const Index w0 = s.wall_offset[i], w1 = s.wall_offset[i + 1];
        if (w1 > w0)
          for_each_wall_contact(geometry, xi3, s.wall_triangle.data() + w0, w1 - w0, ri,
                                [&](const WallContact& c) {
                                  const double delta = wall_radius(around, c, ri) - c.depth;
                                  if (delta <= 0.0) return;
                                  fi += delta * c.inward;
                                  wov = std::max(wov, delta / ri);
                                });
        const Vec3 vi(s.v[3 * i], s.v[3 * i + 1], s.v[3 * i + 2]);
        for (int k = 0; k < 3; ++k) s.f[3 * i + k] = fi[k];
        p += fi.dot(vi);
        ff += fi.squaredNorm();
        vv += vi.squaredNorm();
      }
      part[b] = {p, ff, vv, ov, wov, 0.0};
    }
    double power = 0, ff = 0, vv = 0, ov = 0, wov = 0;
    for (const auto& q : part) {
      power += q[0];
      ff += q[1];
      vv += q[2];
      ov = std::max(ov, q[3]);
      wov = std::max(wov, q[4]);
    }
    stats.max_overlap = ov;
    stats.max_wall_overlap = wov;
    stats.sweeps = sweep;
    if (ov <= tol && wov <= tol) {
      stats.converged = true;
      break;
    }
    if (sweep >= settings.max_sweeps) break;
    if (settings.progress && sweep % 50 == 0) settings.progress(sweep, std::max(ov, wov));
    if (sweep % 50 == 0)
      log::debug("relaxation: sweep ", sweep, ", largest overlap ", ov, " (wall ", wov, "), dt ",
                 dt);

    // FIRE: accelerate while the power is positive, stop and restart slower
    // when it turns.
    bool restart = false;
    if (power > 0.0) {
      if (++n_positive > fire.n_delay) {
        dt = std::min(dt * fire.f_inc, fire.dt_max);
        alpha *= fire.f_alpha;
      }
    } else {
      n_positive = 0;
      dt = std::max(dt * fire.f_dec, fire.dt_min);
      alpha = fire.alpha_start;
      restart = true;
    }
    const double keep = restart ? 0.0 : 1.0 - alpha;
    const double steer = restart || ff == 0.0 ? 0.0 : alpha * std::sqrt(vv / ff);
    const double back = restart ? -0.5 * dt : 0.0;

#pragma omp parallel for schedule(static, 1) num_threads(threads)
    for (Index b = 0; b < nblocks; ++b) {
      double moved2 = 0.0;
      const Index i1 = std::min(n, (b + 1) * block_size);
      for (Index i = b * block_size; i < i1; ++i) {
        if (s.frozen[i]) continue;
        double step[3], v[3];
        for (int k = 0; k < 3; ++k) {
          const double vk = s.v[3 * i + k], fk = s.f[3 * i + k];
          // Restart: half a step back along the old velocity, then from rest.
          s.xr[4 * i + k] += back * vk;
          v[k] = keep * vk + steer * fk + dt * fk;
          step[k] = dt * v[k];
        }
        const double step2 = step[0] * step[0] + step[1] * step[1] + step[2] * step[2];
        const double scale = step2 > max_step2 ? std::sqrt(max_step2 / step2) : 1.0;
        double m2 = 0.0;
        for (int k = 0; k < 3; ++k) {
          s.v[3 * i + k] = scale * v[k];
          s.xr[4 * i + k] += scale * step[k];
          const double dk = s.xr[4 * i + k] - s.x_ref[3 * i + k];
          m2 += dk * dk;
        }
        moved2 = std::max(moved2, m2);
      }
      part[b][5] = moved2;
    }
    double moved2 = 0.0;
    for (const auto& q : part) moved2 = std::max(moved2, q[5]);
    if (moved2 > half_skin2) need_rebuild = true;
  }

  for (Index i = 0; i < n; ++i)
    if (!s.frozen[i])
      for (int k = 0; k < 3; ++k) position(s.id[i], k) = s.xr[4 * i + k];
  return stats;
}

OverlapStats measure_overlaps(const MatX3d& position, const Eigen::VectorXd& radius,
                              const CellGrid& grid, const ShellGeometry& geometry,
                              std::vector<double>* per_sphere, const Surroundings& around) {
  OverlapStats out;
  const Index n_move = position.rows(), nc = grid.num_cells();
  const Index n = n_move + around.fixed_radius.size();
  const auto at = [&](Index i) -> Vec3 {
    return i < n_move ? Vec3(position.row(i).transpose())
                      : Vec3(around.fixed_position.row(i - n_move).transpose());
  };
  const auto rad = [&](Index i) {
    return i < n_move ? radius[i] : around.fixed_radius[i - n_move];
  };
  if (per_sphere) per_sphere->assign(static_cast<std::size_t>(n_move), 0.0);
  const auto note = [&](Index i, double rel) {
    if (per_sphere && i < n_move) {
      double& v = (*per_sphere)[static_cast<std::size_t>(i)];
      v = std::max(v, rel);
    }
  };
  std::vector<Index> cell(n), start(nc + 1, 0), order(n);
  for (Index i = 0; i < n; ++i) cell[i] = grid.cell_of(at(i));
  for (Index i = 0; i < n; ++i) ++start[cell[i] + 1];
  for (Index c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<Index> fill(start.begin(), start.end() - 1);
  for (Index i = 0; i < n; ++i) order[fill[cell[i]]++] = i;
  double sum = 0.0;
  std::vector<Index> tris;
  for (Index i = 0; i < n; ++i) {
    const Vec3 xi = at(i);
    const double ri = rad(i);
    const auto c = grid.coords(xi);
    for (Index z = std::max<Index>(c[2] - 1, 0); z <= std::min(c[2] + 1, grid.dims[2] - 1); ++z)
      for (Index y = std::max<Index>(c[1] - 1, 0); y <= std::min(c[1] + 1, grid.dims[1] - 1); ++y)
        for (Index x = std::max<Index>(c[0] - 1, 0); x <= std::min(c[0] + 1, grid.dims[0] - 1);
             ++x) {
          const Index cc = grid.index(x, y, z);
          for (Index k = start[cc]; k < start[cc + 1]; ++k) {
            const Index j = order[k];
            if (j <= i || (i >= n_move && j >= n_move)) continue;
            const double delta = ri + rad(j) - (xi - at(j)).norm();
            if (delta <= 0.0) continue;
            const double rel = delta / std::min(ri, rad(j));
            out.max_pair = std::max(out.max_pair, rel);
            note(i, rel);
            note(j, rel);
            sum += rel;
            ++out.overlapping_pairs;
          }
        }
    const Index ci = grid.cell_of(xi);
    if (i < n_move && grid.label[ci] == CellLabel::boundary) {
      const Index k0 = grid.near_offset[ci], k1 = grid.near_offset[ci + 1];
      for_each_wall_contact(geometry, xi, grid.near_triangle.data() + k0, k1 - k0, ri,
                            [&](const WallContact& w) {
                              const double rel = (wall_radius(around, w, ri) - w.depth) / ri;
                              if (rel <= 0.0) return;
                              out.max_wall = std::max(out.max_wall, rel);
                              note(i, rel);
                            });
    }
  }
  if (out.overlapping_pairs > 0) out.mean_pair = sum / out.overlapping_pairs;
  return out;
}

} // namespace fdem::cooker
