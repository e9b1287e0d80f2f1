#pragma once
// Shared, lazily generated phantoms for the phantom tests (generation takes ~1 s each).
#include <map>
#include <utility>

#include "frdac/phantom/phantom.hpp"

namespace frdac::phantom::test {

inline const TriangleMesh& phantom(std::size_t triangles, std::uint64_t seed = 0) {
  static std::map<std::pair<std::size_t, std::uint64_t>, TriangleMesh> cache;
  auto key = std::make_pair(triangles, seed);
  auto it = cache.find(key);
  if (it == cache.end()) {
    PhantomConfig c;
    c.triangles = triangles;
    c.seed = seed;
    it = cache.emplace(key, generate_phantom(c)).first;
  }
  return it->second;
}

}  // namespace frdac::phantom::test
