#pragma once
// The axis of an axisymmetric (r, z) scene, shared by the mechanics and the heat
// operator: within kAxisBand h of r = 0 the ratios that divide by r (the hoop strain
// rate v_r / r, the ring weights rbar / r) take a floored radius.

namespace thermosph {

/// Distance from the axis, in units of h, inside which the hoop terms take their
/// on-axis limits.
inline constexpr double kAxisBand = 0.1;

/// r, kept at least kAxisBand h from the axis: the radius the hoop terms and the ring
/// weights divide by.
inline double axis_radius(double r, double h) { return r > kAxisBand * h ? r : kAxisBand * h; }

}  // namespace thermosph
