// Restitution of the Hertz spring with the LIGGGHTS damping γ_n ∝ β δ^{1/4} (docs/physics.md).
// With u = δ/L, s = t/T scaled so that the elastic term has unit coefficient, the impact obeys
//   u'' = −u^{3/2} − √5 |β| u^{1/4} u',  u(0) = 0, u'(0) = 1,
// independent of velocity, stiffness and mass: the restitution is a function of β alone.
// Measured (tests/kernels/test_restitution.cpp): with β = ln e / sqrt(ln² e + π²) (the LIGGGHTS
// mapping, derived for a linear spring–dashpot) the Hertz model with the √(5/6) factor rebounds
// with e to better than 1e-7, so the LIGGGHTS form is exact for Hertz. damping = "exact"
// calibrates β numerically and agrees with it to 3e-8; it is kept as an independent check.
#pragma once

namespace tumbler {

// β of the linear spring–dashpot (the LIGGGHTS mapping).
double beta_liggghts(double restitution);
// Coefficient of restitution of the Hertz model with damping parameter beta (<= 0), by RK4
// on the scaled equation (step 2e-5, relative accuracy ~1e-7).
double hertz_restitution(double beta);
// β for which hertz_restitution(β) == restitution (bisection to 1e-12).
double beta_exact(double restitution);
// Duration of an undamped Hertz impact, scaled: t_c = 3.2180... (sqrt(K) L^{1/4})^{-1}.
double hertz_contact_duration_scaled(double beta);

}  // namespace tumbler
