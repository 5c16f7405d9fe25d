#pragma once
// Which agents' export partitions an agent subscribes to (dds.export_scope radio; agent_node.cpp).
// Each change of the subscription re-matches the export reader, and discovery announces it to
// every participant, so changes are kept rare: the scope widens at once when the radio reaches an
// agent outside it, keeping what it may of the old scope, and narrows only when more than `slack`
// subscriptions are no longer wanted.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <optional>
#include <vector>

namespace firl::agent {

// The new scope, or nothing when `scope` may stay. `scope` and `want` are sorted and unique;
// `want` is the agents within the radio's reach plus margin (the perception's nearby and
// neighbours). A widened scope keeps the old subscriptions as long as it stays within
// |want| + slack: an agent that has just left the reach, and wanders back, costs no second change.
inline std::optional<std::vector<uint32_t>> rescope(const std::vector<uint32_t>& scope, std::vector<uint32_t> want,
                                                    size_t slack) {
  const bool missing = !std::includes(scope.begin(), scope.end(), want.begin(), want.end());
  if (!missing && scope.size() <= want.size() + slack) return std::nullopt;
  if (missing) {
    std::vector<uint32_t> kept;
    std::set_union(scope.begin(), scope.end(), want.begin(), want.end(), std::back_inserter(kept));
    if (kept.size() <= want.size() + slack) return kept;
  }
  return want;
}

}  // namespace firl::agent
