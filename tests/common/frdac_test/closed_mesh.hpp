// The topology of a closed, consistently oriented, genus-0 triangle mesh without degenerate or
// duplicate faces: what the phantom and the hand-made closed test meshes must both show.
#pragma once

#include <gtest/gtest.h>

#include "frdac/core/mesh_ops.hpp"

namespace frdac::mesh_checks {

inline void expect_closed_oriented_genus0(const TopologyReport& t) {
  EXPECT_TRUE(t.watertight());
  EXPECT_TRUE(t.edge_manifold());
  EXPECT_TRUE(t.vertex_manifold());
  EXPECT_TRUE(t.consistently_oriented());
  EXPECT_EQ(t.euler_characteristic, 2);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.degenerate_faces, 0u);
  EXPECT_EQ(t.duplicate_faces, 0u);
}

}  // namespace frdac::mesh_checks
