#pragma once
// Plain data shared by the whole core: positions are one particle per column.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace sphx {

using Vec3 = Eigen::Vector3d;
using Positions = Eigen::Matrix3Xd;
using ParticleId = std::uint32_t;
using IdList = std::vector<ParticleId>;

// 0, 1, …, n−1: "every particle" as an explicit probe list.
IdList allParticles(std::size_t n);

}  // namespace sphx
