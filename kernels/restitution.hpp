// Restitution of the Hertz spring with the LIGGGHTS damping γ_n ∝ β δ^{1/4} (DESIGN.md).
// With u = δ/L, s = t/T scaled so that the elastic term has unit coefficient, the impact obeys
//   u'' = −u^{3/2} − √5 |β| u^{1/4} u',  u(0) = 0, u'(0) = 1,
// independent of velocity, stiffness and mass: the restitution is a function of β alone. It is
// not the e that β = ln e / sqrt(ln² e + π²) was derived from (that formula is exact for a
// linear spring–dashpot), so Tumbler offers both: the LIGGGHTS mapping, and β calibrated so the
// model rebounds with exactly the requested e (damping = "exact").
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
