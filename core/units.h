// The unit system of docs/model.md: diameter d = 1, mass m = 1, gravity g = 1.
// Spheres are monodisperse, so these are constants rather than per-particle
// data; a polydisperse extension would turn them into arrays.
#pragma once

#include <numbers>

namespace chute::units {

inline constexpr double kDiameter = 1.0;
inline constexpr double kRadius = 0.5 * kDiameter;
inline constexpr double kMass = 1.0;
inline constexpr double kInvMass = 1.0 / kMass;
// Solid sphere: I = m d^2 / 10.
inline constexpr double kInertia = kMass * kDiameter * kDiameter / 10.0;
inline constexpr double kInvInertia = 1.0 / kInertia;
inline constexpr double kSphereVolume = std::numbers::pi * kDiameter * kDiameter * kDiameter / 6.0;
// Solid density rho_p = 6 m / (pi d^3).
inline constexpr double kSolidDensity = kMass / kSphereVolume;

}  // namespace chute::units
