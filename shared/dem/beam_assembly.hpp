#pragma once
// Global tangent stiffness of a beam network, assembled from the kernel's 12×12 beam tangent
// (beam_kernel.hpp), for static solves (calibration, compatibility correction).
//
// DATA LAYOUT. 6 dofs per DE, dof 6p + a: a = 0..2 the displacement, 3..5 the spatial
// rotation increment θ (world frame). The result is (6N × 6N), compressed column storage.

#include "shared/dem/beam_kernel.hpp"

#include <Eigen/SparseCore>

#include <cstdint>
#include <vector>

namespace fdem {

// One beam's tangent in the given configuration: the closed-form frame element where the
// beam is at its relaxed state to round-off (the geometric terms vanish there), else the
// kernel's derivative (beam_tangent).
Matrix12d beam_tangent_at(const BeamStiffness& k, const BeamEnds& ends, const Vec3& x_i,
                          const Quat& q_i, const Vec3& x_j, const Quat& q_j);

// Beams with broken[b] != 0 are skipped (broken may be empty: all intact).
Eigen::SparseMatrix<double> assemble_beam_tangent(const MatX3d& position,
                                                  const std::vector<Quat>& orientation,
                                                  const MatX2i& pairs,
                                                  const std::vector<BeamStiffness>& stiffness,
                                                  const std::vector<BeamEnds>& ends,
                                                  const std::vector<std::uint8_t>& broken = {});

} // namespace fdem
