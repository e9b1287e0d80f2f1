/// @file proximity_model.cpp
/// Double-buffered, versioned model snapshots for the DIBS query.

#include "frdac/proximity/proximity_model.hpp"

#include "frdac/core/simd.hpp"

#if FRDAC_SIMD_X86
#include <immintrin.h>
#endif
#include <bit>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace frdac::proximity {

std::string to_string(UpdateStatus s) {
  switch (s) {
    case UpdateStatus::Ok: return "ok";
    case UpdateStatus::WrongVertexCount: return "wrong vertex count";
    case UpdateStatus::NonFiniteVertex: return "non-finite vertex";
    case UpdateStatus::VertexOutOfRange: return "vertex out of range";
    case UpdateStatus::InvalidPose: return "invalid pose";
  }
  return "unknown";
}

namespace {
constexpr unsigned kBusy = 0, kUsed = 1, kCarried = 2;
using Stamp = Snapshot::Stamp;

// The sphere of internal lazy node j into `out`: mode C's exact anchor-centred sphere, or the
// merge of its children's (mode R, unanchored or degenerate nodes), read through `child`.
template <class Child>
void compute_inner(const Snapshot& S, int j, Sphere& out, LeafSlab& slab, RefitStats* stats, Child&& child) {
  const SphereTopology& t = *S.topology;
  if (S.mode == SphereMode::Certified && exact_inside_sphere(t, S.positions.data(), j, out, &slab, stats)) return;
  Sphere sa, sb;
  const Sphere* a = child(j + 1, sa);
  const Sphere* b = child(t.nodes[j].right, sb);
  out = merge_spheres(*a, *b);
  slab = {};
}

// Leaf j: its own sphere is written only for a leaf strictly inside a group in modes C and R (a
// group-root leaf and every leaf in mode I keep refit_upper's, which is the same value).
bool owns_leaf_sphere(const Snapshot& S, int j) {
  const SphereTopology& t = *S.topology;
  return S.mode != SphereMode::Implicit && t.groups[t.node_group[j]].root != j;
}

// Writes leaf j's float copy and slab (and its sphere when it owns one) into the snapshot.
void fill_leaf(const Snapshot& S, int j) {
  const auto l = static_cast<std::size_t>(S.topology->links[j].leaf);
  const Sphere sp = complete_leaf(*S.topology, S.positions.data(), l, &S.blocks[l], &S.slabs[l]);
  if (owns_leaf_sphere(S, j)) S.spheres[j] = sp;
}

void mark_used(const Snapshot& S, int j) {
  std::atomic<std::uint8_t>& u = S.group_used[S.topology->node_group[j]];
  if (!u.load(std::memory_order_relaxed)) u.store(1, std::memory_order_relaxed);
}

// Rebuild-trigger statistics of an entry a query completed (read by the next update, relaxed).
void note_queried(const Snapshot& S, const RefitStats& seen) {
  if (seen.max_kappa > 0.0) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(seen.max_kappa);
    std::uint64_t old = S.queried_kappa_bits.load(std::memory_order_relaxed);
    while (old < bits && !S.queried_kappa_bits.compare_exchange_weak(old, bits, std::memory_order_relaxed)) {
    }
  }
  if (seen.degenerate > 0)
    S.queried_degenerate.fetch_add(static_cast<std::uint32_t>(seen.degenerate), std::memory_order_relaxed);
}

// Claims lazy entry j for this reader: true = the caller completes it and then stores "used";
// false = nothing to write (`ready`: complete; else another reader is completing it).
bool claim(const Snapshot& S, int j, bool& ready) {
  std::atomic<Stamp>& stamp = S.stamps[j];
  const Stamp used = S.stamp_of(kUsed), busy = S.stamp_of(kBusy), carried = S.stamp_of(kCarried);
  Stamp now = stamp.load(std::memory_order_acquire);
  for (;;) {
    if (now == used) {
      ready = true;
      return false;
    }
    if (now == busy) {
      ready = false;
      return false;
    }
    if (now == carried) {  // completed by update(): mark it used, so the next update carries it
      if (stamp.compare_exchange_weak(now, used, std::memory_order_acq_rel)) {
        mark_used(S, j);
        ready = true;
        return false;
      }
      continue;
    }
    if (stamp.compare_exchange_weak(now, busy, std::memory_order_acq_rel)) return true;
  }
}
}  // namespace

Snapshot::Entry Snapshot::entry_state(int j) const {
  const unsigned st = stamps[j].load(std::memory_order_acquire);
  if ((st >> 2) != epoch) return Entry::NotYet;
  switch (st & 3u) {
    case kBusy: return Entry::Busy;
    case kUsed: return Entry::Used;
    case kCarried: return Entry::Carried;
    default: return Entry::NotYet;
  }
}

NodeView Snapshot::node_slow(int j, NodeScratch& scratch, std::uint32_t* completed) const {
  if (!lazy(j)) return {&spheres[j], &node_slabs[j]};  // refit_upper's (stamped in reset_lazy; a fallback)
  auto child = [&](int c, Sphere& tmp) -> const Sphere* {
    if (topology->links[c].is_leaf()) {
      LeafScratch ls;
      tmp = *leaf(c, ls, completed).sphere;
    } else {
      NodeScratch ns;
      tmp = *node(c, ns, completed).sphere;
    }
    return &tmp;
  };
  bool ready = false;
  if (claim(*this, j, ready)) {
    RefitStats seen;
    compute_inner(*this, j, spheres[j], node_slabs[j], mode == SphereMode::Certified ? &seen : nullptr, child);
    stamps[j].store(stamp_of(kUsed), std::memory_order_release);
    mark_used(*this, j);
    note_queried(*this, seen);
    if (completed) ++*completed;
    return {&spheres[j], &node_slabs[j]};
  }
  if (ready) return {&spheres[j], &node_slabs[j]};
  compute_inner(*this, j, scratch.sphere, scratch.slab, nullptr, child);  // being written by another reader
  return {&scratch.sphere, &scratch.slab};
}

LeafView Snapshot::leaf_slow(int j, LeafScratch& scratch, std::uint32_t* completed) const {
  const auto l = static_cast<std::size_t>(topology->links[j].leaf);
  bool ready = false;
  if (claim(*this, j, ready)) {
    fill_leaf(*this, j);
    stamps[j].store(stamp_of(kUsed), std::memory_order_release);
    mark_used(*this, j);
    if (completed) ++*completed;
    return {&spheres[j], &blocks[l], &slabs[l]};
  }
  if (ready) return {&spheres[j], &blocks[l], &slabs[l]};
  scratch.sphere = complete_leaf(*topology, positions.data(), l, &scratch.block, &scratch.slab);
  return {&scratch.sphere, &scratch.block, &scratch.slab};
}

void Snapshot::carry_entry(int j, RefitStats& stats) {
  const Stamp now = stamps[j].load(std::memory_order_relaxed);
  if (now == stamp_of(kCarried) || now == stamp_of(kUsed)) return;
  if (topology->links[j].is_leaf()) {
    fill_leaf(*this, j);
  } else {
    auto child = [&](int c, Sphere&) -> const Sphere* {
      if (lazy(c)) carry_entry(c, stats);
      return &spheres[c];
    };
    compute_inner(*this, j, spheres[j], node_slabs[j], mode == SphereMode::Certified ? &stats : nullptr, child);
  }
  stamps[j].store(stamp_of(kCarried), std::memory_order_relaxed);  // published by the store to current_
}

namespace {
// Sizes the lazy arrays of a slot for its topology and starts a new lazy epoch: every lazy entry
// is "not yet" without touching the stamps (except when the epoch wraps).
void reset_lazy(Snapshot& s) {
  const SphereTopology& t = *s.topology;
  s.blocks.resize(t.num_leaves());
  s.slabs.resize(t.num_leaves());
  s.node_slabs.resize(t.nodes.size());
  if (s.stamps.size() != t.nodes.size()) {
    s.stamps = std::vector<std::atomic<Stamp>>(t.nodes.size());  // zero: epoch 0 is never used
    s.epoch = 0;
  }
  if (s.group_used.size() != t.groups.size()) {
    s.group_used = std::vector<std::atomic<std::uint8_t>>(t.groups.size());
  } else {
    for (auto& x : s.group_used) x.store(0, std::memory_order_relaxed);
  }
  if (++s.epoch >= 64) {  // the epoch has 6 bits: zero the stamps once every 63 geometries
    for (auto& x : s.stamps) x.store(0, std::memory_order_relaxed);
    s.epoch = 1;
  }
  s.queried_kappa_bits.store(0, std::memory_order_relaxed);
  s.queried_degenerate.store(0, std::memory_order_relaxed);
  // The spheres refit_upper wrote are complete: stamping them "used" lets node_sphere's fast path
  // be a single compare (the nodes above the groups and the internal group roots; in mode I the
  // unanchored internal nodes, the only internal spheres a mode-I query reads).
  const Stamp done = s.stamp_of(kUsed);
  // Their slabs are neutral (a rebuild may have made a former inside node one of them).
  auto fixed = [&](int i) {
    s.stamps[i].store(done, std::memory_order_relaxed);
    s.node_slabs[i] = {};
  };
  if (s.mode == SphereMode::Implicit) {  // refit_upper computes no anchored internal sphere in mode I
    for (int i : t.unanchored) fixed(i);
  } else {
    for (int i : t.upper) fixed(i);
    for (const auto& grp : t.groups)
      if (!t.nodes[grp.root].is_leaf()) fixed(grp.root);
  }
}

// The rebuild-trigger statistics queries gathered in snapshot q (while it is published, readers
// may still add to them: what has been gathered so far).
void read_queried(const Snapshot& q, UpdateResult& res) {
  res.queried_max_kappa = std::bit_cast<double>(q.queried_kappa_bits.load(std::memory_order_relaxed));
  res.queried_degenerate = q.queried_degenerate.load(std::memory_order_relaxed);
}

bool recommend_rebuild(const ModelConfig& c, const UpdateResult& r) {
  const double s = c.tree.stretch_factor;
  return c.mode != SphereMode::Refit &&
         (r.max_kappa > s || r.degenerate > 0 || r.queried_max_kappa > s || r.queried_degenerate > 0 ||
          (c.mode == SphereMode::Implicit && r.flagged > 0));
}

long first_non_finite(const std::vector<Vec3>& v) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i][0]) || !std::isfinite(v[i][1]) || !std::isfinite(v[i][2]))
      return static_cast<long>(i);
  return -1;
}

long first_out_of_range(const std::vector<Vec3>& v) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!(v[i].cwiseAbs().maxCoeff() <= kMaxCoordinate)) return static_cast<long>(i);
  return -1;
}
}  // namespace

ProximityModel::ProximityModel(const TriangleMesh& mesh, const ModelConfig& config) : config_(config) {
  const long bad = first_non_finite(mesh.vertices);
  if (bad >= 0)
    throw std::invalid_argument("ProximityModel: vertex " + std::to_string(bad) + " is not finite");
  if (const long far = first_out_of_range(mesh.vertices); far >= 0)
    throw std::invalid_argument("ProximityModel: vertex " + std::to_string(far) + " has a coordinate beyond +-" +
                                std::to_string(kMaxCoordinate) + " m (metres expected; a file in mm?)");
  auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, config.tree);
  UpdateResult res;
  std::lock_guard<std::mutex> lock(writer_);
  fill_and_publish(std::move(topo), &mesh.vertices, res);
}

std::uint64_t ProximityModel::version() const { return acquire()->version; }

SnapshotGuard ProximityModel::acquire() const {
  for (;;) {
    const int i = current_.load(std::memory_order_seq_cst);
    slots_[i].readers.fetch_add(1, std::memory_order_seq_cst);
    if (current_.load(std::memory_order_seq_cst) == i) return SnapshotGuard(&slots_[i].snap, &slots_[i].readers);
    slots_[i].readers.fetch_sub(1, std::memory_order_seq_cst);
  }
}

void ProximityModel::fill_and_publish(std::shared_ptr<const SphereTopology> topo, const std::vector<Vec3>* vertices,
                                      UpdateResult& res, const Similarity3& pose, const RefitStats* refit_done) {
  const int back = 1 - current_.load(std::memory_order_seq_cst);
  Slot& slot = slots_[back];
  while (slot.readers.load(std::memory_order_seq_cst) != 0) std::this_thread::yield();
  Snapshot& s = slot.snap;
  s.geometry_id = 0;
  s.topology = std::move(topo);
  if (vertices) s.positions.assign(vertices->begin(), vertices->end());
  s.mode = config_.mode;
  RefitStats st = refit_done ? *refit_done : refit_upper(*s.topology, s.positions.data(), config_.mode, s.spheres);
  reset_lazy(s);
  // Groups the queries needed in the published version are likely needed in this one.
  const Snapshot& prev = slots_[1 - back].snap;
  if (config_.carry_over_groups > 0 && prev.topology == s.topology && prev.stamps.size() == s.stamps.size()) {
    int budget = config_.carry_over_groups;
    const Stamp used = prev.stamp_of(kUsed);
    const SphereTopology& t = *s.topology;
    for (std::size_t g = 0; g < t.groups.size() && budget > 0; ++g) {
      if (!prev.group_used[g].load(std::memory_order_relaxed)) continue;
      for (int j = t.groups[g].root; j < t.groups[g].node_end; ++j)
        if (s.lazy(j) && prev.stamps[j].load(std::memory_order_relaxed) == used)
          s.carry_entry(j, st);  // adds the entry's statistics to this update's
      --budget;
    }
  }
  res.max_kappa = st.max_kappa;
  res.degenerate = st.degenerate;
  res.flagged = st.flagged;
  if (config_.mode == SphereMode::Implicit && config_.monitor_implicit) {
    std::vector<Sphere> scratch;  // monitor only (off the per-tick query path)
    const RefitStats mon = refit_spheres(*s.topology, s.positions.data(), SphereMode::Certified, scratch);
    res.max_kappa = mon.max_kappa;
    res.degenerate = mon.degenerate;
    res.flagged = mon.flagged;
  }
  if (config_.mode == SphereMode::Certified && prev.topology == s.topology) read_queried(prev, res);
  res.rebuild_recommended = recommend_rebuild(config_, res);
  s.max_kappa = res.max_kappa;
  s.pose = pose;
  s.posed = !(pose.s == 1.0 && pose.R == Mat3::Identity() && pose.t == Vec3::Zero());
  s.geometry_id = next_geometry_++;
  s.version = next_version_++;
  res.version = s.version;
  res.status = UpdateStatus::Ok;
  current_.store(back, std::memory_order_seq_cst);
}

namespace {
/// Empty when T is a usable pose (finite, s > 0, R a rotation), else the reason.
std::string pose_error(const Similarity3& T) {
  const bool finite = std::isfinite(T.s) && T.R.allFinite() && T.t.allFinite();
  const double ortho = finite ? (T.R.transpose() * T.R - Mat3::Identity()).cwiseAbs().maxCoeff() : 0.0;
  if (!finite) return "non-finite pose";
  if (!(T.s > 0.0)) return "scale must be > 0";
  if (!(T.s >= kMinPoseScale && T.s <= kMaxPoseScale)) return "scale outside [kMinPoseScale, kMaxPoseScale] = [1e-3, 1e3]";
  if (!(T.t.cwiseAbs().maxCoeff() <= kMaxCoordinate)) return "translation beyond +-kMaxCoordinate (100 m)";
  if (ortho > 1e-6 || T.R.determinant() <= 0.0) return "R is not a rotation (orthonormality error or det <= 0)";
  return {};
}
}  // namespace

UpdateResult ProximityModel::update(const std::vector<Vec3>& vertices) { return update(vertices, Similarity3::identity()); }


namespace {
// dst[i] = src[i] for i < n; acc = sum of (src[i] - src[i]) (0 iff all finite), max_abs = max |src[i]|.
#if FRDAC_SIMD_X86
FRDAC_TARGET_AVX2 void copy_checked_avx2(const double* src, double* dst, std::size_t n, double& acc,
                                         double& max_abs) {
  std::size_t i = 0;
  __m256d vacc = _mm256_setzero_pd();
  __m256d vmax = _mm256_setzero_pd();
  const __m256d sign = _mm256_set1_pd(-0.0);
  for (; i + 4 <= n; i += 4) {
    const __m256d v = _mm256_loadu_pd(src + i);
    _mm256_storeu_pd(dst + i, v);
    vacc = _mm256_add_pd(vacc, _mm256_sub_pd(v, v));
    vmax = _mm256_max_pd(vmax, _mm256_andnot_pd(sign, v));
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, vacc);
  acc = lanes[0] + lanes[1] + lanes[2] + lanes[3];
  _mm256_store_pd(lanes, vmax);
  max_abs = std::max(std::max(lanes[0], lanes[1]), std::max(lanes[2], lanes[3]));
  for (; i < n; ++i) {
    dst[i] = src[i];
    acc += src[i] - src[i];
    max_abs = std::max(max_abs, std::abs(src[i]));
  }
}
#endif

void copy_checked(const double* src, double* dst, std::size_t n, double& acc, double& max_abs) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return copy_checked_avx2(src, dst, n, acc, max_abs);
#endif
  acc = 0.0;
  max_abs = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    dst[i] = src[i];
    acc += src[i] - src[i];
    max_abs = std::max(max_abs, std::abs(src[i]));
  }
}
}  // namespace

UpdateResult ProximityModel::update(const std::vector<Vec3>& vertices, const Similarity3& pose) {
  std::lock_guard<std::mutex> lock(writer_);
  UpdateResult res;
  if (auto why = pose_error(pose); !why.empty()) {
    res.version = slots_[current_.load()].snap.version;
    res.status = UpdateStatus::InvalidPose;
    res.reason = why;
    return res;
  }
  const Snapshot& cur = slots_[current_.load()].snap;
  res.version = cur.version;
  if (vertices.size() != cur.topology->num_vertices) {
    res.status = UpdateStatus::WrongVertexCount;
    res.reason = "expected " + std::to_string(cur.topology->num_vertices) + " vertices, got " +
                 std::to_string(vertices.size());
    return res;
  }
  const int back = 1 - current_.load(std::memory_order_seq_cst);
  Slot& slot = slots_[back];
  while (slot.readers.load(std::memory_order_seq_cst) != 0) std::this_thread::yield();
  slot.snap.geometry_id = 0;  // its base geometry is being overwritten (even if rejected below)
  // The per-frame refit reads the caller's array first (the caller has usually just written it, so
  // it is likely still in cache; docs/proximity.md has the comparison). Its result is discarded
  // below if the input is not finite.
  const RefitStats st = refit_upper(*cur.topology, vertices.data(), config_.mode, slot.snap.spheres);
  // One pass: copy into the unpublished slot while checking finiteness.
  slot.snap.positions.resize(vertices.size());
  const std::size_t n = 3 * vertices.size();
  const double* src = n ? vertices.data()->data() : nullptr;
  double* dst = n ? slot.snap.positions.data()->data() : nullptr;
  // x - x is 0 for finite x and NaN for NaN/inf: one accumulated NaN test for the whole copy.
  // The same pass keeps the largest |coordinate| for the range check (kMaxCoordinate).
  double acc = 0.0, max_abs = 0.0;
  copy_checked(src, dst, n, acc, max_abs);
  const bool finite = acc == 0.0;
  if (!finite) {
    const long bad = first_non_finite(vertices);
    res.status = UpdateStatus::NonFiniteVertex;
    res.reason = "vertex " + std::to_string(bad) + " is not finite";
    return res;  // the slot is not published; the previous snapshot stays current
  }
  if (max_abs > kMaxCoordinate) {
    const long bad = first_out_of_range(vertices);
    res.status = UpdateStatus::VertexOutOfRange;
    res.reason = "vertex " + std::to_string(bad) + " has a coordinate beyond +-" + std::to_string(kMaxCoordinate) +
                 " m (metres expected; a file in mm?)";
    return res;
  }
  fill_and_publish(cur.topology, nullptr, res, pose, &st);
  return res;
}

UpdateResult ProximityModel::update_pose(const Similarity3& T) {
  std::lock_guard<std::mutex> lock(writer_);
  UpdateResult res;
  const int cur_i = current_.load(std::memory_order_seq_cst);
  const Snapshot& cur = slots_[cur_i].snap;
  res.version = cur.version;
  res.max_kappa = cur.max_kappa;
  if (config_.mode == SphereMode::Certified) read_queried(cur, res);
  if (auto why = pose_error(T); !why.empty()) {
    res.status = UpdateStatus::InvalidPose;
    res.reason = why;
    return res;
  }
  const int back = 1 - cur_i;
  Slot& slot = slots_[back];
  while (slot.readers.load(std::memory_order_seq_cst) != 0) std::this_thread::yield();
  Snapshot& s = slot.snap;
  if (s.geometry_id != cur.geometry_id) {  // once per base geometry: the other buffer catches up
    // (the published slot's lazy entries may be being completed by readers: recompute, never copy)
    s.topology = cur.topology;
    s.positions = cur.positions;
    s.mode = cur.mode;
    (void)refit_upper(*s.topology, s.positions.data(), s.mode, s.spheres);
    reset_lazy(s);
    s.max_kappa = cur.max_kappa;
    s.geometry_id = cur.geometry_id;
  }
  s.pose = T;
  s.posed = !(T.s == 1.0 && T.R == Mat3::Identity() && T.t == Vec3::Zero());
  s.version = next_version_++;
  res.version = s.version;
  res.status = UpdateStatus::Ok;
  res.rebuild_recommended = recommend_rebuild(config_, res);
  current_.store(back, std::memory_order_seq_cst);
  return res;
}

UpdateResult ProximityModel::rebuild() {
  std::lock_guard<std::mutex> lock(writer_);
  // The published slot cannot change while we hold the writer lock.
  const Snapshot& cur = slots_[current_.load()].snap;
  auto topo = build_sphere_topology(cur.positions, cur.topology->triangles, config_.tree);
  UpdateResult res;
  fill_and_publish(std::move(topo), &cur.positions, res, cur.pose);
  return res;
}

}  // namespace frdac::proximity
