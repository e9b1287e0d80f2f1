// Micro-benchmarks of the geometry core: mesh/cloud I/O throughput and closest-point primitives.
// Run: build/<dir>/bench/core/bench_core [--benchmark_filter=...]

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>

#include "frdac/core/closest_point.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"

namespace frdac {
namespace {

/// UV sphere of radius 0.05 m: 2 * slices * (stacks - 1) triangles (350 x 176 -> 122,500, close to
/// the paper's 122,806-triangle model), with vertex normals and labels.
const TriangleMesh& sphere() {
  static const TriangleMesh m = [] {
    const int slices = 350, stacks = 176;
    TriangleMesh s;
    s.vertices.emplace_back(0, 0, 0.05);
    for (int i = 1; i < stacks; ++i) {
      const double th = std::numbers::pi * i / stacks;
      for (int j = 0; j < slices; ++j) {
        const double ph = 2.0 * std::numbers::pi * j / slices;
        s.vertices.emplace_back(0.05 * std::sin(th) * std::cos(ph), 0.05 * std::sin(th) * std::sin(ph), 0.05 * std::cos(th));
      }
    }
    s.vertices.emplace_back(0, 0, -0.05);
    const int south = static_cast<int>(s.vertices.size()) - 1;
    auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
    for (int j = 0; j < slices; ++j) s.triangles.emplace_back(0, ring(1, j), ring(1, j + 1));
    for (int i = 1; i + 1 < stacks; ++i)
      for (int j = 0; j < slices; ++j) {
        s.triangles.emplace_back(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
        s.triangles.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
      }
    for (int j = 0; j < slices; ++j) s.triangles.emplace_back(south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
    for (std::size_t i = 0; i < s.vertices.size(); ++i) {
      s.vertex_normals.push_back(s.vertices[i].normalized());
      s.labels.push_back(static_cast<std::uint8_t>(i % 11));
    }
    return s;
  }();
  return m;
}

std::string temp_path(const std::string& name) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("frdac_bench_core_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return (dir / name).string();
}

void report(benchmark::State& state, const std::string& path) {
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * bytes);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * sphere().num_triangles()));
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["triangles"] = static_cast<double>(sphere().num_triangles());
}

void BM_WriteMesh(benchmark::State& state, const std::string& name, Encoding enc) {
  const TriangleMesh& m = sphere();
  const std::string p = temp_path(name);
  for (auto _ : state) write_mesh(p, m, enc);
  report(state, p);
}

void BM_ReadMesh(benchmark::State& state, const std::string& name, Encoding enc) {
  const std::string p = temp_path(name);
  write_mesh(p, sphere(), enc);
  for (auto _ : state) {
    TriangleMesh r = read_mesh(p);
    benchmark::DoNotOptimize(r.vertices.data());
  }
  report(state, p);
}

BENCHMARK_CAPTURE(BM_WriteMesh, ply_binary, std::string("s_b.ply"), Encoding::Binary)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadMesh, ply_binary, std::string("s_b.ply"), Encoding::Binary)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteMesh, stl_binary, std::string("s_b.stl"), Encoding::Binary)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadMesh, stl_binary, std::string("s_b.stl"), Encoding::Binary)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteMesh, ply_ascii, std::string("s_a.ply"), Encoding::Ascii)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadMesh, ply_ascii, std::string("s_a.ply"), Encoding::Ascii)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteMesh, stl_ascii, std::string("s_a.stl"), Encoding::Ascii)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadMesh, stl_ascii, std::string("s_a.stl"), Encoding::Ascii)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteMesh, obj, std::string("s.obj"), Encoding::Ascii)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadMesh, obj, std::string("s.obj"), Encoding::Ascii)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- closest-point primitives
struct Cases {
  static constexpr std::size_t kN = 4096;  // fits in L2, cycles through varied configurations
  std::vector<Vec3> a, b, c, d, e;
  Cases() {
    Rng rng(derive_seed(1, 0));
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (auto* v : {&a, &b, &c, &d, &e})
      for (std::size_t i = 0; i < kN; ++i) v->emplace_back(u(rng), u(rng), u(rng));
  }
};
const Cases& cases() {
  static const Cases c;
  return c;
}

void BM_PointTriangle(benchmark::State& state) {
  const Cases& k = cases();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(closest_point_triangle(k.a[i], k.b[i], k.c[i], k.d[i]));
    i = (i + 1) & (Cases::kN - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
void BM_SegmentSegment(benchmark::State& state) {
  const Cases& k = cases();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(closest_segment_segment(k.a[i], k.b[i], k.c[i], k.d[i]));
    i = (i + 1) & (Cases::kN - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
void BM_SegmentTriangle(benchmark::State& state) {
  const Cases& k = cases();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(closest_segment_triangle(k.a[i], k.b[i], k.c[i], k.d[i], k.e[i]));
    i = (i + 1) & (Cases::kN - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
void BM_PointSegmentParam(benchmark::State& state) {
  const Cases& k = cases();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(closest_point_segment_param(k.a[i], k.b[i], k.c[i]));
    i = (i + 1) & (Cases::kN - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
/// Tool-near-tissue configuration: both segment endpoints over the face, same side.
void BM_SegmentTriangleOverFace(benchmark::State& state) {
  const Cases& k = cases();
  std::vector<Vec3> s0, s1;
  for (std::size_t i = 0; i < Cases::kN; ++i) {
    const Vec3 n = (k.b[i] - k.a[i]).cross(k.c[i] - k.a[i]).normalized();
    const Vec3 g = (k.a[i] + k.b[i] + k.c[i]) / 3.0;
    s0.push_back(g + 0.2 * (k.a[i] - g) + 0.1 * n);
    s1.push_back(g + 0.2 * (k.b[i] - g) + 0.3 * n);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(closest_segment_triangle(s0[i], s1[i], k.a[i], k.b[i], k.c[i]));
    i = (i + 1) & (Cases::kN - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_SegmentTriangleOverFace);
BENCHMARK(BM_PointTriangle);
BENCHMARK(BM_SegmentSegment);
BENCHMARK(BM_SegmentTriangle);
BENCHMARK(BM_PointSegmentParam);

}  // namespace
}  // namespace frdac

BENCHMARK_MAIN();
