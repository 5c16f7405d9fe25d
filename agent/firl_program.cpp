#include "agent/firl_program.hpp"

namespace firl::agent {

FirlField firl_program(const Round<Export>& r, double zeta, double threshold) {
  FirlField out;
  // A source is a local maximum of ζ (self included) inside the phenomenon.
  const Field<double> zetas = r.nbr(zeta, [](const Export& e) { return e.zeta; });
  out.source = max_hood_with_self(zetas) == zeta && zeta > threshold;
  // Gradient-cast of the vector to the nearest source: θ_v = θ_u + (x_u - x_v).
  const Cast<Vec2> cast = G<Vec2>(
      r, out.source, Vec2{}, [](const Export& e) { return e.distance; },
      [](const Export& e) { return e.theta; },
      [](const Vec2& theta_u, const Round<Export>::Neighbour& u) { return vec::add(theta_u, u.rel); });
  out.distance = cast.distance;
  out.theta = cast.value;
  return out;
}

std::vector<float> firl_features(const Vec2& theta, double zeta, double comm_range) {
  return {static_cast<float>(theta.x / comm_range), static_cast<float>(theta.y / comm_range),
          static_cast<float>(zeta)};
}

std::vector<float> nofield_features(const Vec2& position, double zeta) {
  return {static_cast<float>(position.x / 1000.0), static_cast<float>(position.y / 1000.0),
          static_cast<float>(zeta)};
}

std::vector<float> make_features(config::FeatureSet set, const Export& self,
                                 const config::WorldConfig& world) {
  switch (set) {
    case config::FeatureSet::kFirl:
      return firl_features(self.theta, self.zeta, world.comm_range);
    case config::FeatureSet::kNoField:
      return nofield_features(self.position, self.zeta);
  }
  throw std::logic_error("make_features: unknown feature set");
}

}  // namespace firl::agent
