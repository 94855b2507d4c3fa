// The compatibility correction (sec. 5.3, eq. 45–46): the beam forces on the free movable
// DEs stay those of the transferred state while the coupled DEs go to their targets (with
// their rotations held, so that the targets built with them stay exact), and a movable
// sphere tied to nothing neither stops the correction nor moves.
#include "shared/dem/beam_assembly.hpp"
#include "solver/dem/beam_set.hpp"
#include "solver/remesh/compatibility_correction.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <set>

using namespace fdem;

namespace {

// A cubic lattice of spheres of radius r touching their six neighbours, bonded to them
// (nx × ny × nz, x fastest), and `loose` more spheres without any beam beyond its end.
struct Lattice {
  MatX3d x;
  Eigen::VectorXd radius;
  BeamSet beams;
  std::vector<Quat> identity;
};

Lattice lattice(int nx, int ny, int nz, double r, int loose = 0) {
  Lattice l;
  const int n = nx * ny * nz + loose;
  l.x.resize(n, 3);
  l.radius = Eigen::VectorXd::Constant(n, r);
  l.identity.assign(static_cast<std::size_t>(n), Quat::Identity());
  const auto id = [&](int i, int j, int k) { return i + nx * (j + ny * k); };
  std::vector<std::array<Index, 2>> pairs;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        l.x.row(id(i, j, k)) << 2 * r * i, 2 * r * j, 2 * r * k;
        if (i + 1 < nx) pairs.push_back({id(i, j, k), id(i + 1, j, k)});
        if (j + 1 < ny) pairs.push_back({id(i, j, k), id(i, j + 1, k)});
        if (k + 1 < nz) pairs.push_back({id(i, j, k), id(i, j, k + 1)});
      }
  for (int q = 0; q < loose; ++q) l.x.row(nx * ny * nz + q) << 2 * r * (nx + 2 + 3 * q), 0, 0;
  MatX2i p(static_cast<Index>(pairs.size()), 2);
  for (std::size_t b = 0; b < pairs.size(); ++b)
    p.row(static_cast<Index>(b)) << pairs[b][0], pairs[b][1];
  l.beams = make_beams(l.x, l.identity, l.radius, p, BeamMaterial{2e12, 0.3, 0.5});
  return l;
}

// Transferred state: a uniform strain with some noise in the rotations; the spheres with
// x < 5 r are kept (not movable), those with x = 10 r coupled with targets a little off it.
struct Transferred {
  CompatibilityInput in;
  MatX3d u, theta, v, w;
  Eigen::VectorXd ut; // (6N) the transferred state
};

Transferred setup(const Lattice& l, double r) {
  Transferred s;
  const Index n = l.x.rows();
  std::mt19937 rng(7), rng_targets(11);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  Mat3 e;
  e << 1e-3, 4e-4, -2e-4, 4e-4, -5e-4, 3e-4, -2e-4, 3e-4, 8e-4;
  s.ut.resize(6 * n);
  s.u.resize(n, 3);
  s.theta.resize(n, 3);
  s.v = MatX3d::Zero(n, 3);
  s.w = MatX3d::Zero(n, 3);
  for (Index p = 0; p < n; ++p) {
    s.ut.segment<3>(6 * p) = e * l.x.row(p).transpose();
    for (int a = 3; a < 6; ++a) s.ut[6 * p + a] = 1e-4 * jitter(rng);
    s.u.row(p) = s.ut.segment<3>(6 * p).transpose();
    s.theta.row(p) = s.ut.segment<3>(6 * p + 3).transpose();
  }
  s.in.reference = &l.x;
  s.in.orientation0 = &l.identity;
  s.in.beams = &l.beams;
  s.in.movable.assign(static_cast<std::size_t>(n), 0);
  std::vector<Vec3> targets;
  for (Index p = 0; p < n; ++p) {
    if (l.x(p, 0) < 5 * r) continue;
    s.in.movable[static_cast<std::size_t>(p)] = 1;
    if (std::abs(l.x(p, 0) - 10 * r) < 1e-9 * r) {
      s.in.coupled.push_back(p);
      targets.push_back(s.ut.segment<3>(6 * p) + Vec3(1e-6 * jitter(rng_targets),
                                                      1e-6 * jitter(rng_targets),
                                                      1e-6 * jitter(rng_targets)));
    }
  }
  s.in.target_displacement.resize(static_cast<Index>(targets.size()), 3);
  s.in.target_velocity = MatX3d::Zero(static_cast<Index>(targets.size()), 3);
  for (std::size_t k = 0; k < targets.size(); ++k)
    s.in.target_displacement.row(static_cast<Index>(k)) = targets[k].transpose();
  s.in.hold_coupled_rotations = true;
  return s;
}

Eigen::VectorXd stacked(const MatX3d& u, const MatX3d& theta) {
  Eigen::VectorXd x(6 * u.rows());
  for (Index p = 0; p < u.rows(); ++p) {
    x.segment<3>(6 * p) = u.row(p).transpose();
    x.segment<3>(6 * p + 3) = theta.row(p).transpose();
  }
  return x;
}

// Noise of up to `amplitude` metres on the translations of the movable DEs: a non-affine
// transferred state, so the free DEs carry net forces.
void shake_movable(Transferred& s, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  for (Index p = 0; p < s.u.rows(); ++p)
    if (s.in.movable[static_cast<std::size_t>(p)])
      for (int a = 0; a < 3; ++a) s.u(p, a) += amplitude * jitter(rng);
}

} // namespace

TEST(CompatibilityCorrection, CoupledDesReachTheirTargetsAndTheOthersKeepTheirForces) {
  const double r = 1e-3;
  const Lattice l = lattice(6, 4, 4, r);
  Transferred s = setup(l, r);
  const MatX3d theta0 = s.theta;
  const CompatibilityResult res = correct_compatibility(s.in, s.u, s.theta, s.v, s.w);
  ASSERT_TRUE(res.solved);
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(l.x, l.identity, l.beams.pairs, l.beams.stiffness, l.beams.ends);
  const Eigen::VectorXd ft = k * s.ut, fa = k * stacked(s.u, s.theta);
  // Scale: the forces the targets' offsets alone would put on the free movable DEs.
  Eigen::VectorXd offset = Eigen::VectorXd::Zero(6 * l.x.rows());
  for (std::size_t c = 0; c < s.in.coupled.size(); ++c)
    offset.segment<3>(6 * s.in.coupled[c]) =
        s.in.target_displacement.row(static_cast<Index>(c)).transpose() -
        s.ut.segment<3>(6 * s.in.coupled[c]);
  const Eigen::VectorXd fo = k * offset;
  double worst = 0, scale = 0;
  for (Index p = 0; p < l.x.rows(); ++p) {
    if (!s.in.movable[static_cast<std::size_t>(p)] || l.x(p, 0) > 9 * r) continue;
    for (int a = 0; a < 6; ++a) {
      worst = std::max(worst, std::abs(fa[6 * p + a] - ft[6 * p + a]));
      scale = std::max(scale, std::abs(fo[6 * p + a]));
    }
  }
  std::printf("force change on the free movable DEs: %.3g N (the offsets alone: %.3g N)\n", worst,
              scale);
  EXPECT_LT(worst, 1e-6 * scale);
  for (std::size_t c = 0; c < s.in.coupled.size(); ++c) {
    const Index p = s.in.coupled[c];
    EXPECT_EQ(s.u.row(p), s.in.target_displacement.row(static_cast<Index>(c)));
    EXPECT_EQ(s.theta.row(p), theta0.row(p)); // held: the targets' lever arms stay exact
  }
}

TEST(CompatibilityCorrection, SphereWithoutBeamsNeitherStopsTheCorrectionNorMoves) {
  const double r = 1e-3;
  const Lattice plain = lattice(6, 4, 4, r), with_loose = lattice(6, 4, 4, r, 2);
  Transferred a = setup(plain, r), b = setup(with_loose, r);
  ASSERT_EQ(a.in.coupled, b.in.coupled);
  ASSERT_TRUE(correct_compatibility(a.in, a.u, a.theta, a.v, a.w).solved);
  const MatX3d loose_before = b.u.bottomRows(2);
  ASSERT_TRUE(correct_compatibility(b.in, b.u, b.theta, b.v, b.w).solved);
  const Index n = plain.x.rows();
  EXPECT_LT((b.u.topRows(n) - a.u).cwiseAbs().maxCoeff(), 1e-9 * a.u.cwiseAbs().maxCoeff());
  EXPECT_LT((b.theta.topRows(n) - a.theta).cwiseAbs().maxCoeff(),
            1e-9 * a.theta.cwiseAbs().maxCoeff());
  EXPECT_EQ(b.u.bottomRows(2), loose_before);
}

// The correction is scale-free: the same lattice ten times smaller, with the same
// prescribed changes (in metres), moves the DEs by the same translations and rotates them
// ten times more. Its runaway guard compares rotations over the beam length, not in
// metres: comparing radians with the µm of the prescribed changes refused 5 % of the
// Kalthoff events, whose rotation corrections are ~1e-3 rad.
TEST(CompatibilityCorrection, ScaleFreeAndRotationsAreNoRunaway) {
  const double r = 1e-3;
  const Lattice big = lattice(6, 4, 4, r), small = lattice(6, 4, 4, r / 10);
  Transferred a = setup(big, r), b = setup(small, r / 10);
  // The same prescribed changes on both (setup draws them from the same stream).
  for (std::size_t c = 0; c < a.in.coupled.size(); ++c) {
    const Index p = a.in.coupled[c];
    const Vec3 change = a.in.target_displacement.row(static_cast<Index>(c)) - a.u.row(p);
    b.in.target_displacement.row(static_cast<Index>(c)) = b.u.row(p) + change.transpose();
  }
  const MatX3d ua = a.u, ta = a.theta, ub = b.u, tb = b.theta;
  const CompatibilityResult ra = correct_compatibility(a.in, a.u, a.theta, a.v, a.w);
  const CompatibilityResult rb = correct_compatibility(b.in, b.u, b.theta, b.v, b.w);
  ASSERT_TRUE(ra.solved) << ra.failure;
  ASSERT_TRUE(rb.solved) << rb.failure;
  const MatX3d du_a = a.u - ua, du_b = b.u - ub, dt_a = a.theta - ta, dt_b = b.theta - tb;
  std::printf("largest rotation change: %.3g rad at r = 1 mm, %.3g rad at r = 0.1 mm\n",
              dt_a.cwiseAbs().maxCoeff(), dt_b.cwiseAbs().maxCoeff());
  EXPECT_GT(dt_b.cwiseAbs().maxCoeff(), 1e3 * ra.max_coupled_change); // the old guard's trap
  EXPECT_LT((du_a - du_b).cwiseAbs().maxCoeff(), 1e-6 * du_a.cwiseAbs().maxCoeff());
  EXPECT_LT((10.0 * dt_a - dt_b).cwiseAbs().maxCoeff(), 1e-6 * dt_b.cwiseAbs().maxCoeff());
}

// A coupled DE asked to move farther than its target reach is solved for like the free
// ones: it stays near the transferred state, the others still reach their targets.
TEST(CompatibilityCorrection, TargetBeyondItsReachIsLeftFree) {
  const double r = 1e-3;
  const Lattice l = lattice(6, 4, 4, r);
  Transferred s = setup(l, r);
  const Index far = s.in.coupled[3];
  s.in.target_displacement.row(3) += Vec3(0.6 * r, 0, 0).transpose();
  const MatX3d u0 = s.u;
  {
    Transferred all = s; // without a reach every target is prescribed, however far
    ASSERT_TRUE(correct_compatibility(all.in, all.u, all.theta, all.v, all.w).solved);
    EXPECT_EQ(all.u.row(far), all.in.target_displacement.row(3));
  }
  s.in.target_reach.assign(s.in.coupled.size(), 0.5 * r);
  const CompatibilityResult res = correct_compatibility(s.in, s.u, s.theta, s.v, s.w);
  ASSERT_TRUE(res.solved);
  EXPECT_EQ(res.left_free, 1);
  EXPECT_LT((s.u.row(far) - u0.row(far)).norm(), 1e-2 * r);
  EXPECT_LT(res.max_coupled_change, 1e-2 * r);
  for (std::size_t c = 0; c < s.in.coupled.size(); ++c) {
    if (s.in.coupled[c] == far) continue;
    EXPECT_EQ(s.u.row(s.in.coupled[c]), s.in.target_displacement.row(static_cast<Index>(c)));
  }
}

// relax: the free movable DEs end in the network's equilibrium (no net beam force on them)
// instead of keeping the transferred state's forces; the coupled ones still reach their
// targets.
TEST(CompatibilityCorrection, RelaxBringsTheFreeDesToEquilibrium) {
  const double r = 1e-3;
  const Lattice l = lattice(6, 4, 4, r);
  Transferred s = setup(l, r);
  shake_movable(s, 2e-7, 3);
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(l.x, l.identity, l.beams.pairs, l.beams.stiffness, l.beams.ends);
  const Eigen::VectorXd f_before = k * stacked(s.u, s.theta);
  s.in.relax = true;
  ASSERT_TRUE(correct_compatibility(s.in, s.u, s.theta, s.v, s.w).solved);
  const Eigen::VectorXd f_after = k * stacked(s.u, s.theta);
  std::set<Index> coupled(s.in.coupled.begin(), s.in.coupled.end());
  double worst = 0, before = 0;
  for (Index p = 0; p < l.x.rows(); ++p) {
    if (!s.in.movable[static_cast<std::size_t>(p)] || coupled.count(p)) continue;
    for (int a = 0; a < 6; ++a) {
      worst = std::max(worst, std::abs(f_after[6 * p + a]));
      before = std::max(before, std::abs(f_before[6 * p + a]));
    }
  }
  std::printf("largest net force on a free DE: %.3g N before, %.3g N relaxed\n", before, worst);
  EXPECT_LT(worst, 1e-6 * before);
  for (std::size_t c = 0; c < s.in.coupled.size(); ++c)
    EXPECT_EQ(s.u.row(s.in.coupled[c]), s.in.target_displacement.row(static_cast<Index>(c)));
}

// pin_arm: each coupled DE is pinned at its point X° = x + d. Its rotation is solved for
// and its translation follows it, so X° stays on the target (u + θ × d unchanged), and
// relaxed, the moment of its beams about X° is balanced as the forces on the free DEs
// are. Held at the transferred rotations instead, the coupled DEs keep that moment.
TEST(CompatibilityCorrection, PinnedCoupledDesBalanceTheMomentAboutTheirPoints) {
  const double r = 1e-3;
  const Lattice l = lattice(6, 4, 4, r);
  const Eigen::SparseMatrix<double> k =
      assemble_beam_tangent(l.x, l.identity, l.beams.pairs, l.beams.stiffness, l.beams.ends);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  Transferred base = setup(l, r);
  shake_movable(base, 2e-7, 5);
  base.in.relax = true;
  MatX3d arms(static_cast<Index>(base.in.coupled.size()), 3);
  for (Index c = 0; c < arms.rows(); ++c)
    arms.row(c) << -0.5 * r, 0.3 * r * jitter(rng), 0.3 * r * jitter(rng);
  // |moment about X°| of each coupled DE (linear forces −K U), and the largest.
  const auto moments = [&](const Transferred& s) {
    const Eigen::VectorXd f = -(k * stacked(s.u, s.theta));
    double worst = 0;
    for (Index c = 0; c < arms.rows(); ++c) {
      const Index p = s.in.coupled[static_cast<std::size_t>(c)];
      const Vec3 force = f.segment<3>(6 * p), torque = f.segment<3>(6 * p + 3);
      worst = std::max(worst, (torque - Vec3(arms.row(c).transpose()).cross(force)).norm());
    }
    return worst;
  };
  Transferred held = base, pinned = base;
  ASSERT_TRUE(correct_compatibility(held.in, held.u, held.theta, held.v, held.w).solved);
  pinned.in.hold_coupled_rotations = false;
  pinned.in.pin_arm = arms;
  const CompatibilityResult res =
      correct_compatibility(pinned.in, pinned.u, pinned.theta, pinned.v, pinned.w);
  ASSERT_TRUE(res.solved) << res.failure;
  const double m_held = moments(held), m_pinned = moments(pinned);
  std::printf("largest moment of the beams about a coupled DE's point: %.3g N m held, %.3g N m "
              "pinned\n",
              m_held, m_pinned);
  EXPECT_GT(m_held, 1e-6);
  EXPECT_LT(m_pinned, 1e-6 * m_held);
  for (Index c = 0; c < arms.rows(); ++c) {
    const Index p = pinned.in.coupled[static_cast<std::size_t>(c)];
    const Vec3 d = arms.row(c).transpose();
    const Vec3 point_before = pinned.in.target_displacement.row(c).transpose() +
                              Vec3(base.theta.row(p).transpose()).cross(d);
    const Vec3 point_after =
        pinned.u.row(p).transpose() + Vec3(pinned.theta.row(p).transpose()).cross(d);
    EXPECT_LT((point_after - point_before).norm(), 1e-12 * r) << p;
  }
  // The free DEs are still balanced.
  const Eigen::VectorXd f = k * stacked(pinned.u, pinned.theta);
  std::set<Index> coupled(pinned.in.coupled.begin(), pinned.in.coupled.end());
  double worst = 0, scale = 0;
  for (Index p = 0; p < l.x.rows(); ++p) {
    scale = std::max(scale, f.segment<3>(6 * p).norm());
    if (!pinned.in.movable[static_cast<std::size_t>(p)] || coupled.count(p)) continue;
    worst = std::max(worst, f.segment<6>(6 * p).norm());
  }
  EXPECT_LT(worst, 1e-6 * scale);
}

// Two pinned DEs bonded only to each other turn together about the line through their
// points at no cost: the solve has nothing to hold that mode, runs away and says so; not
// pinned (their rotations kept), the same pair is corrected.
TEST(CompatibilityCorrection, PinnedPairBondedOnlyToEachOtherIsAMechanism) {
  const double r = 1e-3;
  const Lattice l = lattice(2, 1, 1, r);
  Transferred s;
  s.u = MatX3d::Zero(2, 3);
  s.theta = MatX3d::Zero(2, 3);
  s.theta.row(0) << 2e-4, -1e-4, 3e-4;
  s.v = MatX3d::Zero(2, 3);
  s.w = MatX3d::Zero(2, 3);
  s.in.reference = &l.x;
  s.in.orientation0 = &l.identity;
  s.in.beams = &l.beams;
  s.in.movable = {1, 1};
  s.in.coupled = {0, 1};
  s.in.target_displacement = MatX3d::Zero(2, 3);
  s.in.target_velocity = MatX3d::Zero(2, 3);
  s.in.relax = true;
  s.in.pin_arm.resize(2, 3);
  s.in.pin_arm << 0, -0.5 * r, 0, 0, -0.5 * r, 0;
  Transferred pinned = s;
  const CompatibilityResult bad =
      correct_compatibility(pinned.in, pinned.u, pinned.theta, pinned.v, pinned.w);
  EXPECT_FALSE(bad.solved);
  EXPECT_NE(bad.failure.find("ran away"), std::string::npos) << bad.failure;
  EXPECT_EQ(pinned.theta, s.theta); // refused: nothing changed
  s.in.pinned = {0, 0};
  ASSERT_TRUE(correct_compatibility(s.in, s.u, s.theta, s.v, s.w).solved);
  EXPECT_EQ(s.theta.row(0), Vec3(2e-4, -1e-4, 3e-4).transpose());
}

// The runaway guard measures the relaxation by what the DEs' own unbalanced forces ask
// (|f| / k), not only by the prescribed changes: with every coupled DE already on its
// target the relaxation of a noisy state is a correction like any other (it was refused:
// 19 µm against prescribed changes of zero on the Kalthoff case packed per region).
TEST(CompatibilityCorrection, RelaxWithTheTargetsAlreadyMetIsNoRunaway) {
  const double r = 1e-3;
  const Lattice l = lattice(6, 4, 4, r);
  Transferred s = setup(l, r);
  shake_movable(s, 2e-6, 9);
  for (std::size_t c = 0; c < s.in.coupled.size(); ++c)
    s.in.target_displacement.row(static_cast<Index>(c)) = s.u.row(s.in.coupled[c]);
  s.in.relax = true;
  const MatX3d before = s.u;
  const CompatibilityResult res = correct_compatibility(s.in, s.u, s.theta, s.v, s.w);
  ASSERT_TRUE(res.solved) << res.failure;
  EXPECT_EQ(res.max_coupled_change, 0.0);
  EXPECT_GT(res.max_change, 1e-7); // the free DEs did move to their equilibrium
  EXPECT_LT(res.max_change, 1e-5);
  EXPECT_GT((s.u - before).cwiseAbs().maxCoeff(), 1e-7);
}
