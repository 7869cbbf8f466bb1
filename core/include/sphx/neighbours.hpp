#pragma once
// Neighbour search over a fixed particle set: nanoflann's kd-tree, wrapped here once so that no
// other file sees its (version-dependent) API.
#include <memory>
#include <vector>

#include "sphx/types.hpp"

namespace sphx {

struct Neighbour {
  ParticleId index;
  double dist2;  // squared distance to the query point
};

class NeighbourIndex {
 public:
  // Takes the points (one per column) and builds the tree on the first search; the index keeps them
  // alive (own or borrowed, never copied).
  explicit NeighbourIndex(SharedPositions points);
  explicit NeighbourIndex(Positions points) : NeighbourIndex(SharedPositions::own(std::move(points))) {}
  ~NeighbourIndex();
  NeighbourIndex(NeighbourIndex&&) noexcept;
  NeighbourIndex& operator=(NeighbourIndex&&) noexcept;
  NeighbourIndex(const NeighbourIndex&) = delete;
  NeighbourIndex& operator=(const NeighbourIndex&) = delete;

  PositionsView points() const noexcept;
  std::size_t size() const noexcept;

  // Every point with |p − centre| < radius (strictly), in tree order; `out` is cleared first.
  void withinRadius(const Vec3& centre, double radius, std::vector<Neighbour>& out) const;
  // The min(k, size) points nearest to centre, nearest first (a point at the centre included).
  void nearest(const Vec3& centre, std::size_t k, std::vector<Neighbour>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace sphx
