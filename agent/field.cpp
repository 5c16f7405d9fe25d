// Non-template parts of the field-calculus runtime.
#include "agent/field.hpp"

namespace firl::agent {

uint32_t find_parent(const Field<double>& potential) {
  const auto best = arg_min_hood(potential);
  if (!best || !(best->second < potential.self)) return kNoId;
  return best->first;
}

}  // namespace firl::agent
