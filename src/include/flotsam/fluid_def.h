#pragma once
/// @file fluid_def.h
/// A fluid's settings (FluidDef, with its air drag, AirDragDef, and its
/// vorticity model, VorticityDef), the
/// defaults the scene format shares with it, and the names of the solvers a
/// FluidDef may ask for. Included by fluid_world.h.

#include <flotsam/boundary.h>
#include <flotsam/kernels.h>
#include <flotsam/real.h>
#include <flotsam/sources.h>

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam {

/// Names of the pressure solvers this build has, as a scene names them
/// ("wcsph", "dfsph"), in registry order.
[[nodiscard]] std::span<const std::string_view> pressureSolverNames();
/// Names of the viscosity solvers (FluidDef::viscositySolver): "explicit",
/// "implicit".
[[nodiscard]] std::span<const std::string_view> viscositySolverNames();

/// Names of the surface tension models (FluidDef::surfaceTensionModel):
/// "becker2007", "akinci2013".
[[nodiscard]] std::span<const std::string_view> surfaceTensionModelNames();
/// FluidDef::surfaceTensionModel's default: the cohesion the scene format's
/// `surface_tension` has always meant.
inline constexpr std::string_view kDefaultSurfaceTensionModel = "becker2007";

/// Defaults of the solver settings that FluidDef and the scene format share
/// (the scene reader's SimulationSettings reads these): one place for each.
inline constexpr double kDefaultCfl = 0.4;                   ///< CFL number
inline constexpr double kDefaultDtMax = 0.005;               ///< largest time step, s
inline constexpr int kDefaultMaxIterations = 100;            ///< iteration cap of iterative solvers
inline constexpr double kDefaultMaxDensityError = 0.001;     ///< fraction of ρ0
inline constexpr double kDefaultMaxDivergenceError = 0.001;  ///< fraction of ρ0 per step
inline constexpr double kMaxArtificialViscosity = 10;        ///< FluidDef::artificialViscosity
/// Largest ν dt / h² (h = 2r; dt the longer of dt_max and fixed_dt) that
/// the implicit viscosity resolves in this build's precision: 10⁻³/ε². Past
/// it the identity's part of its matrix is lost in the rounding of the rest
/// (in float, 1.25·10¹¹ still held and 1.25·10¹³ gave NaN); the core and the
/// scene reader refuse it.
inline constexpr double kMaxImplicitViscousNumber =
    1e-3 /
    (double(std::numeric_limits<Real>::epsilon()) * double(std::numeric_limits<Real>::epsilon()));
/// Least expected speed from which the WCSPH stiffness is derived, m/s: the
/// speed assumed when nothing can move (no gravity, no initial velocity).
inline constexpr double kMinExpectedSpeed = 0.1;
/// Whether fluid at rest sleeps (FluidDef::sleep, the scene's
/// `simulation.sleep`) unless a setting says otherwise. On: every unit,
/// physics and regression test holds with it. The water around a body held
/// at rest sleeps as along a wall (FluidDef::sleep); a test whose truth
/// compares residual motion, which sleeping cuts to zero, runs its
/// reference with sleep = false.
inline constexpr bool kDefaultSleep = true;

/// Air drag on the fluid (FluidDef::airDrag), after Gissler et al. 2017,
/// "Approximate air-fluid interactions for SPH" (VRIPHYS): each particle
/// feels ½ ρ_a C_D A |v_a − v| (v_a − v). A particle with no neighbours is a
/// droplet of its own volume (radius L = ∛(3V/4π)), deformed by the air as
/// the Taylor analogy's steady state puts it (deformation y ≤ 1, their
/// eqs. 6–8), with the drag coefficient of a sphere at its Reynolds number
/// (24/Re (1 + Re^⅔/6) up to Re = 1000, 0.424 above) raised by 1 + 2.632 y
/// (Liu et al.'s, eq. 9) and the cross-section π (L (1 + y/2))². With
/// neighbours, the coefficient and the cross-section blend towards 1 and
/// (2r)² as the neighbour count (fluid and boundary) reaches two thirds of a
/// full lattice neighbourhood (eqs. 10, 13), and a particle with a
/// neighbour upstream is shadowed by 1 − max_j (v̂_rel · x̂_ij), clamped to
/// [0, 1] (eqs. 14–15): water in bulk feels the air at its surface only,
/// spray in full. The drag never turns a particle's velocity relative to
/// the air round within one step (it is capped at |v_a − v| / dt). Sleeping
/// particles (FluidDef::sleep) feel none, and a wind does not wake them: for
/// a wind over water at rest, set sleep to false.
struct AirDragDef {
  Real airDensity = Real(1.2041);      ///< ρ_a, kg/m³, > 0 (air at 20 °C)
  Real airViscosity = Real(1.845e-5);  ///< μ_a, dynamic, Pa·s, > 0
  Vec3 wind = Vec3::Zero();            ///< v_a, m/s, finite: the air's velocity
  /// The liquid's surface tension σ, N/m, > 0, and dynamic viscosity μ_l,
  /// Pa·s, > 0, in the droplets' deformation only (water's by default; the
  /// fluid's own viscosity is often a numerical one).
  Real liquidSurfaceTension = Real(0.0724);
  Real liquidViscosity = Real(1.02e-3);
};

/// The micropolar vorticity model (FluidDef::vorticity), after Bender,
/// Koschier, Kugelstadt & Weiler, "Turbulent micropolar SPH fluids with
/// foam" (IEEE TVCG 2019; SCA 2017): each particle carries an angular
/// velocity ω, 1/s, coupled to the velocity's curl,
///   Dv/Dt += ν_t ∇×ω,   Dω/Dt = (ν_t/Θ) (∇×v − 2ω) + ζ ∇²ω.
/// Where ω has relaxed to half the curl (Θ/(2ν_t) short against the flow)
/// the coupling is ν_t/2 ∇×∇×v = −(ν_t/2) ∇²v in a divergence-free flow: a
/// negative viscosity of ν_t/2 that gives back part of what the
/// discretisation dissipates, so that a coarse fluid keeps its eddies. The
/// model is not dissipative: with ν_t/2 past the fluid's own (numerical and
/// physical) viscosity its kinetic energy grows. Both curls are summed over
/// fluid neighbours only (walls neither spin nor shear ω into the fluid: a
/// wall behaves as free slip for ω). The −2ω relaxation is taken implicitly
/// (stable for any Θ); the angular viscosity is explicit and joins the
/// viscous step bound 0.1 h²/ζ. Sleeping particles have ω = 0. Costs one
/// neighbour pass a step and one Vec3 per particle, both only when set.
struct VorticityDef {
  /// ν_t, the coupling's (vortex) viscosity, m²/s, > 0. Default 0.005,
  /// half the default viscosity's 0.01: a coupling worth ν_t/2 = 0.0025
  /// m²/s of negative viscosity.
  Real coefficient = Real(0.005);
  /// Θ, the particles' micro-inertia, m², > 0: ω relaxes to half the curl
  /// in Θ/(2ν_t). Default 10⁻⁵ m² (1 ms at the default ν_t).
  Real inertia = Real(1e-5);
  /// ζ, the angular viscosity that smooths ω, m²/s, ≥ 0; 0 (the default)
  /// skips the term.
  Real angularViscosity = 0;
};

/// Settings of a fluid world. Every field has a valid default but the radius.
struct FluidDef {
  /// Particle radius r, m, > 0. Lattice spacing 2r, support 4r, mass
  /// ρ0 / Σ_k W(x_k) over the rest lattice, so that a block at rest reads ρ0
  /// (ρ0 (2r)³ within 0.01% for the cubic spline, 3.3% less for Wendland C2).
  Real particleRadius = 0;
  /// Smoothing kernel.
  KernelType kernel = KernelType::CubicSpline;
  /// Pressure solver by name: "wcsph" (weakly compressible, equation of
  /// state; needs no iterations but its time step is bounded by the speed of
  /// sound) or "dfsph" (divergence-free SPH, Bender & Koschier 2015/2017:
  /// iterates to maxDivergenceError and maxDensityError, no acoustic bound on
  /// the time step). With "dfsph", pressures() is the pressure, Pa, that
  /// acted over the step (density solve plus divergence solve). Unknown
  /// names are refused by FluidWorld::create. The default is "dfsph", as
  /// the scene format's: several times faster than "wcsph" for the same
  /// compression, whose speed of sound caps its step.
  std::string solver = "dfsph";
  /// Rest density ρ0, kg/m³, > 0.
  Real restDensity = 1000;
  /// Kinematic viscosity ν, m²/s, ≥ 0; 0 skips the term. Under the
  /// implicit viscosity the pair term is scaled so that the rest lattice
  /// shears at this ν (latticeShearViscosityScale, 1.41 for the cubic
  /// spline: plane Poiseuille flow and a viscous gravity current then read
  /// ν within 2%); the explicit term is not yet, and shears it at 0.71 ν
  /// (README, "Known defects").
  Real viscosity = Real(0.01);
  /// Kinematic viscosity between fluid and boundaries (wall friction), m²/s;
  /// 0 is free slip and skips the term; negative (the default) means "the
  /// fluid's own ν", the consistent no-slip-like choice: it is what damps a
  /// sloshing tank to rest. Free slip suits a thin slab that stands for a
  /// wide channel: with ν = 0.01 m²/s its walls brake a dam break like a
  /// Hele-Shaw cell.
  Real boundaryViscosity = -1;
  /// How viscosity (viscosity and boundaryViscosity) enters a step, by name:
  /// "explicit" (the default: the pair term of forces/non_pressure.cpp added
  /// as an acceleration; stable only for dt ≤ 0.1 h²/ν, h = 2r, which bounds
  /// the step) or "implicit" (Weiler et al. 2018: the same term solved by
  /// backward Euler with conjugate gradients; no viscous bound on the step,
  /// for viscous materials and long steps). Unknown names are refused by
  /// FluidWorld::create.
  std::string viscositySolver = "explicit";
  /// "implicit" only: the fraction, in (0, 1), to which each step's solve
  /// reduces its residual (the first residual is the viscous change the
  /// step's velocities ask for). Default 0.01.
  Real viscosityMaxError = Real(0.01);
  /// "implicit" only: iteration cap of the solve, ≥ 1; a step that hits it
  /// raises kStepSolverNotConverged.
  int viscosityMaxIterations = 100;
  /// Artificial viscosity, a stabilisation (Monaghan 1992, "Smoothed
  /// particle hydrodynamics", ARA&A 30, sec. 4: viscosity on approaching
  /// pairs only), dimensionless α ≥ 0 (at most kMaxArtificialViscosity); 0
  /// (the default) skips it. Pairs closing in (v_ij · x_ij < 0) feel, on top
  /// of `viscosity`, the Laplacian term of ν_AV = α h √(|g| h), h = 2r: the
  /// speed √(|g| h) of gravity at the particle scale stands in for WCSPH's
  /// sound speed, so ν_AV shrinks as h^1.5 with the radius and vanishes
  /// without gravity. It is what water at its own viscosity (10⁻⁶ m²/s)
  /// needs to stay at rest: without it a settled tank boils and blows up
  /// under both solvers; α = 0.3 holds it (r = 10 and 18 mm), at ν_AV = 6.4
  /// ·10⁻³ m²/s at r = 18 mm and 2.7·10⁻³ at 10 mm, acting on compression
  /// only, so that shear (a dam break's front, a body's wake) is left to
  /// `viscosity`. Explicit whatever viscositySolver says; it joins the
  /// explicit viscous step bound 0.1 h²/ν.
  Real artificialViscosity = 0;
  /// Cohesion coefficient of surfaceTensionModel, ≥ 0; 0 (the default)
  /// skips the term. "becker2007": α, 1/s². "akinci2013": γ, m⁴/(kg·s²)
  /// (the cohesion kernel's unit; the curvature term takes it as m/s², as
  /// the paper does), whose σ in N/m akinci2013SurfaceTension() gives. Its
  /// explicit forces bound the step by half the capillary bound of
  /// Brackbill et al. 1992, 0.5 √(ρ0 (2r)³ / (2π σ)): at the bound itself a
  /// droplet's oscillation came out 22% slow.
  Real surfaceTension = 0;
  /// Surface tension model, by name (surfaceTensionModelNames()):
  /// "becker2007" (the default: Becker & Teschner 2007, "Weakly compressible
  /// SPH for free surface flows", eq. 11, a pair cohesion a_i = −α Σ_j m_j/m_i
  /// x_ij W_ij) or "akinci2013" (Akinci, Akinci & Teschner 2013, "Versatile
  /// surface tension and adhesion for SPH fluids": cohesion with their C
  /// kernel, a curvature term from surface normals and the symmetric
  /// correction 2ρ0/(ρ_i + ρ_j); it holds a droplet round without the
  /// clustering of a plain cohesion, and costs one more pass over the
  /// neighbours). Adhesion to solids (BoundaryDef::adhesion) works with
  /// either. Unknown names are refused by FluidWorld::create.
  std::string surfaceTensionModel = std::string(kDefaultSurfaceTensionModel);
  /// WCSPH stiffness κ in p = κ (ρ − ρ0), m²/s² (κ = c², c the speed of sound).
  /// ≤ 0: derived from c = 10 × the expected maximum speed (see expectedSpeed).
  Real stiffness = 0;
  /// Expected maximum speed, m/s, used to derive κ; ≤ 0: √(2 |g| H + v0²),
  /// H the drop from the highest fluid particle to the lowest solid or fluid point.
  Real expectedSpeed = 0;
  /// Target average density error for iterative solvers: the mean over
  /// fluid particles of max(0, ρ* − ρ0)/ρ0 for the predicted density ρ*;
  /// fraction, > 0.
  Real maxDensityError = Real(kDefaultMaxDensityError);
  /// Target average divergence error of "dfsph": the mean over fluid
  /// particles of max(0, Dρ/Dt)·dt/ρ0 (the density change per step that the
  /// velocity field would cause); fraction per step, > 0. Default 0.001, as
  /// SPlisHSPlasH's DFSPH (0.1 %). Other solvers ignore it.
  Real maxDivergenceError = Real(kDefaultMaxDivergenceError);
  /// Iteration cap for iterative solvers, ≥ 1; "dfsph" applies it to each of
  /// its two solves (divergence and density).
  int maxIterations = kDefaultMaxIterations;
  /// CFL number: dt ≤ cfl · 2r / v_max.
  Real cfl = Real(kDefaultCfl);
  /// Largest time step, s, > 0.
  Real dtMax = Real(kDefaultDtMax);
  /// Fixed time step, s; ≤ 0 means adaptive.
  Real fixedDt = 0;
  /// Gravity, m/s².
  Vec3 gravity = Vec3(0, Real(-9.81), 0);
  /// Fluid particles outside this box count as escaped; more than
  /// `escapeFraction` of them flags divergence. An escaped particle no
  /// longer sets the CFL step (a droplet thrown out of an open tank falls on
  /// outside it without slowing the rest). Unset: no domain check.
  std::optional<Aabb> domain;
  /// A box the fluid's particle centres may not leave: a centre found past a
  /// face after a step is put back on it and its velocity into the face is
  /// removed (counted in StepStats::rescuedParticles). A safety net, not the
  /// wall: the wall's samples push fluid back only while the fluid is
  /// compressed, and a particle below rest density meets a wall with no
  /// pressure to stop it. Use ±infinity for open sides. Unset: none.
  std::optional<Aabb> confinement;
  /// Sources of fluid (sources.h), validated by FluidWorld::create, each
  /// message naming `emitters[i].field`. Empty: none, at no cost.
  std::vector<EmitterDef> emitters;
  /// Sinks of fluid (sources.h), validated as `drains[i].field`. Empty: none,
  /// at no cost. Drained particles are gone before the domain check.
  std::vector<DrainDef> drains;
  /// Fraction of escaped fluid particles that counts as divergence.
  Real escapeFraction = Real(0.01);
  /// Steps between reorderings of the particles along a Z-curve of the
  /// neighbour grid's cells (locality: the solvers' loops stream through the
  /// lists, and the search gathers a cell's candidates once for all its
  /// particles). Every 8 steps: much longer and particles leave their cells'
  /// runs between reorderings, and the search slows down.
  int reorderInterval = 8;
  /// Particle sleeping. A fluid particle at rest for 0.5 s (speed under 5%
  /// of √(2 |g| 2r), the speed of a fall through one particle diameter, at
  /// least 5 mm/s without gravity; within r/2 of where it was at the start
  /// of those 0.5 s; acceleration under 3 |g|, at least 1 m/s²; compression
  /// within 10 maxDensityError), whose fluid neighbours are all at rest or
  /// asleep and which has no sample of a moving set within its support
  /// (a static set, or a rigid one with zero velocities, not coupled
  /// strongly and not moved since the last step, is a wall here unless its
  /// load is reported: BoundaryDef::reportLoad keeps the water it touches
  /// solved, since a frozen pressure would leave its noise in the load),
  /// falls asleep: its velocity is set to zero, it is neither solved nor
  /// integrated, and it stays in its neighbours' sums as frozen fluid with
  /// its pressure averaged over its last 0.05 s awake. It wakes, before the
  /// solve of the step in which it happens, when an awake neighbour moves
  /// faster than that speed, a moving set's sample is within its
  /// support, its density rises by maxDensityError ρ0 or falls by 10
  /// maxDensityError ρ0 from its density when it fell asleep, or a velocity
  /// is written to it
  /// (correctableVelocities()); woken, it falls asleep again after 0.05 s
  /// at rest. StepStats::awakeParticles counts the
  /// particles solved. The results are the same bits whatever the thread
  /// count. false: every particle is solved every step, bit for bit as
  /// before this setting existed. Default kDefaultSleep.
  bool sleep = kDefaultSleep;
  /// Air drag (AirDragDef). Unset (the default): none, at no cost.
  std::optional<AirDragDef> airDrag;
  /// The micropolar vorticity model (VorticityDef). Unset (the default):
  /// none, at no cost (no ω is stored).
  std::optional<VorticityDef> vorticity;
};

/// The surface tension σ, N/m, that FluidDef::surfaceTension γ gives under
/// "akinci2013" (0 under "becker2007" or when off): γ (a ρ0² h² + b ρ0 h),
/// h = 4r the support. a = 0.00298 is the cohesion's, the surface energy of
/// its pair potential −γ m² C(r) over fluid of uniform density,
/// 4 ∫₀¹ C̃(u) u⁴ du with C̃ the C kernel in units of h; b = 0.026 is the
/// curvature term's, measured: with a, it gives the Laplace pressure of
/// resting droplets of 2.5 to 5 h in radius within 10% (README, "Surface
/// tension"). For γ from a wanted σ: γ = σ / (a ρ0² h² + b ρ0 h).
[[nodiscard]] double akinci2013SurfaceTension(const FluidDef& def);

/// The longest step, s, the explicit forces of "akinci2013" allow: half of
/// Brackbill, Kothe & Zemach 1992's capillary bound √(ρ0 Δx³ / (2π σ)),
/// Δx = 2r, σ = akinci2013SurfaceTension(def); infinite when that σ is 0
/// ("becker2007" has no bound of its own). The time-step rule applies it.
[[nodiscard]] double akinci2013CapillaryStep(const FluidDef& def);

/// The kinematic viscosity FluidDef::artificialViscosity adds on approaching
/// pairs, α h √(|g| h) with h = 2r, m²/s (0 when it is off).
[[nodiscard]] double artificialViscosityNu(const FluidDef& def);

}  // namespace flotsam
