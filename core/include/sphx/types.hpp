#pragma once
// Plain data shared by the whole core: positions are one particle per column.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace sphx {

using Vec3 = Eigen::Vector3d;
using Positions = Eigen::Matrix3Xd;
using ParticleId = std::uint32_t;
using IdList = std::vector<ParticleId>;
// Positions laid out like `Positions` (x, y, z of each particle contiguous) in memory the core does not
// own: what the Python module hands over from a C-contiguous (n, 3) float64 array without a copy.
using PositionsView = Eigen::Map<const Positions>;

// Columns of positions kept alive by `owner`: either positions the core owns (own), or someone else's
// memory (borrow: a NumPy array, whose reference `owner` holds). Copying shares; nothing is copied.
class SharedPositions {
 public:
  SharedPositions() = default;
  static SharedPositions own(Positions p) {
    auto held = std::make_shared<const Positions>(std::move(p));
    SharedPositions s;
    s.m_data = held->data();
    s.m_n = held->cols();
    s.m_owner = std::move(held);
    return s;
  }
  // data holds 3n doubles, particle after particle; owner keeps it alive while any copy of this lives.
  static SharedPositions borrow(const double* data, std::size_t n, std::shared_ptr<const void> owner) {
    SharedPositions s;
    s.m_data = data;
    s.m_n = static_cast<Eigen::Index>(n);
    s.m_owner = std::move(owner);
    return s;
  }
  PositionsView view() const noexcept { return {m_data, 3, m_n}; }
  std::size_t size() const noexcept { return static_cast<std::size_t>(m_n); }
  const double* data() const noexcept { return m_data; }

 private:
  std::shared_ptr<const void> m_owner;
  const double* m_data = nullptr;
  Eigen::Index m_n = 0;
};

// 0, 1, …, n−1: "every particle" as an explicit probe list.
IdList allParticles(std::size_t n);

}  // namespace sphx
