/// @file normal_flow.h
/// @brief Motion by mean curvature and in the normal direction (thesis sec.
/// 4.3): the points stay put and their values evolve, with derivatives from
/// the MLS solves: at each point the Dolbow blend (eq. 2.11) of the fitted
/// gradients and Hessians of its neighbours.
///
/// Mean curvature flow (eq. 4.1, written for a field that need not be a
/// distance): phi_t = kappa |grad phi|, kappa = div(grad phi / |grad phi|),
/// the sum of the principal curvatures (2/r on a sphere). With phi negative
/// inside, kappa > 0 on a convex surface raises phi, so the surface moves
/// inwards at speed kappa: a sphere follows r' = -(D - 1)/r, that is
/// r^2 = r0^2 - 4t in 3D and r0^2 - 2t in 2D. At a point,
///   kappa |g| = (|g|^2 tr H - g^T H g) / |g|^2,
/// a degenerate (tangential) diffusion, stepped by forward Euler with
///   dt <= kCurvatureCfl * r_min^2,    r_min the smallest kernel radius.
/// Why these choices (measured, tests and docs/method.md sec. 3.4):
///  - the derivative operator is linear in the values and forward Euler is
///    stable while dt |lambda| <= 2 for its eigenvalues lambda. The fitted
///    Laplacian v -> tr H(v) has Rayleigh quotients down to -19 / R^2 on
///    jittered lattices (jitter 0.5) and -35 / R^2 (2D, jitter 1);
///  - on irregular clouds it also has weakly growing (anti-diffusive)
///    modes that no time step removes: with each point's own fit the flow
///    blows up on a jitter-1 lattice at every dt tried; the Dolbow blend
///    damps them, and redistancing every remarch_interval steps resets
///    them. With both, a circle on a jitter-1 lattice (R = 2h) runs stably at
///    dt = 0.1 R^2 and blows up at 0.2 R^2. kCurvatureCfl = 0.1 keeps that
///    factor of 2; remarch_interval = 0 (never) is allowed but not safe.
///
/// Motion in the normal direction (eq. 4.2): phi_t + c |grad phi| = 0, c the
/// speed (c > 0 moves the surface outwards). Each step redistances the field
/// by marching from the projected zero set (marching.h) and then subtracts
/// c dt from every value. Why this is the solution and not an approximation
/// of it: for a signed distance d the viscosity solution is the Hopf-Lax
/// formula phi(x, dt) = min over |y - x| <= c dt of d(y) (c > 0; max for
/// c < 0), and since d is 1-Lipschitz its zero set {phi <= 0} is exactly
/// {d <= c dt}, the zero set of d - c dt, whatever the topology: two fronts
/// that meet merge, a neck that erodes splits. The values differ from the
/// Hopf-Lax ones only far from the zero set, which the next redistancing
/// replaces. The time step is bounded, dt <= kNormalCfl * r_min / |c|
/// (the front moves at most R per step), so that the new zero set stays
/// within the points whose marched distances were looked up exactly (4 R,
/// marching.h). Each step re-projects the surface and so re-applies the
/// fits' error, which is largest at a crease (where two fronts meet): fewer,
/// longer steps leave a smoother neck (measured on the merging spheres
/// below at t = 0.1: RMS out-of-plane normal angle in the neck 0.040 rad
/// with c dt <= R / 2, 0.030 with c dt <= R, against 0.023 for the exact
/// union sampled directly at the same spacing).
///
/// What it replaced (measured, tests/evolution/test_topology.cpp): stepping
/// the values by SSP-RK3 with the MLS gradient, redistancing every 10 steps.
/// A centred (fitted) gradient averages the two slopes of a kink, so where
/// two fronts meet |grad phi| was well below 1 and the ridge between them
/// sank too slowly; two spheres r = 0.3, centres 0.7 apart, h = 0.02, speed
/// 1, left 28 closed surfaces at t = 0.075 and 70 at t = 0.1 where one is
/// right (islands and bubbles on the old ridge, and specks where the
/// jittered one-sided fits at the band's outer edge drifted), and a neck
/// whose normals scattered by 0.33 rad RMS out of their plane. Now: one
/// surface, 0.030 rad.
///
/// The points do not move, so the surface can travel at most about
/// band - R from where it was sampled before it leaves its points.
///
/// Mean curvature flow keeps phi close to a distance only for a while;
/// every remarch_interval steps the field is redistanced by marching.
#pragma once

#include "pbls/evolution/marching.h"

namespace pbls {

constexpr double kCurvatureCfl = 0.1;
constexpr double kNormalCfl = 1.0;

struct NormalFlowParams {
  double dt = 0.0;           ///< time step; 0: the largest stable step (see above)
  int remarch_interval = 10; ///< mean curvature flow: steps between redistancing; 0: never (see above)
  ProjectionParams projection;
};

struct NormalFlowReport {
  size_t steps = 0;
  double dt = 0.0;
  size_t remarches = 0;
  size_t unconnected_total = 0;  ///< over all remarches (MarchReport)
  size_t isolated_max = 0;
};

/// Smallest kernel radius of the level set's points.
template <int D>
float min_point_radius(const LevelSet<D>& ls);

/// kCurvatureCfl * r_min^2.
template <int D>
double stable_curvature_step(const LevelSet<D>& ls);

/// One forward Euler step of mean curvature flow (values updated, refitted).
template <int D>
void curvature_step(LevelSet<D>& ls, double dt);

/// One step of motion with normal speed c: redistance, then subtract c dt.
template <int D>
RedistanceReport normal_step(LevelSet<D>& ls, double speed, double dt);

/// Runs mean curvature flow for `duration` (>= 0) in equal steps no longer
/// than params.dt (or the stable step). pbls::Error for a negative or
/// non-finite duration or step, or a step above the stable bound.
template <int D>
NormalFlowReport mean_curvature_flow(LevelSet<D>& ls, double duration, const NormalFlowParams& params = {});

/// Runs motion with normal speed `speed` for `duration`.
template <int D>
NormalFlowReport normal_motion(LevelSet<D>& ls, double speed, double duration, const NormalFlowParams& params = {});

extern template float min_point_radius(const LevelSet<2>&);
extern template float min_point_radius(const LevelSet<3>&);
extern template double stable_curvature_step(const LevelSet<2>&);
extern template double stable_curvature_step(const LevelSet<3>&);
extern template void curvature_step(LevelSet<2>&, double);
extern template void curvature_step(LevelSet<3>&, double);
extern template RedistanceReport normal_step(LevelSet<2>&, double, double);
extern template RedistanceReport normal_step(LevelSet<3>&, double, double);
extern template NormalFlowReport mean_curvature_flow(LevelSet<2>&, double, const NormalFlowParams&);
extern template NormalFlowReport mean_curvature_flow(LevelSet<3>&, double, const NormalFlowParams&);
extern template NormalFlowReport normal_motion(LevelSet<2>&, double, double, const NormalFlowParams&);
extern template NormalFlowReport normal_motion(LevelSet<3>&, double, double, const NormalFlowParams&);

}  // namespace pbls
