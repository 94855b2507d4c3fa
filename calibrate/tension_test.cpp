#include "calibrate/tension_test.hpp"

#include "shared/util/error.hpp"

#include <Eigen/Cholesky>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/QR>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <vector>

namespace fdem::calibration {

const char* to_string(LinearSolver s) {
  switch (s) {
  case LinearSolver::cholesky:
    return "cholesky";
  case LinearSolver::conjugate_gradient:
    return "cg";
  }
  return "?";
}

LinearSolver linear_solver_from_string(const std::string& name) {
  if (name == "cholesky") return LinearSolver::cholesky;
  if (name == "cg") return LinearSolver::conjugate_gradient;
  throw_input("linear solver '", name, "' is unknown; allowed: cholesky, cg");
}

void TensionTestOptions::validate() const {
  if (axis < 0 || axis > 2) throw_input("tension test axis ", axis, ": allowed 0, 1, 2");
  if (!(std::isfinite(strain) && strain > 0.0 && strain <= 1e-2))
    throw_input("tension test strain ", strain, ": allowed (0, 0.01] (a small strain)");
  if (!(std::isfinite(end_slab) && end_slab > 0.0))
    throw_input("tension test end slab ", end_slab, " mean radii: allowed > 0");
  if (!(std::isfinite(central_fraction) && central_fraction > 0.0 && central_fraction <= 1.0))
    throw_input("tension test central fraction ", central_fraction, ": allowed (0, 1]");
  if (!(std::isfinite(lateral_margin) && lateral_margin >= 0.0))
    throw_input("tension test lateral margin ", lateral_margin, " mean radii: allowed >= 0");
  if (!(std::isfinite(cg_tolerance) && cg_tolerance > 0.0 && cg_tolerance < 1e-3))
    throw_input("CG tolerance ", cg_tolerance, ": allowed (0, 1e-3)");
}

using SpMat = Eigen::SparseMatrix<double>;
using RowMat = Eigen::SparseMatrix<double, Eigen::RowMajor>;
using DisplacementMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

namespace {

// Reduced basis for the CG path. K(t) = A + t B is affine in t = r_μ², so the solutions for
// all r_μ lie close to a low-dimensional space: the Galerkin solution in the span of a few
// earlier solutions (orthonormal V), (Vᵀ A V + t Vᵀ B V) c = Vᵀ f, is often already as
// accurate as CG would make it. It is accepted only when its residual |K V c − f|/|f| is
// within the CG tolerance (then it is as good as a CG solution); otherwise it is CG's
// starting point and the CG solution joins the basis.
struct ReducedBasis {
  Eigen::MatrixXd v, av, bv; // V, A_ff V, B_ff V

  Index size() const { return v.cols(); }
  void clear() { v.resize(0, 0), av.resize(0, 0), bv.resize(0, 0); }

  // The Galerkin solution; `residual` gets its relative residual.
  Eigen::VectorXd solve(double t, const Eigen::VectorXd& f, double& residual) const {
    const Eigen::MatrixXd kv = av + t * bv;
    const Eigen::MatrixXd reduced = v.transpose() * kv;
    const Eigen::VectorXd c = reduced.ldlt().solve(v.transpose() * f);
    residual = (kv * c - f).norm() / f.norm();
    return v * c;
  }

  // Appends the part of u orthogonal to V (two Gram–Schmidt passes) unless negligible.
  void add(const Eigen::VectorXd& u, const SpMat& a, const SpMat& b) {
    constexpr Index max_size = 24;
    if (size() >= max_size) return;
    Eigen::VectorXd w = u;
    for (int pass = 0; pass < 2 && size() > 0; ++pass) w -= v * (v.transpose() * w);
    const double norm = w.norm();
    if (!(norm > 1e-10 * u.norm())) return;
    w /= norm;
    const Index k = size();
    v.conservativeResize(w.size(), k + 1);
    av.conservativeResize(w.size(), k + 1);
    bv.conservativeResize(w.size(), k + 1);
    v.col(k) = w;
    av.col(k) = a * w;
    bv.col(k) = b * w;
  }
};

} // namespace

struct TensionTest::Impl {
  TensionTestOptions opt;
  int a = 2, b = 0, c = 1; // axial and lateral axes
  Index np = 0, dropped = 0, slab = 0;
  double length = 0.0, area = 0.0;
  MatX3d position;

  std::vector<Index> free_of_dof;           // dof → free index, −1 if prescribed or dropped
  std::vector<Index> free_dofs;             // free index → dof
  Eigen::VectorXd u_prescribed;             // full length, the prescribed values (0 elsewhere)
  std::vector<Index> top_dofs, bottom_dofs; // axial dofs of the slabs
  std::vector<Index> support_dofs;
  SpMat a_ff, b_ff;                // free-free blocks, same pattern
  SpMat kff;                       // A_ff + t B_ff of the last measure()
  std::vector<Index> react_of_dof; // dof → row of react_a/react_b, −1 if not read
  RowMat react_a, react_b;         // rows of A and B for top, bottom, support dofs
  Eigen::VectorXd a_rhs, b_rhs;    // A_fp u_p, B_fp u_p
  std::vector<Index> fitted;       // spheres in the central fit
  std::vector<Index> beams_of;     // intact beams per sphere

  std::optional<Eigen::SimplicialLDLT<SpMat, Eigen::Lower>> ldlt;
  Eigen::VectorXd affine_guess; // CG's first start

  ReducedBasis basis;        // CG: earlier solutions
  Eigen::VectorXd last_free; // the last solution (CG's start after remove_beam)
  DisplacementMatrix displacement;
};

namespace {

// Union-find with path halving.
Index find_root(std::vector<Index>& parent, Index x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Jacobi-preconditioned CG from x, writing the solution back into x. Returns the iterations.
// (A 6×6 block-Jacobi preconditioner per sphere saved 23 % of the iterations at 10⁴ spheres
// but cost more per iteration through Eigen's preconditioner interface; measured, dropped.)
int solve_cg(const SpMat& k, const Eigen::VectorXd& rhs, Eigen::VectorXd& x, double tolerance,
             double r_mu) {
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper> cg;
  cg.setTolerance(tolerance);
  cg.setMaxIterations(static_cast<Index>(20 * std::sqrt(double(k.rows())) + 2000));
  cg.compute(k);
  x = cg.solveWithGuess(rhs, Eigen::VectorXd(x));
  if (cg.info() != Eigen::Success)
    throw_runtime("tension test: CG did not converge at r_mu = ", r_mu, " (", cg.iterations(),
                  " iterations, relative residual ", cg.error(), ")");
  return static_cast<int>(cg.iterations());
}

// The free-free block of K and K_fp u_p in one pass over the columns. The dof → free map is
// increasing, so the kept entries of each column stay sorted: the compressed storage is
// written directly, no triplet sort.
void split_free(const SpMat& k, const std::vector<Index>& free_of_dof,
                const Eigen::VectorXd& u_prescribed, Index nf, SpMat& kff, Eigen::VectorXd& rhs) {
  rhs = Eigen::VectorXd::Zero(nf);
  Index nnz = 0;
  for (Index col = 0; col < k.outerSize(); ++col)
    if (free_of_dof[col] >= 0)
      for (SpMat::InnerIterator it(k, col); it; ++it) nnz += free_of_dof[it.row()] >= 0;
  kff.resize(nf, nf);
  kff.resizeNonZeros(nnz);
  int* outer = kff.outerIndexPtr();
  int* inner = kff.innerIndexPtr();
  double* values = kff.valuePtr();
  int n = 0;
  outer[0] = 0;
  for (Index col = 0; col < k.outerSize(); ++col) {
    const Index fc = free_of_dof[col];
    const double up = u_prescribed[col];
    for (SpMat::InnerIterator it(k, col); it; ++it) {
      const Index fr = free_of_dof[it.row()];
      if (fr < 0) continue;
      if (fc >= 0) {
        inner[n] = static_cast<int>(fr);
        values[n++] = it.value();
      } else if (up != 0.0) {
        rhs[fr] += it.value() * up;
      }
    }
    if (fc >= 0) outer[fc + 1] = n;
  }
}

} // namespace

TensionTest::TensionTest(const NetworkStiffness& stiffness, const MatX3d& position,
                         const Eigen::VectorXd& radius, const Box3& box,
                         const TensionTestOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& m = *impl_;
  m.position = position;
  m.opt = options;
  m.a = options.axis;
  m.b = (options.axis + 1) % 3;
  m.c = (options.axis + 2) % 3;
  m.np = position.rows();
  const Index np = m.np;
  if (stiffness.num_dofs() != 6 * np || radius.size() != np)
    throw_input("tension test: ", np, " particles, ", radius.size(), " radii and a stiffness of ",
                stiffness.num_dofs(), " dofs (expected 6 per particle)");
  if (np < 2) throw_input("tension test: needs at least 2 particles, got ", np);
  if (box.empty() || (box.size().array() <= 0.0).any())
    throw_input("tension test: the block's box is empty");
  const double r_mean = radius.mean();
  m.length = box.size()[m.a];
  m.area = box.size()[m.b] * box.size()[m.c];

  // Largest cluster, from the pattern of the axial matrix (its off-diagonal blocks are the
  // bonds).
  std::vector<Index> parent(static_cast<std::size_t>(np));
  std::iota(parent.begin(), parent.end(), Index(0));
  const SpMat& A = stiffness.axial;
  m.beams_of.assign(static_cast<std::size_t>(np), 0);
  for (Index col = 0; col < A.outerSize(); col += 6)
    for (SpMat::InnerIterator it(A, col); it; ++it) {
      if (it.row() % 6 != 0) continue; // one entry per pair of spheres
      const Index pi = it.row() / 6, pj = col / 6;
      if (pi == pj) continue;
      ++m.beams_of[pj];
      const Index ri = find_root(parent, pi), rj = find_root(parent, pj);
      if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
    }
  std::vector<Index> cluster_size(static_cast<std::size_t>(np), 0);
  for (Index p = 0; p < np; ++p) ++cluster_size[find_root(parent, p)];
  const Index biggest =
      std::max_element(cluster_size.begin(), cluster_size.end()) - cluster_size.begin();
  std::vector<std::uint8_t> kept(static_cast<std::size_t>(np));
  for (Index p = 0; p < np; ++p) kept[p] = find_root(parent, p) == biggest;
  m.dropped = np - cluster_size[biggest];

  // End slabs and the affine axial displacement they get.
  const double lo = box.lo[m.a], hi = box.hi[m.a], mid = 0.5 * (lo + hi);
  const double slab = options.end_slab * r_mean;
  std::vector<int> slab_of(static_cast<std::size_t>(np), 0); // −1 bottom, +1 top
  for (Index p = 0; p < np; ++p) {
    if (!kept[p]) continue;
    const double x = position(p, m.a);
    if (x <= lo + slab)
      slab_of[p] = -1;
    else if (x >= hi - slab)
      slab_of[p] = 1;
  }
  // Support: p nearest the axis in the bottom slab, q farthest from p along b.
  const double cb = 0.5 * (box.lo[m.b] + box.hi[m.b]), cc = 0.5 * (box.lo[m.c] + box.hi[m.c]);
  Index sp = -1, sq = -1;
  double best = std::numeric_limits<double>::infinity();
  for (Index p = 0; p < np; ++p)
    if (slab_of[p] == -1) {
      const double d2 = std::pow(position(p, m.b) - cb, 2) + std::pow(position(p, m.c) - cc, 2);
      if (d2 < best) best = d2, sp = p;
    }
  if (sp < 0 || std::none_of(slab_of.begin(), slab_of.end(), [](int s) { return s == 1; }))
    throw_input("tension test: no bonded sphere within ", options.end_slab,
                " mean radii of one of the block's end faces");
  best = 0.0;
  for (Index p = 0; p < np; ++p)
    if (slab_of[p] == -1) {
      const double d = std::abs(position(p, m.b) - position(sp, m.b));
      if (d > best) best = d, sq = p;
    }
  if (sq < 0 || best < 1e-6 * r_mean)
    throw_input("tension test: the bottom end slab has no two spheres apart laterally to hold "
                "the rigid rotation about the axis");

  const Index ndof = 6 * np;
  std::vector<std::uint8_t> prescribed(static_cast<std::size_t>(ndof), 0);
  m.u_prescribed = Eigen::VectorXd::Zero(ndof);
  for (Index p = 0; p < np; ++p) {
    if (!kept[p]) {
      for (int k = 0; k < 6; ++k) prescribed[6 * p + k] = 2; // dropped
      continue;
    }
    if (slab_of[p] != 0) {
      prescribed[6 * p + m.a] = 1;
      m.u_prescribed[6 * p + m.a] = options.strain * (position(p, m.a) - mid);
      (slab_of[p] > 0 ? m.top_dofs : m.bottom_dofs).push_back(6 * p + m.a);
      ++m.slab;
    }
  }
  for (const Index d : {6 * sp + m.b, 6 * sp + m.c, 6 * sq + m.c}) {
    prescribed[d] = 1;
    m.support_dofs.push_back(d);
  }
  m.free_of_dof.assign(static_cast<std::size_t>(ndof), -1);
  for (Index d = 0; d < ndof; ++d)
    if (!prescribed[d]) {
      m.free_of_dof[d] = static_cast<Index>(m.free_dofs.size());
      m.free_dofs.push_back(d);
    }
  const Index nf = static_cast<Index>(m.free_dofs.size());

  // Free-free blocks and the prescribed right-hand sides, for A and B alike.
  split_free(stiffness.axial, m.free_of_dof, m.u_prescribed, nf, m.a_ff, m.a_rhs);
  split_free(stiffness.flexural, m.free_of_dof, m.u_prescribed, nf, m.b_ff, m.b_rhs);
  // The rows of the dofs whose reactions are read: the slabs' axial dofs and the support.
  m.react_of_dof.assign(static_cast<std::size_t>(ndof), -1);
  Index nr = 0;
  for (const auto* set : {&m.top_dofs, &m.bottom_dofs, &m.support_dofs})
    for (const Index d : *set) m.react_of_dof[d] = nr++;
  const auto rows = [&](const SpMat& k, RowMat& out) {
    std::vector<Eigen::Triplet<double>> t;
    for (Index col = 0; col < k.outerSize(); ++col)
      for (SpMat::InnerIterator it(k, col); it; ++it)
        if (const Index r = m.react_of_dof[it.row()]; r >= 0) t.emplace_back(r, col, it.value());
    out.resize(nr, ndof);
    out.setFromTriplets(t.begin(), t.end());
  };
  rows(stiffness.axial, m.react_a);
  rows(stiffness.flexural, m.react_b);

  // CG's first guess: the affine uniaxial field (ν = 0.25 about the support sphere, no
  // rotation); the solution differs from it by the packing's non-affine fluctuation only.
  m.affine_guess = Eigen::VectorXd::Zero(nf);
  for (Index p = 0; p < np; ++p)
    for (const int l : {m.a, m.b, m.c}) {
      const Index f = m.free_of_dof[6 * p + l];
      if (f < 0) continue;
      m.affine_guess[f] = l == m.a ? options.strain * (position(p, l) - mid)
                                   : -0.25 * options.strain * (position(p, l) - position(sp, l));
    }

  // Central fit.
  m.fitted = central_particles(position, radius, box, options, kept);
  if (m.fitted.size() < 12)
    throw_input("tension test: only ", m.fitted.size(),
                " spheres in the central part of the block (at least 12 are needed for the "
                "strain fit); use a larger block or a larger central fraction");

  if (options.solver == LinearSolver::cholesky) {
    m.ldlt.emplace();
    m.ldlt->analyzePattern(m.a_ff); // b_ff has the same pattern
  }
  m.displacement = DisplacementMatrix::Zero(np, 6);
}

TensionTest::~TensionTest() = default;
TensionTest::TensionTest(TensionTest&&) noexcept = default;
TensionTest& TensionTest::operator=(TensionTest&&) noexcept = default;

ElasticResponse TensionTest::measure(double E_mu, double r_mu) {
  if (!(std::isfinite(E_mu) && E_mu > 0.0 && std::isfinite(r_mu) && r_mu > 0.0))
    throw_input("tension test: E_mu = ", E_mu, " and r_mu = ", r_mu, " must be > 0");
  Impl& m = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  // (A + t B) u_f = −(A_fp + t B_fp) u_p; the common factor E_μ r_μ² cancels.
  const double t = r_mu * r_mu;
  // K_ff = A_ff + t B_ff, in place (same pattern): no fresh allocation per solve.
  if (m.kff.nonZeros() != m.a_ff.nonZeros()) m.kff = m.a_ff;
  SpMat& kff = m.kff;
  {
    const double *av = m.a_ff.valuePtr(), *bv = m.b_ff.valuePtr();
    double* kv = kff.valuePtr();
    for (Index k = 0; k < kff.nonZeros(); ++k) kv[k] = av[k] + t * bv[k];
  }
  const Eigen::VectorXd rhs = -(m.a_rhs + t * m.b_rhs);
  Eigen::VectorXd uf;
  ElasticResponse out;
  if (m.opt.solver == LinearSolver::cholesky) {
    m.ldlt->factorize(kff);
    if (m.ldlt->info() != Eigen::Success)
      throw_runtime("tension test: the stiffness factorisation failed at r_mu = ", r_mu,
                    " (a singular network?)");
    uf = m.ldlt->solve(rhs);
  } else {
    if (m.basis.size() > 0) {
      double residual = 0.0;
      uf = m.basis.solve(t, rhs, residual);
      out.reduced_basis = residual <= m.opt.cg_tolerance;
    } else {
      uf = m.last_free.size() == rhs.size() ? m.last_free : m.affine_guess;
    }
    if (!out.reduced_basis) {
      out.iterations = solve_cg(kff, rhs, uf, m.opt.cg_tolerance, r_mu);
      m.basis.add(uf, m.a_ff, m.b_ff);
    }
    m.last_free = uf;
    out.basis_size = static_cast<int>(m.basis.size());
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  Eigen::VectorXd u = m.u_prescribed;
  for (Index k = 0; k < static_cast<Index>(m.free_dofs.size()); ++k) u[m.free_dofs[k]] = uf[k];
  for (Index p = 0; p < m.np; ++p) m.displacement.row(p) = u.segment<6>(6 * p).transpose();

  // Reactions: K u at the prescribed dofs.
  const double scale = E_mu * t;
  const Eigen::VectorXd r = scale * (m.react_a * u + t * (m.react_b * u));
  double f_top = 0.0, f_bottom = 0.0, f_support = 0.0;
  for (const Index d : m.top_dofs) f_top += r[m.react_of_dof[d]];
  for (const Index d : m.bottom_dofs) f_bottom += r[m.react_of_dof[d]];
  for (const Index d : m.support_dofs) f_support += std::pow(r[m.react_of_dof[d]], 2);
  const double force = 0.5 * (f_top - f_bottom);
  out.stress = force / m.area;
  out.force_imbalance = std::abs(f_top + f_bottom) / std::abs(force);
  out.support_reaction = std::sqrt(f_support) / std::abs(force);

  // Affine fit of the central displacements.
  const MatX3d translation = m.displacement.leftCols<3>();
  double rms = 0.0;
  const Mat3 grad = fit_displacement_gradient(m.position, translation, m.fitted, &rms);
  out.strain = 0.5 * (grad + grad.transpose());
  out.strain_axial = out.strain(m.a, m.a);
  out.poisson_b = -out.strain(m.b, m.b) / out.strain_axial;
  out.poisson_c = -out.strain(m.c, m.c) / out.strain_axial;
  out.poisson = 0.5 * (out.poisson_b + out.poisson_c);
  out.young = out.stress / out.strain_axial;
  out.fit_residual = rms / (m.opt.strain * m.length);
  return out;
}

const DisplacementMatrix& TensionTest::displacement() const {
  return impl_->displacement;
}
Index TensionTest::num_particles() const {
  return impl_->np;
}
Index TensionTest::num_dropped() const {
  return impl_->dropped;
}
Index TensionTest::num_slab_particles() const {
  return impl_->slab;
}
Index TensionTest::num_fitted() const {
  return static_cast<Index>(impl_->fitted.size());
}
Index TensionTest::num_free_dofs() const {
  return static_cast<Index>(impl_->free_dofs.size());
}
const std::vector<Index>& TensionTest::fitted() const {
  return impl_->fitted;
}
void TensionTest::set_cg_tolerance(double tolerance) {
  TensionTestOptions o = impl_->opt;
  o.cg_tolerance = tolerance;
  o.validate();
  impl_->opt = o;
}

void TensionTest::remove_beam(Index i, Index j, const UnitBeamTangents& tangents) {
  Impl& m = *impl_;
  // The network changes: earlier solutions are only a starting point now (last_free).
  m.basis.clear();
  if (i < 0 || j < 0 || i >= m.np || j >= m.np || i == j)
    throw_input("tension test: cannot remove beam (", i, ", ", j, ")");
  const Index base[2] = {6 * i, 6 * j};
  for (int r = 0; r < 12; ++r)
    for (int c = 0; c < 12; ++c) {
      const Index row = base[r / 6] + r % 6, col = base[c / 6] + c % 6;
      const double ka = tangents.axial(r, c), kb = tangents.flexural(r, c);
      if (const Index rr = m.react_of_dof[row]; rr >= 0) {
        m.react_a.coeffRef(rr, col) -= ka;
        m.react_b.coeffRef(rr, col) -= kb;
      }
      const Index fr = m.free_of_dof[row], fc = m.free_of_dof[col];
      if (fr < 0) continue;
      if (fc >= 0) {
        m.a_ff.coeffRef(fr, fc) -= ka;
        m.b_ff.coeffRef(fr, fc) -= kb;
      } else {
        m.a_rhs[fr] -= ka * m.u_prescribed[col];
        m.b_rhs[fr] -= kb * m.u_prescribed[col];
      }
    }
  // A sphere without beams would leave zero rows: hold its free dofs at zero displacement
  // with a unit diagonal (it is decoupled, so this changes nothing else).
  for (const Index p : {i, j})
    if (--m.beams_of[p] == 0)
      for (int k = 0; k < 6; ++k)
        if (const Index f = m.free_of_dof[6 * p + k]; f >= 0) {
          m.a_ff.coeffRef(f, f) = 1.0;
          m.b_ff.coeffRef(f, f) = 0.0;
          m.a_rhs[f] = m.b_rhs[f] = 0.0;
        }
}

std::vector<std::uint8_t> largest_bonded_cluster(Index num_particles, const MatX2i& pairs) {
  std::vector<Index> parent(static_cast<std::size_t>(num_particles));
  std::iota(parent.begin(), parent.end(), Index(0));
  for (Index b = 0; b < pairs.rows(); ++b) {
    const Index ri = find_root(parent, pairs(b, 0)), rj = find_root(parent, pairs(b, 1));
    if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
  }
  std::vector<Index> size(static_cast<std::size_t>(num_particles), 0);
  for (Index p = 0; p < num_particles; ++p) ++size[find_root(parent, p)];
  const Index biggest = std::max_element(size.begin(), size.end()) - size.begin();
  std::vector<std::uint8_t> kept(static_cast<std::size_t>(num_particles));
  for (Index p = 0; p < num_particles; ++p) kept[p] = find_root(parent, p) == biggest;
  return kept;
}

std::vector<Index> central_particles(const MatX3d& position, const Eigen::VectorXd& radius,
                                     const Box3& box, const TensionTestOptions& options,
                                     const std::vector<std::uint8_t>& kept) {
  const int a = options.axis;
  const double mid = 0.5 * (box.lo[a] + box.hi[a]);
  const double half = 0.5 * options.central_fraction * box.size()[a];
  const double margin = options.lateral_margin * radius.mean();
  std::vector<Index> out;
  for (Index p = 0; p < position.rows(); ++p) {
    if ((!kept.empty() && !kept[p]) || std::abs(position(p, a) - mid) > half) continue;
    bool inside = true;
    for (const int l : {(a + 1) % 3, (a + 2) % 3})
      inside =
          inside && position(p, l) >= box.lo[l] + margin && position(p, l) <= box.hi[l] - margin;
    if (inside) out.push_back(p);
  }
  return out;
}

Mat3 fit_displacement_gradient(const MatX3d& reference, const MatX3d& displacement,
                               const std::vector<Index>& which, double* rms_residual) {
  const Index n = static_cast<Index>(which.size());
  if (n < 4) throw_input("affine displacement fit: ", n, " points, at least 4 needed");
  Vec3 centroid = Vec3::Zero();
  for (const Index p : which) centroid += reference.row(p).transpose();
  centroid /= double(n);
  Eigen::MatrixXd design(n, 4), rhs(n, 3);
  for (Index k = 0; k < n; ++k) {
    design(k, 0) = 1.0;
    design.row(k).tail<3>() = reference.row(which[k]) - centroid.transpose();
    rhs.row(k) = displacement.row(which[k]);
  }
  const Eigen::MatrixXd coef = design.colPivHouseholderQr().solve(rhs); // rows: u₀, ∂u/∂x_j
  if (rms_residual) *rms_residual = std::sqrt((design * coef - rhs).squaredNorm() / double(n));
  return coef.bottomRows<3>().transpose();
}

} // namespace fdem::calibration
