/// @file simd.hpp
/// Run-time choice of the instruction set for the ISA-dependent kernels (DIBS prefilter, sphere
/// refit, vertex copy; BCPD; the FPFH pairs and the robust solver's pair kernels). Why: a build without `-march` (what `find_package` users get) must run the
/// same fast kernels as a build with it; the kernels are compiled for both paths in every x86-64
/// build and one is picked once, from the CPU's features.
///
/// Contract:
/// - `Isa::Portable` is plain C++ and runs on any CPU (aarch64 included); `Isa::Avx2` needs x86-64
///   with AVX2 and FMA (x86-64-v3).
/// - `active()` is the path the kernels take. It is resolved on first use: the best the CPU has,
///   capped by the build's `FRDAC_SIMD` CMake option (auto | portable | avx2) and then by the
///   environment variable `FRDAC_SIMD` (auto | portable | avx2). A request the CPU cannot run, or
///   an unknown value, falls back to the best the CPU has and says so in `resolution()`.
/// - Both paths give the same certified answers (DIBS distance and closest triangle); the float
///   prefilter and the refit's sphere radii differ by rounding only (docs/proximity.md, "SIMD").
/// - `set_active` is for tests and benchmarks: it switches the path for the whole process and
///   returns false (leaving the path unchanged) when the CPU cannot run the request. Not to be
///   called while another thread runs a kernel.
#pragma once

#include <atomic>
#include <string>

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__))
#define FRDAC_SIMD_X86 1
/// Marks a function compiled for x86-64-v3 (AVX2 + FMA) whatever the translation unit's flags.
/// It may only be called when `simd::active() == simd::Isa::Avx2`.
#define FRDAC_TARGET_AVX2 __attribute__((target("avx2,fma")))
#else
#define FRDAC_SIMD_X86 0
#define FRDAC_TARGET_AVX2
#endif

namespace frdac::simd {

enum class Isa : int { Portable = 0, Avx2 = 1 };

/// "portable" or "avx2".
const char* to_string(Isa isa);

/// The best path this CPU runs (Portable on non-x86 builds).
Isa cpu_best();

namespace detail {
extern std::atomic<int> g_active;  // -1 until resolved
Isa resolve();
}  // namespace detail

/// The path the kernels take (see the contract above). One relaxed atomic load after the first call.
inline Isa active() {
  const int v = detail::g_active.load(std::memory_order_relaxed);
  return v < 0 ? detail::resolve() : static_cast<Isa>(v);
}

/// True when the AVX2 kernels are to be used.
inline bool avx2() { return FRDAC_SIMD_X86 && active() == Isa::Avx2; }

/// How `active()` was chosen, one line (e.g. "avx2 (cpu avx2, build auto, FRDAC_SIMD unset)").
std::string resolution();

/// Switches the path (tests, benchmarks). False, and no change, if the CPU cannot run `isa`.
bool set_active(Isa isa);

}  // namespace frdac::simd
