#pragma once

// Small integer hashing shared by the core and the simulator.

#include <cstdint>

namespace sightline::core {

/// splitmix64's output function (Steele, Lea and Flood 2014): a bijective
/// 64-bit mix whose every output bit depends on every input bit. Used for
/// order-free hashes of a column's voxels and for the simulator's seeded
/// lattice noise; not for anything that must resist an adversary.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace sightline::core
