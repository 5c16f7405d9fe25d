// The FIRL aggregate program Γ (DESIGN.md, "The method in one page") and the GNN feature vectors.
//
//   source = maxHood(nbr(ζ)) == ζ  &&  ζ > τ          // maxHood includes self
//   θ      = G(source, (0,0), v -> v + nbrVector, nbrRange)
//
// Neighbours' ζ, d and θ come from their protocol Exports of the previous round.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/field.hpp"
#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::agent {

// Size of every feature vector f_v (both feature sets).
inline constexpr uint32_t kFeatureDim = 3;

// Γ at one agent for one round.
struct FirlField {
  bool source = false;
  double distance = kInfinity;  // G's d; +inf when no source is reachable
  Vec2 theta;                   // vector to the nearest source; (0, 0) at a source or with none
};

// Evaluates Γ given this agent's sensed ζ and the threshold τ.
FirlField firl_program(const Round<Export>& r, double zeta, double threshold);

// FIRL features (θx/R, θy/R, ζ), R = communication range.
std::vector<float> firl_features(const Vec2& theta, double zeta, double comm_range);
// No-field features (x/1000, y/1000, ζ).
std::vector<float> nofield_features(const Vec2& position, double zeta);
// The feature vector of `set` for an export whose position, ζ and θ are filled in. (The MLP
// baseline uses the FIRL features of the agent alone.)
std::vector<float> make_features(config::FeatureSet set, const Export& self,
                                 const config::WorldConfig& world);

}  // namespace firl::agent
