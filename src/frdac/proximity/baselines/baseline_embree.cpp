/// @file baseline_embree.cpp
/// Embree 3 baseline: rtcPointQuery with REFIT; k spheres cover the segment and share the bound;
/// the callback runs the exact double segment-triangle test on our own vertex copy.

#include <embree3/rtcore.h>

#include <cmath>
#include <stdexcept>

#include "frdac/proximity/baselines/baselines.hpp"
#include "frdac/proximity/segment_triangle.hpp"

namespace frdac::proximity::baselines {
namespace {

struct Ctx {
  const std::vector<Vec3>* V;
  const std::vector<Tri>* T;
  Vec3 p0, p1;
  double half;   // half-length of the current sub-segment
  double best;   // axis distance
  int tri;
  SegTriResult st;
};

bool point_query_cb(RTCPointQueryFunctionArguments* args) {
  auto* c = static_cast<Ctx*>(args->userPtr);
  const Tri& t = (*c->T)[args->primID];
  const SegTriResult r = segment_triangle_exact(c->p0, c->p1, (*c->V)[t[0]], (*c->V)[t[1]], (*c->V)[t[2]]);
  const double d = std::sqrt(r.sq_distance);
  if (d < c->best) {
    c->best = d;
    c->tri = static_cast<int>(args->primID);
    c->st = r;
    // float culling: inflate slightly so rounding never culls the exact minimiser
    args->query->radius = static_cast<float>((c->half + d) * (1.0 + 1e-6) + 1e-9);
    return true;
  }
  return false;
}

class EmbreeRefit final : public Method {
 public:
  explicit EmbreeRefit(int k) : k_(k) {}
  ~EmbreeRefit() override {
    if (scene_) rtcReleaseScene(scene_);
    if (geom_) rtcReleaseGeometry(geom_);
    if (dev_) rtcReleaseDevice(dev_);
  }
  [[nodiscard]] std::string name() const override { return "embree"; }
  [[nodiscard]] std::string notes() const override {
    return "Embree 3.13 rtcPointQuery, device threads=1, scene DYNAMIC + LOW, geometry REFIT (rtcCommitScene per "
           "frame), " + std::to_string(k_) + " spheres covering the segment sharing the bound, exact double "
           "segment-triangle test in the callback, warm start from the previous triangle";
  }
  void build(const TriangleMesh& rest) override {
    T_ = rest.triangles;
    V_ = rest.vertices;
    dev_ = rtcNewDevice("threads=1");
    if (!dev_) throw std::runtime_error("embree: rtcNewDevice failed");
    rtcSetDeviceMemoryMonitorFunction(dev_, count_bytes, &device_bytes_);
    scene_ = rtcNewScene(dev_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_LOW);
    geom_ = rtcNewGeometry(dev_, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom_, RTC_BUILD_QUALITY_REFIT);
    vb_ = static_cast<float*>(rtcSetNewGeometryBuffer(geom_, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                      3 * sizeof(float), V_.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom_, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), T_.size()));
    for (std::size_t i = 0; i < T_.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(T_[i][k]);
    write_vertices();
    rtcCommitGeometry(geom_);
    rtcAttachGeometry(scene_, geom_);
    rtcCommitScene(scene_);
  }
  void update(const std::vector<Vec3>& V, const Mat3&, const Vec3&) override {
    V_ = V;
    write_vertices();
    rtcUpdateGeometryBuffer(geom_, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(geom_);
    rtcCommitScene(scene_);
  }
  /// The device's allocations (buffers, BVH) by its memory monitor, plus our vertex and index copies.
  [[nodiscard]] std::int64_t reported_bytes() const override {
    return device_bytes_ + static_cast<std::int64_t>(V_.capacity() * sizeof(Vec3) + T_.capacity() * sizeof(Tri));
  }
  BaselineResult query(const Capsule& c) override {
    Ctx ctx{&V_, &T_, c.p0, c.p1, 0.0, std::numeric_limits<double>::infinity(), -1, {}};
    if (last_ >= 0) {
      const Tri& t = T_[last_];
      ctx.st = segment_triangle_exact(c.p0, c.p1, V_[t[0]], V_[t[1]], V_[t[2]]);
      ctx.best = std::sqrt(ctx.st.sq_distance);
      ctx.tri = last_;
    }
    const Vec3 u = c.p1 - c.p0;
    const double half = 0.5 * u.norm() / k_;
    for (int j = 0; j < k_; ++j) {
      const Vec3 m = c.p0 + ((j + 0.5) / k_) * u;
      ctx.half = half;
      RTCPointQuery q;
      q.x = static_cast<float>(m[0]);
      q.y = static_cast<float>(m[1]);
      q.z = static_cast<float>(m[2]);
      q.time = 0.f;
      q.radius = std::isfinite(ctx.best) ? static_cast<float>((half + ctx.best) * (1.0 + 1e-6) + 1e-9)
                                         : std::numeric_limits<float>::infinity();
      RTCPointQueryContext pc;
      rtcInitPointQueryContext(&pc);
      rtcPointQuery(scene_, &q, &pc, point_query_cb, &ctx);
    }
    last_ = ctx.tri;
    return {ctx.best - c.radius, ctx.tri, ctx.st.on_segment, ctx.st.on_triangle};
  }

 private:
  void write_vertices() {
    for (std::size_t i = 0; i < V_.size(); ++i)
      for (int k = 0; k < 3; ++k) vb_[3 * i + k] = static_cast<float>(V_[i][k]);
  }
  int k_;
  std::vector<Tri> T_;
  std::vector<Vec3> V_;
  RTCDevice dev_ = nullptr;
  RTCScene scene_ = nullptr;
  RTCGeometry geom_ = nullptr;
  float* vb_ = nullptr;
  int last_ = -1;
  std::int64_t device_bytes_ = 0;
  static bool count_bytes(void* user, ssize_t bytes, bool /*post*/) {
    *static_cast<std::int64_t*>(user) += static_cast<std::int64_t>(bytes);
    return true;  // never refuse an allocation
  }
};

}  // namespace

std::unique_ptr<Method> make_embree(int spheres) { return std::make_unique<EmbreeRefit>(spheres); }

}  // namespace frdac::proximity::baselines
