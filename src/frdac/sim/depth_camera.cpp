#include "frdac/sim/depth_camera.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "frdac/core/rng.hpp"
#include "frdac/core/timer.hpp"

namespace frdac::sim {

namespace {
constexpr unsigned kTissueId = 0;
constexpr unsigned kToolId = 1;
constexpr unsigned kFiducialId = 2;
constexpr std::uint8_t kNoHit = 255;
constexpr double kDeg = std::numbers::pi / 180.0;

// theta / (pi/2 - theta), bounded for theta -> pi/2.
double angle_ratio(double theta) {
  return theta / std::max(0.5 * std::numbers::pi - theta, 1e-6);
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// CameraConfig

double CameraConfig::focal_px() const { return 0.5 * width / std::tan(0.5 * hfov_deg * kDeg); }
double CameraConfig::native_focal_px() const { return 0.5 * native_width / std::tan(0.5 * hfov_deg * kDeg); }

double CameraConfig::sigma_axial(double z, double theta) const {
  const double r = angle_ratio(theta);
  return sigma_z_ref * (z / z_ref) * (z / z_ref) * (1.0 + k_theta * r * r);
}

double CameraConfig::sigma_lateral(double z, double theta) const {
  return (lateral_sigma_px + lateral_theta_px * angle_ratio(theta)) * z / native_focal_px();
}

double CameraConfig::grazing_keep_probability(double theta) const {
  const double a = theta / kDeg;
  if (a <= grazing_keep_deg) return 1.0;
  if (a >= grazing_drop_deg) return 0.0;
  return (grazing_drop_deg - a) / (grazing_drop_deg - grazing_keep_deg);
}

std::string CameraConfig::validate() const {
  if (width <= 0 || height <= 0) return "camera resolution must be positive (got " + std::to_string(width) + "x" + std::to_string(height) + ")";
  if (native_width <= 0) return "native_width must be positive";
  if (static_cast<long long>(width) * height > (1LL << 26)) return "camera resolution too large";
  if (!(hfov_deg > 0.0 && hfov_deg < 179.0)) return "hfov_deg must be in (0, 179)";
  if (!(z_min >= 0.0 && z_max > z_min)) return "depth range must satisfy 0 <= z_min < z_max";
  if (!(sigma_z_ref >= 0.0) || !(z_ref > 0.0) || !(k_theta >= 0.0)) return "axial noise parameters must be >= 0 (z_ref > 0)";
  if (!(lateral_sigma_px >= 0.0) || !(lateral_theta_px >= 0.0)) return "lateral noise parameters must be >= 0";
  if (!(quantisation >= 0.0)) return "quantisation must be >= 0";
  if (!(grazing_keep_deg >= 0.0 && grazing_drop_deg > grazing_keep_deg)) return "grazing angles must satisfy 0 <= keep < drop";
  if (!(random_dropout >= 0.0 && random_dropout <= 1.0)) return "random_dropout must be in [0, 1]";
  if (!(outlier_fraction >= 0.0 && outlier_fraction <= 1.0) || !(outlier_range >= 0.0)) return "outlier parameters out of range";
  if (!(flying_jump > 0.0)) return "flying_jump must be > 0";
  if (!(flying_blend_probability >= 0.0 && flying_blend_probability <= 1.0))
    return "flying_blend_probability must be in [0, 1]";
  if (!std::isfinite(baseline)) return "baseline must be finite";
  if (tool.segments < 3 || !(tool.shaft_radius > 0.0) || !(tool.jaw_length > 0.0)) return "tool geometry invalid";
  if (build_threads < 1) return "build_threads must be >= 1";
  return {};
}

void CameraConfig::scale_noise(double k) {
  k = std::max(k, 0.0);
  sigma_z_ref *= k;
  lateral_sigma_px *= k;
  lateral_theta_px *= k;
  quantisation *= k;
  translucency_bias *= k;
  outlier_fraction = std::min(1.0, outlier_fraction * k);
}

const char* to_string(CaptureStatus s) {
  switch (s) {
    case CaptureStatus::Ok: return "ok";
    case CaptureStatus::NoHits: return "no_hits";
    case CaptureStatus::NoGeometry: return "no_geometry";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// FrameSchedule

double FrameSchedule::delivery_time(std::int64_t k) const {
  double j = 0.0;
  if (jitter > 0.0) {
    Rng rng(derive_seed(seed, static_cast<std::uint64_t>(k)));
    j = std::uniform_real_distribution<double>(-jitter, jitter)(rng);
  }
  return capture_time(k) + latency + j;
}

std::int64_t FrameSchedule::latest_delivered(double t) const {
  // Candidate: the newest frame whose earliest possible delivery is <= t.
  const double x = (t - phase - latency + jitter) / period;
  if (!std::isfinite(x)) return -1;
  std::int64_t k = static_cast<std::int64_t>(std::floor(x));
  // Deliveries are ordered (jitter < period/2): step back to the newest one already delivered.
  while (k >= 0 && delivery_time(k) > t) --k;
  return k;
}

std::string FrameSchedule::validate() const {
  if (!(period > 0.0)) return "frame period must be > 0";
  if (!(latency >= 0.0)) return "latency must be >= 0";
  if (!(jitter >= 0.0 && jitter < 0.5 * period)) return "jitter must be in [0, period/2)";
  return {};
}

// ---------------------------------------------------------------------------------------------
// DepthCamera

struct DepthCamera::Impl {
  CameraConfig cfg;
  Rigid3 T_world_camera;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  bool dirty = true;

  RTCGeometry tissue_geom = nullptr;
  float* tissue_vb = nullptr;
  std::vector<Vec3> tissue_v;
  std::vector<Tri> tissue_t;

  RTCGeometry tool_geom = nullptr;
  float* tool_vb = nullptr;
  TriangleMesh tool_mesh;
  bool tool_on = false;

  RTCGeometry fid_geom = nullptr;
  std::vector<Sphere> fiducials;

  // Per-pixel scratch (row-major).
  std::vector<double> depth;           // exact z of the first hit
  std::vector<float> cos_theta;        // |cos| of the incidence angle
  std::vector<std::uint8_t> src;       // HitSource or kNoHit
  std::vector<Vec3> normal_w;          // face normal at the hit (world), for optional output
  std::vector<double> ray_x, ray_y;    // normalised image coordinates of pixel centres

  ~Impl() {
    if (tissue_geom) rtcReleaseGeometry(tissue_geom);
    if (tool_geom) rtcReleaseGeometry(tool_geom);
    if (fid_geom) rtcReleaseGeometry(fid_geom);
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  void init_intrinsics() {
    const double f = cfg.focal_px();
    const double cx = 0.5 * cfg.width, cy = 0.5 * cfg.height;
    ray_x.resize(static_cast<std::size_t>(cfg.width));
    ray_y.resize(static_cast<std::size_t>(cfg.height));
    for (int c = 0; c < cfg.width; ++c) ray_x[static_cast<std::size_t>(c)] = (c + 0.5 - cx) / f;
    for (int r = 0; r < cfg.height; ++r) ray_y[static_cast<std::size_t>(r)] = (r + 0.5 - cy) / f;
    const auto n = static_cast<std::size_t>(cfg.width) * static_cast<std::size_t>(cfg.height);
    depth.assign(n, 0.0);
    cos_theta.assign(n, 0.0f);
    src.assign(n, kNoHit);
    normal_w.assign(n, Vec3::Zero());
  }

  static void write_vertices(float* vb, const std::vector<Vec3>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      vb[3 * i + 0] = static_cast<float>(v[i].x());
      vb[3 * i + 1] = static_cast<float>(v[i].y());
      vb[3 * i + 2] = static_cast<float>(v[i].z());
    }
  }

  void detach(RTCGeometry& g, unsigned id) {
    if (!g) return;
    rtcDetachGeometry(scene, id);
    rtcReleaseGeometry(g);
    g = nullptr;
    dirty = true;
  }

  RTCGeometry new_triangles(std::size_t nv, const std::vector<Tri>& tris, float** vb_out, RTCBuildQuality q) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    *vb_out = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), nv));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), tris.size()));
    for (std::size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + static_cast<std::size_t>(k)] = static_cast<unsigned>(tris[i][k]);
    rtcSetGeometryBuildQuality(g, q);
    return g;
  }

  // Exact (double) first-hit depth and unit face normal for a ray o + t d.
  bool refine_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& o, const Vec3& d,
                       double t_float, double& t, Vec3& n) const {
    n = (b - a).cross(c - a);
    const double nn = n.norm();
    if (!(nn > 0.0)) { t = t_float; n = -d.normalized(); return true; }
    n /= nn;
    const double den = n.dot(d);
    t = std::abs(den) > 1e-15 ? n.dot(a - o) / den : t_float;
    if (!std::isfinite(t) || std::abs(t - t_float) > 1e-3 * std::max(1.0, t_float)) t = t_float;
    return true;
  }

  void capture(double t_capture, std::uint64_t frame_index, CameraFrame& out);
  /// The pixel window [r0, r1) x [c0, c1) that can hit anything: the projection of the scene's
  /// bounding box when it lies entirely in front of the camera (exact culling), else the image.
  void visible_window(int& r0, int& r1, int& c0, int& c1) const;
  /// Pass 1: primary rays, the exact first-hit depth, source, incidence and normal per pixel.
  void primary_rays(int r0, int r1, int c0, int c1, CameraFrame& out);
  /// Pass 2: dropouts and noise, row by row with one random stream per row, into `out.cloud`.
  void dropouts_and_noise(int r0, int r1, int c0, int c1, std::uint64_t frame_index, CameraFrame& out);
};

DepthCamera::DepthCamera(const CameraConfig& config, const Rigid3& T_world_camera)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string why = config.validate(); !why.empty()) throw CameraError("DepthCamera: " + why);
  impl_->cfg = config;
  impl_->T_world_camera = T_world_camera;
  const std::string dev_cfg = "threads=" + std::to_string(config.build_threads);
  impl_->device = rtcNewDevice(dev_cfg.c_str());
  if (!impl_->device) throw CameraError("DepthCamera: cannot create the Embree device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_LOW);
  impl_->init_intrinsics();
}

DepthCamera::~DepthCamera() = default;
DepthCamera::DepthCamera(DepthCamera&&) noexcept = default;
DepthCamera& DepthCamera::operator=(DepthCamera&&) noexcept = default;

const CameraConfig& DepthCamera::config() const { return impl_->cfg; }
const Rigid3& DepthCamera::T_world_camera() const { return impl_->T_world_camera; }
void DepthCamera::set_T_world_camera(const Rigid3& T) { impl_->T_world_camera = T; }

std::string DepthCamera::set_tissue(const TriangleMesh& mesh) {
  if (std::string why = validate(mesh); !why.empty()) return why;
  auto& m = *impl_;
  m.detach(m.tissue_geom, kTissueId);
  m.tissue_v = mesh.vertices;
  m.tissue_t = mesh.triangles;
  m.tissue_geom = m.new_triangles(m.tissue_v.size(), m.tissue_t, &m.tissue_vb, RTC_BUILD_QUALITY_REFIT);
  Impl::write_vertices(m.tissue_vb, m.tissue_v);
  rtcCommitGeometry(m.tissue_geom);
  rtcAttachGeometryByID(m.scene, m.tissue_geom, kTissueId);
  m.dirty = true;
  return {};
}

bool DepthCamera::update_tissue(const std::vector<Vec3>& v) {
  auto& m = *impl_;
  if (!m.tissue_geom || v.size() != m.tissue_v.size() || !all_finite(v)) return false;
  std::copy(v.begin(), v.end(), m.tissue_v.begin());
  Impl::write_vertices(m.tissue_vb, m.tissue_v);
  rtcUpdateGeometryBuffer(m.tissue_geom, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(m.tissue_geom);
  m.dirty = true;
  return true;
}

void DepthCamera::clear_tissue() {
  impl_->detach(impl_->tissue_geom, kTissueId);
  impl_->tissue_v.clear();
  impl_->tissue_t.clear();
}

void DepthCamera::set_tool(const std::optional<ToolPose>& tool) {
  auto& m = *impl_;
  if (!tool || !((tool->rcm - tool->tip).norm() > m.cfg.tool.jaw_length) || !tool->rcm.allFinite() ||
      !tool->tip.allFinite()) {
    if (m.tool_geom && m.tool_on) { rtcDisableGeometry(m.tool_geom); rtcCommitGeometry(m.tool_geom); m.dirty = true; }
    m.tool_on = false;
    return;
  }
  m.tool_mesh = make_tool_mesh(*tool, m.cfg.tool);
  if (!m.tool_geom) {
    m.tool_geom = m.new_triangles(m.tool_mesh.vertices.size(), m.tool_mesh.triangles, &m.tool_vb, RTC_BUILD_QUALITY_REFIT);
    Impl::write_vertices(m.tool_vb, m.tool_mesh.vertices);
    rtcCommitGeometry(m.tool_geom);
    rtcAttachGeometryByID(m.scene, m.tool_geom, kToolId);
  } else {
    Impl::write_vertices(m.tool_vb, m.tool_mesh.vertices);
    rtcUpdateGeometryBuffer(m.tool_geom, RTC_BUFFER_TYPE_VERTEX, 0);
    if (!m.tool_on) rtcEnableGeometry(m.tool_geom);
    rtcCommitGeometry(m.tool_geom);
  }
  m.tool_on = true;
  m.dirty = true;
}

void DepthCamera::set_fiducials(const std::vector<Sphere>& spheres) {
  auto& m = *impl_;
  m.detach(m.fid_geom, kFiducialId);
  m.fiducials.clear();
  for (const auto& s : spheres)
    if (m.fiducials.size() < 2 && s.centre.allFinite() && s.radius > 0.0) m.fiducials.push_back(s);
  if (m.fiducials.empty()) return;
  m.fid_geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(m.fid_geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                         4 * sizeof(float), m.fiducials.size()));
  for (std::size_t i = 0; i < m.fiducials.size(); ++i) {
    vb[4 * i + 0] = static_cast<float>(m.fiducials[i].centre.x());
    vb[4 * i + 1] = static_cast<float>(m.fiducials[i].centre.y());
    vb[4 * i + 2] = static_cast<float>(m.fiducials[i].centre.z());
    vb[4 * i + 3] = static_cast<float>(m.fiducials[i].radius);
  }
  rtcCommitGeometry(m.fid_geom);
  rtcAttachGeometryByID(m.scene, m.fid_geom, kFiducialId);
  m.dirty = true;
}

CameraFrame DepthCamera::capture(double t, std::uint64_t frame_index) {
  CameraFrame f;
  capture(t, frame_index, f);
  return f;
}

void DepthCamera::capture(double t, std::uint64_t frame_index, CameraFrame& out) { impl_->capture(t, frame_index, out); }

void DepthCamera::Impl::visible_window(int& r0, int& r1, int& c0, int& c1) const {
  const int W = cfg.width, H = cfg.height;
  const Mat3 R = T_world_camera.linear();
  const Vec3 o = T_world_camera.translation();
  r0 = 0; r1 = H; c0 = 0; c1 = W;
  {
    RTCBounds b;
    rtcGetSceneBounds(scene, &b);
    const double f0 = cfg.focal_px();
    bool in_front = b.lower_x <= b.upper_x;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (int k = 0; k < 8 && in_front; ++k) {
      const Vec3 pw((k & 1) ? b.upper_x : b.lower_x, (k & 2) ? b.upper_y : b.lower_y, (k & 4) ? b.upper_z : b.lower_z);
      const Vec3 pc = R.transpose() * (pw - o);
      if (!(pc.z() > 1e-6)) { in_front = false; break; }
      const double u = f0 * pc.x() / pc.z() + 0.5 * W, v = f0 * pc.y() / pc.z() + 0.5 * H;
      umin = std::min(umin, u); umax = std::max(umax, u); vmin = std::min(vmin, v); vmax = std::max(vmax, v);
    }
    if (!(b.lower_x <= b.upper_x)) { r1 = 0; c1 = 0; }   // empty scene
    else if (in_front) {
      c0 = static_cast<int>(std::clamp(std::floor(umin) - 2.0, 0.0, static_cast<double>(W)));
      c1 = static_cast<int>(std::clamp(std::ceil(umax) + 2.0, 0.0, static_cast<double>(W)));
      r0 = static_cast<int>(std::clamp(std::floor(vmin) - 2.0, 0.0, static_cast<double>(H)));
      r1 = static_cast<int>(std::clamp(std::ceil(vmax) + 2.0, 0.0, static_cast<double>(H)));
    }
  }
}

void DepthCamera::Impl::primary_rays(int r0, int r1, int c0, int c1, CameraFrame& out) {
  const int W = cfg.width;
  const Mat3 R = T_world_camera.linear();
  const Vec3 o = T_world_camera.translation();
  const Vec3f of = o.cast<float>();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (int r = r0; r < r1; ++r) {
    const double yr = ray_y[static_cast<std::size_t>(r)];
    for (int c = c0; c < c1; ++c) {
      const std::size_t idx = static_cast<std::size_t>(r) * static_cast<std::size_t>(W) + static_cast<std::size_t>(c);
      const Vec3 d = R * Vec3(ray_x[static_cast<std::size_t>(c)], yr, 1.0);   // t along d == depth z
      RTCRayHit rh;
      rh.ray.org_x = of.x(); rh.ray.org_y = of.y(); rh.ray.org_z = of.z();
      rh.ray.dir_x = static_cast<float>(d.x()); rh.ray.dir_y = static_cast<float>(d.y()); rh.ray.dir_z = static_cast<float>(d.z());
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.flags = 0;
      rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      ++out.hits;
      double t = rh.ray.tfar;
      Vec3 n;
      const unsigned prim = rh.hit.primID;
      std::uint8_t s = kNoHit;
      if (rh.hit.geomID == kTissueId) {
        const Tri& tr = tissue_t[prim];
        refine_triangle(tissue_v[static_cast<std::size_t>(tr[0])], tissue_v[static_cast<std::size_t>(tr[1])],
                        tissue_v[static_cast<std::size_t>(tr[2])], o, d, rh.ray.tfar, t, n);
        s = static_cast<std::uint8_t>(HitSource::Tissue);
      } else if (rh.hit.geomID == kToolId) {
        const Tri& tr = tool_mesh.triangles[prim];
        refine_triangle(tool_mesh.vertices[static_cast<std::size_t>(tr[0])], tool_mesh.vertices[static_cast<std::size_t>(tr[1])],
                        tool_mesh.vertices[static_cast<std::size_t>(tr[2])], o, d, rh.ray.tfar, t, n);
        s = static_cast<std::uint8_t>(HitSource::Tool);
      } else {
        const Sphere& sp = fiducials[prim];
        const Vec3 oc = o - sp.centre;
        const double a = d.squaredNorm(), b = 2.0 * d.dot(oc), cc = oc.squaredNorm() - sp.radius * sp.radius;
        const double disc = std::max(b * b - 4.0 * a * cc, 0.0);
        const double te = (-b - std::sqrt(disc)) / (2.0 * a);
        if (std::isfinite(te) && te > 0.0 && std::abs(te - t) < 1e-3) t = te;
        n = (o + t * d - sp.centre).normalized();
        s = static_cast<std::uint8_t>(prim == 0 ? HitSource::FiducialNear : HitSource::FiducialFar);
      }
      src[idx] = s;
      depth[idx] = t;
      cos_theta[idx] = static_cast<float>(std::min(1.0, std::abs(n.dot(d)) / d.norm()));
      normal_w[idx] = n.dot(d) < 0.0 ? n : Vec3(-n);   // facing the camera
    }
  }

}

void DepthCamera::Impl::dropouts_and_noise(int r0, int r1, int c0, int c1, std::uint64_t frame_index,
                                           CameraFrame& out) {
  const int W = cfg.width, H = cfg.height;
  const Mat3 R = T_world_camera.linear();
  const Vec3 o = T_world_camera.translation();
  const std::uint64_t frame_seed = derive_seed(cfg.seed, frame_index);
  const double f = cfg.focal_px();
  const double cx = 0.5 * W, cy = 0.5 * H;
  const double px_scale = f / cfg.native_focal_px();   // native px -> render px
  const Vec3 o_proj = o + cfg.baseline * R.col(0);
  const Vec3f opf = o_proj.cast<float>();
  const bool shadow = cfg.projector_shadow && cfg.baseline != 0.0;
  for (int r = r0; r < r1; ++r) {
    Rng rng(derive_seed(frame_seed, static_cast<std::uint64_t>(r)));
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int c = c0; c < c1; ++c) {
      const std::size_t idx = static_cast<std::size_t>(r) * static_cast<std::size_t>(W) + static_cast<std::size_t>(c);
      const std::uint8_t s = src[idx];
      if (s == kNoHit) continue;
      if (s == static_cast<std::uint8_t>(HitSource::Tool)) {
        ++out.tool_hits;
        if (!cfg.keep_tool_points) continue;
      }
      ++out.candidates;
      const double z = depth[idx];
      const double theta = std::acos(std::clamp(static_cast<double>(cos_theta[idx]), 0.0, 1.0));
      const double u_graze = uni(rng), u_rand = uni(rng);
      if (z < cfg.z_min || z > cfg.z_max) { ++out.dropped_range; continue; }
      if (u_graze >= cfg.grazing_keep_probability(theta)) { ++out.dropped_grazing; continue; }
      if (u_rand < cfg.random_dropout) { ++out.dropped_random; continue; }
      double z_pt = z;   // depth the point is placed at (differs from z for a mixed pixel)
      if (cfg.drop_flying_pixels) {
        double jump = 0.0;   // the largest 4-neighbour depth jump beyond the threshold (signed)
        auto check = [&](int rr, int cc2) {
          if (rr < 0 || rr >= H || cc2 < 0 || cc2 >= W) return;
          const std::size_t j = static_cast<std::size_t>(rr) * static_cast<std::size_t>(W) + static_cast<std::size_t>(cc2);
          const double dz = depth[j] - z;
          if (src[j] != kNoHit && std::abs(dz) > cfg.flying_jump && std::abs(dz) > std::abs(jump)) jump = dz;
        };
        check(r - 1, c); check(r + 1, c); check(r, c - 1); check(r, c + 1);
        if (jump != 0.0) {
          // No draws at p = 0, so that setting reproduces the drop-only camera exactly.
          if (!(cfg.flying_blend_probability > 0.0)) { ++out.dropped_flying; continue; }
          const double u_blend = uni(rng), w = uni(rng);
          if (u_blend >= cfg.flying_blend_probability) { ++out.dropped_flying; continue; }
          z_pt = z + w * jump;
          if (z_pt < cfg.z_min || z_pt > cfg.z_max) { ++out.dropped_range; continue; }
        }
      }
      const Vec3 d = R * Vec3(ray_x[static_cast<std::size_t>(c)], ray_y[static_cast<std::size_t>(r)], 1.0);
      if (shadow) {
        // The projector must light the pixel's own surface point (a mixed pixel's return comes from
        // the lit surfaces it straddles; its blended depth is no surface).
        const Vec3 p = o + z * d;
        const Vec3 dp = p - o_proj;
        const double len = dp.norm();
        RTCRay ray;
        ray.org_x = opf.x(); ray.org_y = opf.y(); ray.org_z = opf.z();
        ray.dir_x = static_cast<float>(dp.x()); ray.dir_y = static_cast<float>(dp.y()); ray.dir_z = static_cast<float>(dp.z());
        ray.tnear = 0.0f;
        ray.tfar = static_cast<float>(1.0 - 2e-4 / len);   // stop 0.2 mm short of the point
        ray.mask = 0xFFFFFFFFu;
        ray.flags = 0;
        ray.time = 0.0f;
        RTCIntersectContext sctx;
        rtcInitIntersectContext(&sctx);
        rtcOccluded1(scene, &sctx, &ray);
        if (ray.tfar < 0.0f) { ++out.dropped_shadow; continue; }   // occluded
      }
      if (z_pt != z) ++out.blended_flying;   // a kept mixed pixel
      // Noise: axial along the ray (depth), lateral in the image plane, outliers, quantisation.
      const double n_ax = gauss(rng), n_u = gauss(rng), n_v = gauss(rng);
      const double u_out = uni(rng), u_out_val = uni(rng);
      double zn = z_pt + cfg.sigma_axial(z_pt, theta) * n_ax + cfg.translucency_bias;
      if (u_out < cfg.outlier_fraction) {
        zn += (2.0 * u_out_val - 1.0) * cfg.outlier_range;
        ++out.outliers;
      }
      if (cfg.quantisation > 0.0) zn = std::round(zn / cfg.quantisation) * cfg.quantisation;
      const double lat_px = (cfg.lateral_sigma_px + cfg.lateral_theta_px * angle_ratio(theta)) * px_scale;
      const double u = c + 0.5 + lat_px * n_u, v = r + 0.5 + lat_px * n_v;
      out.cloud.points.emplace_back((u - cx) / f * zn, (v - cy) / f * zn, zn);
      if (cfg.output_normals) out.cloud.normals.push_back(R.transpose() * normal_w[idx]);
      out.pixel.push_back(static_cast<std::uint32_t>(idx));
      out.source.push_back(static_cast<HitSource>(s));
    }
  }
}

void DepthCamera::Impl::capture(double t_capture, std::uint64_t frame_index, CameraFrame& out) {
  Stopwatch sw;
  out.cloud.points.clear();
  out.cloud.normals.clear();
  out.pixel.clear();
  out.source.clear();
  out.cloud.stamp = t_capture;
  out.frame_index = frame_index;
  out.hits = out.tool_hits = out.candidates = 0;
  out.dropped_range = out.dropped_grazing = out.dropped_random = out.dropped_shadow = out.dropped_flying = 0;
  out.blended_flying = 0;
  out.outliers = 0;
  const int W = cfg.width, H = cfg.height;
  out.rays = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);

  const bool have_tissue = tissue_geom != nullptr;
  if (!have_tissue && !tool_on && fiducials.empty()) {
    out.status = CaptureStatus::NoGeometry;
    out.render_ms = sw.elapsed_ms();
    return;
  }
  if (dirty) {
    rtcCommitScene(scene);
    dirty = false;
  }

  int r0 = 0, r1 = 0, c0 = 0, c1 = 0;
  visible_window(r0, r1, c0, c1);
  std::fill(src.begin(), src.end(), kNoHit);
  primary_rays(r0, r1, c0, c1, out);
  dropouts_and_noise(r0, r1, c0, c1, frame_index, out);
  out.status = out.cloud.points.empty() ? CaptureStatus::NoHits : CaptureStatus::Ok;
  out.render_ms = sw.elapsed_ms();
}

}  // namespace frdac::sim
