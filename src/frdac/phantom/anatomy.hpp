#pragma once
/// @file anatomy.hpp
/// The phantom's centrelines (assumed anatomy [A], docs/phantom.md) and the signed distance field
/// built on them. Used by `generate_phantom` and by the deformation weights.
///
/// Units: this file works in MILLIMETRES (the anatomy tables are in mm); the public mesh API
/// (`phantom.hpp`) converts to metres once at the end. Frame W: +x patient left, +y posterior,
/// +z cranial, origin at the aortic valve.

#include <cstdint>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/phantom/regions.hpp"

namespace frdac::phantom {

/// One vessel: a polyline of centreline samples with a radius and a region per sample.
struct Vessel {
  Region region = Region::UNKNOWN;   ///< AA for the main aorta (its samples carry their own regions)
  std::vector<Vec3> points;          ///< [mm] centreline samples
  std::vector<double> radii;         ///< [mm] lumen radius at each sample
  std::vector<double> arclen;        ///< [mm] arc length from the vessel start
  std::vector<Region> regions;       ///< region of each sample
  double origin_arclen = 0.0;        ///< [mm] arc length on the main aorta where a branch starts
};

/// Main aorta (index 0) and the seven branches in the order BCA, LCCA, LSA, CELIAC, SMA,
/// RENAL_L, RENAL_R.
struct Anatomy {
  std::vector<Vessel> vessels;
  /// Sailer weight anchors along the main aorta: (arc length [mm], weight) before smoothing.
  std::vector<std::pair<double, double>> weight_anchors;
};

/// Builds the centrelines. seed 0 = the nominal anatomy (docs/phantom.md); any other seed jitters the
/// control points (sigma 1.5 mm), radii (sigma 3 %) and branch end points (sigma 3 mm).
[[nodiscard]] Anatomy build_anatomy(std::uint64_t seed, double sample_step_mm = 0.5);

/// Sailer weight along the main aorta at arc length s [mm]: the piecewise-linear anchors
/// convolved with a Gaussian of FWHM `smoothing_mm` (so that offsets along normals show no step).
[[nodiscard]] double main_weight(const Anatomy& anatomy, double s_mm, double smoothing_mm = 10.0);

/// Signed distance to the union of round-cone chains joined by a polynomial smooth minimum
/// (k = fillet [mm]). Exact for the construction wherever |d| < band; beyond it, the value is
/// clamped to +-band (the sign stays exact). Thread-safe (const after construction).
class AortaSdf {
 public:
  AortaSdf(const Anatomy& anatomy, double fillet_mm, double band_mm, double segment_step_mm = 1.0);
  /// Signed distance [mm] (negative inside); optional gradient (unit-ish) and vessel index.
  double eval(const Vec3& p_mm, Vec3* gradient = nullptr, int* vessel = nullptr, Region* region = nullptr) const;
  double operator()(const Vec3& p_mm) const { return eval(p_mm); }
  /// Newton projection onto the zero level set (a few steps of x -= d grad / |grad|^2).
  [[nodiscard]] Vec3 project(const Vec3& p_mm, int iterations = 3) const;
  [[nodiscard]] const Aabb& bounds() const { return bounds_; }  ///< [mm] of the surface (no band)
  [[nodiscard]] double band() const { return band_; }

 private:
  struct Segment {
    Vec3 a, ab;
    double ra, dr, inv_len2;
    int vessel;
    Region region_a, region_b;
  };
  std::vector<Segment> segments_;
  int num_vessels_ = 0;
  double k_ = 5.0, band_ = 5.0, cell_ = 6.0;
  Aabb bounds_;
  Vec3 origin_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint32_t> cell_start_;  // CSR over grid cells
  std::vector<std::uint32_t> cell_items_;  // segment ids, sorted by vessel within a cell
};

}  // namespace frdac::phantom
