#pragma once
// The one table of particle fields: each field's storage type, VTK name,
// component count and SI unit. Hot code names fields by this enum, never by string.
#include <array>
#include <string_view>

#include "sph/vec.hpp"

namespace thermosph {

enum class Field : int {
  Position,                ///< r, m
  ReferencePosition,       ///< r at t = 0, m (displacement = r - r0)
  Velocity,                ///< v at the half step n+1/2 of the leapfrog, m/s
  Acceleration,            ///< dv/dt, m/s^2
  Mass,                    ///< m, kg (2D: per unit depth, kg/m; axisymmetric: rho A = RingMass / (2 pi r), kg/m)
  Density,                 ///< rho, kg/m^3
  DensityRate,             ///< d rho/dt, kg/m^3/s
  SmoothingLength,         ///< h, m
  Pressure,                ///< p, Pa (compression positive; sigma = -p I + S)
  DeviatoricStress,        ///< S, Pa, full 3x3 (s_zz of plane strain included)
  SoundSpeed,              ///< longitudinal wave speed sqrt((K + 4G/3)/rho), m/s
  VelocityGradient,        ///< L_ab = d v_a / d x_b, 1/s
  InternalEnergy,          ///< specific internal energy e, J/kg
  InternalEnergyRate,      ///< de/dt, W/kg
  EffectivePlasticStrain,  ///< accumulated equivalent plastic strain, -
  PlasticWork,             ///< accumulated specific plastic work, J/kg
  PlasticWorkRate,         ///< specific plastic work rate over the last step, W/kg
  ViscousHeatingRate,      ///< artificial-viscosity heating rate, W/kg
  ViscousWork,             ///< accumulated artificial-viscosity dissipation, J/kg
  StressOverRho2,          ///< (sigma/rho^2) in the D x D plane, Pa m^6/kg^2 (work array)
  ArtificialStress,        ///< Monaghan 2000 artificial stress R, Pa m^6/kg^2 (work array)
  KernelCorrection,        ///< Randles-Libersky / Bonet-Lok matrix L_j, -
  XsphVelocity,            ///< XSPH-smoothed transport velocity, m/s
  WallPower,               ///< power delivered by walls to the particle, W (per depth in 2D)
  Temperature,             ///< T, K
  HeatSourceRate,          ///< specific heating rate fed to T this step: beta w_p' + viscous, W/kg
  FlowStress,              ///< current yield (flow) stress sigma_y(eps_p, eps_p', T), Pa
  ConvectionArea,          ///< surface carried by the particle for convection, m^(D-1) (per depth in 2D)
  BodyId,                  ///< index of the body (and its material)
  ParticleId,              ///< stable id through reorderings
  ViscosityAlpha,          ///< per-particle viscosity coefficient alpha_j of the switch, -
  RingMass,        ///< axisymmetric: the mass of the particle's whole ring, kg (Mass holds the planar m / (2 pi r))
  HoopStrainRate,  ///< axisymmetric: L_thth = v_r / r, 1/s (new fields go last: checkpoints index fields)
  ArtificialStressWork,  ///< accumulated work of the artificial stress on the motion, J/kg (taken from e)
  DeformationGradient,   ///< total Lagrangian: F = dx/dX in the D x D plane, -
  HourglassWork,         ///< total Lagrangian: accumulated work of the hourglass control on the motion, J/kg
  Count
};

enum class FieldKind { Scalar, Vector, Tensor3, TensorD, Integer };

struct FieldInfo {
  std::string_view vtk_name;
  FieldKind kind;
  std::string_view unit;
};

inline constexpr std::array<FieldInfo, static_cast<int>(Field::Count)> field_table{{
    {"position", FieldKind::Vector, "m"},
    {"reference_position", FieldKind::Vector, "m"},
    {"velocity", FieldKind::Vector, "m/s"},
    {"acceleration", FieldKind::Vector, "m/s^2"},
    {"mass", FieldKind::Scalar, "kg"},
    {"density", FieldKind::Scalar, "kg/m^3"},
    {"density_rate", FieldKind::Scalar, "kg/m^3/s"},
    {"smoothing_length", FieldKind::Scalar, "m"},
    {"pressure", FieldKind::Scalar, "Pa"},
    {"deviatoric_stress", FieldKind::Tensor3, "Pa"},
    {"sound_speed", FieldKind::Scalar, "m/s"},
    {"velocity_gradient", FieldKind::TensorD, "1/s"},
    {"specific_internal_energy", FieldKind::Scalar, "J/kg"},
    {"internal_energy_rate", FieldKind::Scalar, "W/kg"},
    {"effective_plastic_strain", FieldKind::Scalar, "-"},
    {"plastic_work", FieldKind::Scalar, "J/kg"},
    {"plastic_work_rate", FieldKind::Scalar, "W/kg"},
    {"viscous_heating_rate", FieldKind::Scalar, "W/kg"},
    {"viscous_work", FieldKind::Scalar, "J/kg"},
    {"stress_over_rho2", FieldKind::TensorD, "Pa m^6/kg^2"},
    {"artificial_stress", FieldKind::TensorD, "Pa m^6/kg^2"},
    {"kernel_correction", FieldKind::TensorD, "-"},
    {"xsph_velocity", FieldKind::Vector, "m/s"},
    {"wall_power", FieldKind::Scalar, "W"},
    {"temperature", FieldKind::Scalar, "K"},
    {"heat_source_rate", FieldKind::Scalar, "W/kg"},
    {"flow_stress", FieldKind::Scalar, "Pa"},
    {"convection_area", FieldKind::Scalar, "m"},
    {"body_id", FieldKind::Integer, "-"},
    {"particle_id", FieldKind::Integer, "-"},
    {"viscosity_alpha", FieldKind::Scalar, "-"},
    {"ring_mass", FieldKind::Scalar, "kg"},
    {"hoop_strain_rate", FieldKind::Scalar, "1/s"},
    {"artificial_stress_work", FieldKind::Scalar, "J/kg"},
    {"deformation_gradient", FieldKind::TensorD, "-"},
    {"hourglass_work", FieldKind::Scalar, "J/kg"},
}};

inline constexpr const FieldInfo& field_info(Field f) { return field_table[static_cast<int>(f)]; }

/// Storage type of each field kind in dimension D.
template <FieldKind K, int D>
struct FieldStorage;
template <int D>
struct FieldStorage<FieldKind::Scalar, D> {
  using type = double;
};
template <int D>
struct FieldStorage<FieldKind::Vector, D> {
  using type = Vec<D>;
};
template <int D>
struct FieldStorage<FieldKind::Tensor3, D> {
  using type = Mat3;
};
template <int D>
struct FieldStorage<FieldKind::TensorD, D> {
  using type = Mat<D>;
};
template <int D>
struct FieldStorage<FieldKind::Integer, D> {
  using type = int;
};

template <Field F, int D>
using field_t = typename FieldStorage<field_info(F).kind, D>::type;

}  // namespace thermosph
