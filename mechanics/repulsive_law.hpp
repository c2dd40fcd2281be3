#pragma once
// Monaghan (1994) repulsive force law, shared by the repulsive walls (particle - plane)
// and the total-Lagrangian contact between bodies (particle - particle).
#include <algorithm>

namespace thermosph {

/// Force per unit mass at distance d (capped below r0/2 at its value there, so a deeply
/// penetrated particle is pushed back instead of producing infinity) and its potential,
/// a = -dPhi/dd:
///   a = D [(r0/d)^12 - (r0/d)^4] / d,  Phi = D [(r0/d)^12 / 12 - (r0/d)^4 / 4 + 1/6]  (r0/2 <= d < r0),
///   a = a(r0/2),                       Phi = Phi(r0/2) + a(r0/2) (r0/2 - d)           (d < r0/2),
/// both 0 from d = r0 on.
struct RepulsiveLaw {
  double r0, strength;
  double acceleration(double d) const {
    const double dd = std::max(d, 0.5 * r0), q = r0 / dd, q2 = q * q, q4 = q2 * q2;
    return d >= r0 ? 0.0 : strength * (q4 * q4 * q4 - q4) / dd;
  }
  double potential(double d) const {
    if (d >= r0) return 0.0;
    const double dd = std::max(d, 0.5 * r0), q = r0 / dd, q2 = q * q, q4 = q2 * q2;
    return strength * (q4 * q4 * q4 / 12.0 - q4 / 4.0 + 1.0 / 6.0) + acceleration(dd) * (dd - d);
  }
};

}  // namespace thermosph
