// Fixed-radius neighbour search in the plane: who is within radius r of whom. The world uses it
// for the radio neighbourhood; it is separate so it can be tested against brute force.
#pragma once

#include <cstdint>
#include <vector>

#include "protocol/messages.hpp"

namespace firl::world {

// For each point, the indices of the other points at distance <= radius, ascending. Points with
// a non-finite coordinate have no neighbours and are nobody's neighbour. Runs a uniform grid of
// cell `radius` (hashed into a table of ~2n buckets, so an unbounded plane costs no memory):
// linear in the number of points for bounded density. Throws std::invalid_argument if radius is
// not finite and > 0.
std::vector<std::vector<uint32_t>> radius_neighbours(const std::vector<Vec2>& points, double radius);

// The same answer by checking every pair, O(n^2). For tests and as a reference.
std::vector<std::vector<uint32_t>> radius_neighbours_brute(const std::vector<Vec2>& points,
                                                           double radius);

}  // namespace firl::world
