/// @file simd.cpp
/// CPU feature detection and the resolution of the kernels' path (see simd.hpp).
#include "frdac/core/simd.hpp"

#include <cstdlib>
#include <cstring>
#include <mutex>

#ifndef FRDAC_SIMD_BUILD
#define FRDAC_SIMD_BUILD "auto"
#endif

namespace frdac::simd {
namespace detail {
std::atomic<int> g_active{-1};
}  // namespace detail

namespace {
std::mutex g_mutex;
std::string g_resolution;  // guarded by g_mutex

// Parses "auto" / "portable" / "avx2"; -1 = auto, -2 = unknown.
int parse(const char* s) {
  if (s == nullptr || *s == '\0' || std::strcmp(s, "auto") == 0) return -1;
  if (std::strcmp(s, "portable") == 0) return static_cast<int>(Isa::Portable);
  if (std::strcmp(s, "avx2") == 0) return static_cast<int>(Isa::Avx2);
  return -2;
}
}  // namespace

const char* to_string(Isa isa) { return isa == Isa::Avx2 ? "avx2" : "portable"; }

Isa cpu_best() {
#if FRDAC_SIMD_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Isa::Avx2;
#endif
  return Isa::Portable;
}

Isa detail::resolve() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  const int done = g_active.load(std::memory_order_relaxed);
  if (done >= 0) return static_cast<Isa>(done);
  const Isa cpu = cpu_best();
  Isa isa = cpu;
  std::string note;
  auto apply = [&](const char* what, const char* value) {
    const int r = parse(value);
    if (r == -2) {
      note += std::string(", ") + what + " '" + value + "' unknown (auto | portable | avx2): ignored";
    } else if (r >= 0) {
      if (r > static_cast<int>(cpu))
        note += std::string(", ") + what + " asks for " + value + " which this CPU lacks: ignored";
      else
        isa = static_cast<Isa>(r);
    }
  };
  apply("build FRDAC_SIMD", FRDAC_SIMD_BUILD);
  const char* env = std::getenv("FRDAC_SIMD");
  apply("FRDAC_SIMD", env);
  g_resolution = std::string(to_string(isa)) + " (cpu " + to_string(cpu) + ", build " + FRDAC_SIMD_BUILD +
                 ", FRDAC_SIMD " + (env ? std::string(env) : std::string("unset")) + note + ")";
  g_active.store(static_cast<int>(isa), std::memory_order_relaxed);
  return isa;
}

std::string resolution() {
  active();
  const std::lock_guard<std::mutex> lock(g_mutex);
  return g_resolution;
}

bool set_active(Isa isa) {
  active();
  if (static_cast<int>(isa) > static_cast<int>(cpu_best())) return false;
  const std::lock_guard<std::mutex> lock(g_mutex);
  detail::g_active.store(static_cast<int>(isa), std::memory_order_relaxed);
  g_resolution = std::string(to_string(isa)) + " (set by the program; cpu " + to_string(cpu_best()) + ")";
  return true;
}

}  // namespace frdac::simd
