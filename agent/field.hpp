// A small field-calculus runtime: what an aggregate program needs to run one round on one device.
//
//   NeighbourTable<E>  the latest export E of each neighbour, with the round and time it came from;
//                      neighbours silent for too long drop out.
//   Round<E>           one round's context: the aligned neighbourhood (neighbours in this round's
//                      perception that have an export in the table, ascending id), nbr, nbrRange,
//                      nbrVector and rep (state kept across rounds by a key).
//   Field<T>           a value at self plus one at each aligned neighbour; folded by the *_hood
//                      functions (with or without self).
//   gradient, G, C     the classic building blocks (ScaFi / Protelis), written over Round<E>.
//
// Rounds read the neighbours' exports of the previous round: a program computes this round's
// export from Round<E> and the caller stores the neighbours' new exports in the table for the
// next round. Neighbours are always visited in ascending id order, so a round is deterministic.
#pragma once

#include <algorithm>
#include <any>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "protocol/messages.hpp"

namespace firl::agent {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();
inline constexpr uint32_t kNoId = std::numeric_limits<uint32_t>::max();

// 2-D vector helpers (named, not operators, so they never collide with others' overloads).
namespace vec {
inline Vec2 add(const Vec2& a, const Vec2& b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 sub(const Vec2& a, const Vec2& b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 scale(const Vec2& a, double s) { return {a.x * s, a.y * s}; }
inline double dot(const Vec2& a, const Vec2& b) { return a.x * b.x + a.y * b.y; }
inline double norm(const Vec2& a) { return std::hypot(a.x, a.y); }
inline bool finite(const Vec2& a) { return std::isfinite(a.x) && std::isfinite(a.y); }
}  // namespace vec

// ---------------------------------------------------------------------------------------------
// Neighbour table

template <class E>
struct TableEntry {
  E value;              // the neighbour's latest export
  uint32_t round = 0;   // the round it came from
  double time_s = 0.0;  // when it was stored (caller's clock, seconds)
};

template <class E>
class NeighbourTable {
 public:
  // A neighbour drops out when its latest export is more than `timeout_rounds` rounds old or was
  // stored more than `timeout_s` seconds ago.
  NeighbourTable(uint32_t timeout_rounds, double timeout_s)
      : timeout_rounds_(timeout_rounds), timeout_s_(timeout_s) {}

  // Stores `value` as the latest export of `id`. Returns false, and keeps the stored one, when
  // `round` is not newer than the round already stored for `id`.
  bool put(uint32_t id, E value, uint32_t round, double time_s) {
    auto it = entries_.find(id);
    if (it != entries_.end() && round <= it->second.round) return false;
    entries_[id] = TableEntry<E>{std::move(value), round, time_s};
    return true;
  }

  // Drops the neighbours silent for longer than the timeouts, as seen at `round` and `now_s`.
  void expire(uint32_t round, double now_s) {
    for (auto it = entries_.begin(); it != entries_.end();) {
      const bool old_round = round > it->second.round && round - it->second.round > timeout_rounds_;
      const bool old_time = now_s - it->second.time_s > timeout_s_;
      it = (old_round || old_time) ? entries_.erase(it) : std::next(it);
    }
  }

  // The entry of `id`, or nullptr.
  const TableEntry<E>* find(uint32_t id) const {
    auto it = entries_.find(id);
    return it == entries_.end() ? nullptr : &it->second;
  }
  const std::map<uint32_t, TableEntry<E>>& entries() const { return entries_; }
  size_t size() const { return entries_.size(); }
  void clear() { entries_.clear(); }

 private:
  uint32_t timeout_rounds_;
  double timeout_s_;
  std::map<uint32_t, TableEntry<E>> entries_;  // ordered: ascending id
};

// ---------------------------------------------------------------------------------------------
// Fields and folds

// A field restricted to one device's neighbourhood: its own value and one per aligned neighbour.
template <class T>
struct Field {
  T self{};
  std::vector<std::pair<uint32_t, T>> nbrs;  // (neighbour id, value), ascending id
};

// The identity of min (the largest value of T: +inf for floating point) and of max.
template <class T>
T hood_top() {
  return std::numeric_limits<T>::has_infinity ? std::numeric_limits<T>::infinity()
                                              : std::numeric_limits<T>::max();
}
template <class T>
T hood_bottom() {
  return std::numeric_limits<T>::has_infinity ? -std::numeric_limits<T>::infinity()
                                              : std::numeric_limits<T>::lowest();
}

// Applies op pointwise: result(x) = op(a(x)).
template <class A, class Op>
auto map_hood(const Field<A>& a, Op op) -> Field<decltype(op(a.self))> {
  Field<decltype(op(a.self))> out;
  out.self = op(a.self);
  out.nbrs.reserve(a.nbrs.size());
  for (const auto& [id, v] : a.nbrs) out.nbrs.emplace_back(id, op(v));
  return out;
}

// Applies op pointwise to two fields of the same neighbourhood: result(x) = op(a(x), b(x)).
template <class A, class B, class Op>
auto map_hood(const Field<A>& a, const Field<B>& b, Op op) -> Field<decltype(op(a.self, b.self))> {
  if (a.nbrs.size() != b.nbrs.size()) throw std::logic_error("map_hood: fields of different domains");
  Field<decltype(op(a.self, b.self))> out;
  out.self = op(a.self, b.self);
  out.nbrs.reserve(a.nbrs.size());
  for (size_t i = 0; i < a.nbrs.size(); ++i) {
    if (a.nbrs[i].first != b.nbrs[i].first) throw std::logic_error("map_hood: fields of different domains");
    out.nbrs.emplace_back(a.nbrs[i].first, op(a.nbrs[i].second, b.nbrs[i].second));
  }
  return out;
}

// Folds the neighbours' values (self excluded) in ascending id order, starting from init.
template <class T, class R, class Op>
R fold_hood(const Field<T>& f, R init, Op op) {
  for (const auto& nv : f.nbrs) init = op(std::move(init), nv.second);
  return init;
}
// Folds self's value and then the neighbours' values.
template <class T, class Op>
T fold_hood_with_self(const Field<T>& f, Op op) {
  return fold_hood(f, f.self, op);
}

template <class T>
T min_hood(const Field<T>& f) {  // neighbours only; hood_top<T>() with no neighbour
  return fold_hood(f, hood_top<T>(), [](const T& a, const T& b) { return b < a ? b : a; });
}
template <class T>
T min_hood_with_self(const Field<T>& f) {
  return fold_hood_with_self(f, [](const T& a, const T& b) { return b < a ? b : a; });
}
template <class T>
T max_hood(const Field<T>& f) {  // neighbours only; hood_bottom<T>() with no neighbour
  return fold_hood(f, hood_bottom<T>(), [](const T& a, const T& b) { return a < b ? b : a; });
}
template <class T>
T max_hood_with_self(const Field<T>& f) {
  return fold_hood_with_self(f, [](const T& a, const T& b) { return a < b ? b : a; });
}
template <class T>
T sum_hood(const Field<T>& f) {
  return fold_hood(f, T{}, [](const T& a, const T& b) { return a + b; });
}
template <class T>
T sum_hood_with_self(const Field<T>& f) {
  return fold_hood_with_self(f, [](const T& a, const T& b) { return a + b; });
}

// The neighbour (self excluded) with the least value, the smaller id on ties; nullopt with no
// neighbour.
template <class T>
std::optional<std::pair<uint32_t, T>> arg_min_hood(const Field<T>& f) {
  std::optional<std::pair<uint32_t, T>> best;
  for (const auto& nv : f.nbrs) {
    if (!best || nv.second < best->second) best = nv;
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// State across rounds (rep)

// Values kept across rounds, by key. A key always holds the same type; asking for another type is
// a program error (std::bad_any_cast).
class RepStore {
 public:
  template <class T>
  const T* find(const std::string& key) const {
    auto it = values_.find(key);
    return it == values_.end() ? nullptr : &std::any_cast<const T&>(it->second);
  }
  template <class T>
  void set(const std::string& key, T value) {
    values_[key] = std::move(value);
  }
  size_t size() const { return values_.size(); }
  void clear() { values_.clear(); }

 private:
  std::map<std::string, std::any> values_;
};

// ---------------------------------------------------------------------------------------------
// One round

template <class E>
class Round {
 public:
  // An aligned neighbour: in this round's perception and with an export in the table.
  struct Neighbour {
    uint32_t id = 0;
    Vec2 rel;              // x_u - x_v as sensed now
    double range = 0.0;    // |rel|
    const E* value = nullptr;  // its latest export (the previous round's)
  };

  // Aligns the perception's neighbours with the table. Neighbours without an export in the table,
  // with non-finite relative vectors, or equal to self are left out.
  Round(const Perception& p, const NeighbourTable<E>& table, RepStore& reps)
      : perception_(p), reps_(reps) {
    for (const NeighbourSense& s : p.neighbours) {
      if (s.id == p.agent_id || !vec::finite(s.rel)) continue;
      const TableEntry<E>* e = table.find(s.id);
      if (e == nullptr) continue;
      nbrs_.push_back(Neighbour{s.id, s.rel, vec::norm(s.rel), &e->value});
    }
    std::sort(nbrs_.begin(), nbrs_.end(), [](const Neighbour& a, const Neighbour& b) { return a.id < b.id; });
    // A perception listing a neighbour twice keeps the first sensing.
    nbrs_.erase(std::unique(nbrs_.begin(), nbrs_.end(),
                            [](const Neighbour& a, const Neighbour& b) { return a.id == b.id; }),
                nbrs_.end());
  }

  uint32_t self_id() const { return perception_.agent_id; }
  const Perception& perception() const { return perception_; }
  const std::vector<Neighbour>& neighbours() const { return nbrs_; }
  // The aligned neighbour `id`, or nullptr.
  const Neighbour* neighbour(uint32_t id) const {
    for (const Neighbour& n : nbrs_)
      if (n.id == id) return &n;
    return nullptr;
  }

  // nbr: `self` at this device, get(export of u) at each aligned neighbour u.
  template <class T, class Get>
  Field<T> nbr(T self, Get get) const {
    Field<T> f;
    f.self = std::move(self);
    f.nbrs.reserve(nbrs_.size());
    for (const Neighbour& n : nbrs_) f.nbrs.emplace_back(n.id, static_cast<T>(get(*n.value)));
    return f;
  }
  // nbrRange: distance to each neighbour (0 at self).
  Field<double> nbr_range() const {
    Field<double> f;
    for (const Neighbour& n : nbrs_) f.nbrs.emplace_back(n.id, n.range);
    return f;
  }
  // nbrVector: x_u - x_v for each neighbour ((0, 0) at self).
  Field<Vec2> nbr_vector() const {
    Field<Vec2> f;
    for (const Neighbour& n : nbrs_) f.nbrs.emplace_back(n.id, n.rel);
    return f;
  }

  // rep: value = update(previous value of `key`, or init in the first round); kept for the next.
  template <class T, class Update>
  T rep(const std::string& key, T init, Update update) {
    const T* prev = reps_.find<T>(key);
    T value = update(prev ? *prev : init);
    reps_.set(key, value);
    return value;
  }

 private:
  const Perception& perception_;
  RepStore& reps_;
  std::vector<Neighbour> nbrs_;
};

// ---------------------------------------------------------------------------------------------
// Building blocks

// gradient: distance to the nearest source along the neighbourhood graph, with `metric` as the
// edge length. 0 at a source; otherwise min over neighbours of d_u + metric_u; +inf when no
// neighbour has a finite distance. `distance_of(export)` reads d_u from a neighbour's export.
template <class E, class GetD>
double gradient(const Round<E>& r, bool source, GetD distance_of, const Field<double>& metric) {
  if (source) return 0.0;
  const Field<double> d = r.nbr(0.0, distance_of);
  return min_hood(map_hood(d, metric, [](double du, double m) { return du + m; }));
}
template <class E, class GetD>
double gradient(const Round<E>& r, bool source, GetD distance_of) {
  return gradient(r, source, distance_of, r.nbr_range());
}

// Result of G at one device: its distance, its value, and the neighbour it took them from.
template <class T>
struct Cast {
  double distance = kInfinity;
  T value{};
  uint32_t from = kNoId;  // kNoId at a source or when no source is reachable
};

// G (gradient-cast): a source gets d = 0 and value = init; any other device takes the neighbour u
// minimising d_u + metric_u (the smaller id on ties) and gets d = d_u + metric_u and
// value = acc(value_u, u), with u the Round<E>::Neighbour. With no source reachable, d = +inf and
// value = init. distance_of / value_of read d_u / value_u from a neighbour's export.
template <class T, class E, class GetD, class GetV, class Acc>
Cast<T> G(const Round<E>& r, bool source, const T& init, GetD distance_of, GetV value_of, Acc acc,
          const Field<double>& metric) {
  Cast<T> out;
  out.value = init;
  if (source) {
    out.distance = 0.0;
    return out;
  }
  const Field<double> d = r.nbr(0.0, distance_of);
  const auto best = arg_min_hood(map_hood(d, metric, [](double du, double m) { return du + m; }));
  if (!best || !std::isfinite(best->second)) return out;
  const auto* u = r.neighbour(best->first);
  out.distance = best->second;
  out.value = acc(static_cast<T>(value_of(*u->value)), *u);
  out.from = u->id;
  return out;
}
template <class T, class E, class GetD, class GetV, class Acc>
Cast<T> G(const Round<E>& r, bool source, const T& init, GetD distance_of, GetV value_of, Acc acc) {
  return G<T>(r, source, init, distance_of, value_of, acc, r.nbr_range());
}

// The parent of a device along a potential: the neighbour with the least potential (the smaller
// id on ties) if it is lower than the device's own, else kNoId.
uint32_t find_parent(const Field<double>& potential);

// Result of C at one device: the accumulated value and the parent it flows to.
template <class T>
struct Collect {
  T value{};
  uint32_t parent = kNoId;
};

// C (converge-cast): value = local accumulated (acc) with the values of the neighbours whose
// parent is this device, in ascending id order; parent = find_parent(potential). `potential` holds
// this device's potential and the neighbours' (from their exports); parent_of / value_of read a
// neighbour's exported parent and value. Values reach a root (a device with no parent) in as many
// rounds as the tree is deep.
template <class T, class E, class GetParent, class GetV, class Acc>
Collect<T> C(const Round<E>& r, const Field<double>& potential, const T& local, GetParent parent_of,
             GetV value_of, Acc acc) {
  Collect<T> out;
  out.parent = find_parent(potential);
  out.value = local;
  for (const auto& n : r.neighbours()) {
    if (static_cast<uint32_t>(parent_of(*n.value)) == r.self_id())
      out.value = acc(out.value, static_cast<T>(value_of(*n.value)));
  }
  return out;
}

}  // namespace firl::agent
