// The per-tick paths allocate nothing: DissipativeController::update, RydenProxy::evaluate,
// VirtualSurgeon::update_target / step. Counts global operator new calls around them.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/control/virtual_surgeon.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace frdac::control {
namespace {

TEST(Allocation, PerTickPathsDoNotAllocate) {
  DissipativeController ctl;
  RydenProxy proxy(RydenConfig::realtime());
  std::vector<Vec3> cloud;
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 32; ++j) cloud.emplace_back(0.0032 * i - 0.05, 0.0032 * j - 0.05, 0.0);
  proxy.set_cloud(cloud);
  VirtualSurgeon vs;
  std::vector<Vec3> targets{Vec3(0.0, 0.0, 0.005), Vec3(0.05, 0.0, 0.005)};
  Vec3 tip(0.0, 0.0, 0.03);
  const long before = g_allocations.load();
  for (int k = 0; k < 500; ++k) {
    const auto tgt = vs.update_target(targets, tip);
    const auto pr = proxy.evaluate(tip);
    DissipativeInput in;
    in.d_min = tip.z();
    in.v_pen = Vec3::UnitZ();
    in.v_mov = tgt.v_mov;
    in.target_distance = tgt.distance;
    in.dx = Vec3(0.0, 0.0, -1e-5);
    const auto out = ctl.update(in);
    const auto s = vs.step(tip, tgt.target, pr.violation || out.flags != 0, out.force);
    tip += 0.1 * s.dx;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace frdac::control
