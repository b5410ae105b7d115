#pragma once
// The Voigt bound of a sample's stiffness against a homogeneous strain: every contact strained as
// the sample is (the affine assumption), with its tangent stiffnesses k_n' = 1.5 k_n d^0.5
// (normal, d the overlap) and k_t (tangential). Stiffer than the sample, whose grains also move
// apart from the mean field. For a diagonal strain pattern e = diag(e_x, e_y, e_z) a contact of
// branch length l and normal n is pressed by l s, s = n.e.n, and sheared by l |e n - s n|, so the
// modulus (the second derivative of the contacts' energy in the strain, over V) is
//   C = sum l^2 (k_n' s^2 + k_t (|e n|^2 - s^2)) / V.
#include <cstdint>
#include <span>
#include <utility>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"

namespace triax {

// C [Pa] of grains in `volume` [m^3], from their touching pairs (ids, grain-grain) and the law.
double voigtModulus(const BodyStore& bodies, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                    const ContactParams& law, double volume, const Vec3& strain);

// The axial modulus M = C_zzzz: e = (0, 0, 1).
double voigtAxialModulus(const BodyStore& bodies, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                         const ContactParams& law, double volume);

// The lateral modulus K_r = d sigma_r / d eps_v at a fixed height, sigma_r = (sigma_xx + sigma_yy) / 2
// (what a membrane's pressure works against): e = (1/2, 1/2, 0).
double voigtLateralModulus(const BodyStore& bodies, std::span<const std::pair<std::int64_t, std::int64_t>> pairs,
                           const ContactParams& law, double volume);

}  // namespace triax
