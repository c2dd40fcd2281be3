#pragma once
// Materials shared by the unit and verification tests, with their sources.
#include "mechanics/material.hpp"

namespace thermosph::testing {

/// 4340 steel: Johnson & Cook (1985), Eng. Fract. Mech. 21:31, Table 1: A = 792 MPa,
/// B = 510 MPa, n = 0.26, C = 0.014, m = 1.03, T_melt = 1793 K, T_room = 293 K,
/// eps_dot_0 = 1/s; rho = 7830 kg/m^3; E = 200 GPa, nu = 0.29 (ASM Handbook vol. 1).
inline Material steel_4340() {
  Material m;
  m.name = "4340";
  m.density = 7830.0;
  m.youngs_modulus = 200e9;
  m.poisson_ratio = 0.29;
  m.strength = StrengthModel::JohnsonCook;
  m.johnson_cook = {792e6, 510e6, 0.26, 0.014, 1.0, 1.03, 293.0, 1793.0};
  m.taylor_quinney = 0.9;
  m.reference_temperature = 293.0;
  return m;
}

}  // namespace thermosph::testing
