#pragma once
// Private to the fluid core: the implicit viscosity solve of Weiler, Koschier,
// Brand & Bender 2018, "A physically consistent implicit viscosity solver for
// SPH fluids" (Computer Graphics Forum 37(2)), with this core's Laplacian.
#include "parallel.h"

#include "non_pressure.h"

#include <vector>

namespace flotsam {

struct WorldState;

/// Scratch of the solve, sized with the particles (kept across steps so that
/// a step allocates nothing).
struct ImplicitViscosityScratch {
  std::vector<Vec3> residual, direction, product, preconditioned, solution, rhs;
  std::vector<Mat3> inverseDiagonal;
  std::vector<double> blockSums;
};

/// Outcome of one solve.
struct ImplicitViscosityResult {
  int iterations = 0;
  bool converged = true;
};

/// Solves backward Euler for the viscous term of computeNonPressureAccelerations
/// (Monaghan's Laplacian with the symmetric pair weight, and the Akinci wall
/// friction against boundary samples moving at their own velocity):
///   v_i − dt Σ_j ν L_ij (v_j) = v_i + dt a_i
/// by preconditioned conjugate gradients (3×3 block Jacobi), then writes
/// a_i = (v_i^new − v_i) / dt. The matrix is symmetric positive definite for
/// every dt, so the step is not bounded by 0.1 h²/ν. `s.a` holds the
/// accelerations without viscosity on entry. Iterates until the residual has
/// fallen by `maxError` (a fraction of the first residual) or `maxIterations`.
/// A solve that breaks down in floating point (an absurd dt ν / h²) falls
/// back to the block-Jacobi solution and reports itself not converged.
/// Records the walls' part per fluid–boundary pair when loads are reported.
/// Sums are taken over fixed blocks in index order: the same bits whatever
/// the thread count. `wallKeep`, when not empty, scales each wall pair's
/// friction by its set's factor (freeBodyFrictionKeep, indexed by boundary
/// slot: the limit on a light free body's friction) inside the matrix, so
/// that the solve balances the friction the body will feel.
ImplicitViscosityResult solveViscosityWeiler2018(const NonPressureParams& p, Real dt, Real maxError,
                                                 int maxIterations, WorldState& s,
                                                 ImplicitViscosityScratch& scratch,
                                                 const Parallel& par,
                                                 const std::vector<Real>& wallKeep = {});

}  // namespace flotsam
