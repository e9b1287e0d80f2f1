#pragma once
/// @file fuzz_common.hpp
/// Shared by the libFuzzer harnesses (fuzz_<name>.cpp) and their replay driver (replay_main.cpp).
///
/// Contract of every harness `LLVMFuzzerTestOneInput(data, size)`:
///  - feeds the bytes to one parser; the parser's documented error (IoError, ConfigError, a status)
///    is the expected outcome for malformed input and is swallowed;
///  - anything else is a finding: another exception type escapes (std::terminate aborts), a
///    sanitizer report, a hang (libFuzzer -timeout), a huge allocation (-rss_limit_mb), or a broken
///    output invariant checked with FRDAC_FUZZ_CHECK (prints the condition, then aborts);
///  - returns 0; keeps no state between calls.

#include <cstdio>
#include <cstdlib>
#include <string>

#include "frdac/core/types.hpp"

/// Aborts with the failed condition when an output invariant does not hold (a finding).
#define FRDAC_FUZZ_CHECK(cond)                                                              \
  do {                                                                                      \
    if (!(cond)) {                                                                          \
      std::fprintf(stderr, "%s:%d: invariant violated: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                         \
    }                                                                                       \
  } while (false)

namespace frdac::fuzz {

/// Structural invariants of a mesh returned by a reader: at least one vertex and one triangle,
/// finite vertices, indices in range, normals and labels absent or one per vertex and finite.
inline void check_mesh(const TriangleMesh& m) {
  FRDAC_FUZZ_CHECK(!m.vertices.empty());
  FRDAC_FUZZ_CHECK(!m.triangles.empty());
  for (const Vec3& v : m.vertices) FRDAC_FUZZ_CHECK(v.allFinite());
  const auto n = static_cast<long long>(m.vertices.size());
  for (const Tri& t : m.triangles)
    for (int k = 0; k < 3; ++k) FRDAC_FUZZ_CHECK(t[k] >= 0 && t[k] < n);
  FRDAC_FUZZ_CHECK(m.vertex_normals.empty() || m.vertex_normals.size() == m.vertices.size());
  for (const Vec3& v : m.vertex_normals) FRDAC_FUZZ_CHECK(v.allFinite());
  FRDAC_FUZZ_CHECK(m.labels.empty() || m.labels.size() == m.vertices.size());
}

/// Structural invariants of a cloud returned by a reader: at least one point, finite points,
/// normals absent or one per point and finite.
inline void check_cloud(const PointCloud& c) {
  FRDAC_FUZZ_CHECK(!c.points.empty());
  for (const Vec3& p : c.points) FRDAC_FUZZ_CHECK(p.allFinite());
  FRDAC_FUZZ_CHECK(c.normals.empty() || c.normals.size() == c.points.size());
  for (const Vec3& v : c.normals) FRDAC_FUZZ_CHECK(v.allFinite());
}

}  // namespace frdac::fuzz
