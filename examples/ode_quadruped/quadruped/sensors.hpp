// SPDX-License-Identifier: MIT
/// @file
/// Range sensors (rays through the dissertation's Table 4.2) and paw touch sensors.
#pragma once

#include <ode/ode.h>

#include <array>
#include <cstdint>
#include <random>

namespace quadruped {

class Robot;

/// Table 4.2 (Bioloid): sensor value and relative noise as functions of the
/// true distance, linear between the rows; beyond the last row the last row
/// holds. Rows: 0 m -> 100, 0.1 -> 100 (1 %), 0.5 -> 500 (10 %), 0.9 -> 900 (20 %).
struct RangeLookup {
  std::array<double, 4> distance{0.0, 0.1, 0.5, 0.9};  ///< m
  std::array<double, 4> value{100, 100, 500, 900};     ///< sensor units
  std::array<double, 4> noise{0.0, 0.01, 0.1, 0.2};    ///< relative standard deviation
  double noise_scale = 1.0;                            ///< multiplies every noise row (0 = noiseless)

  /// Value and noise at true distance r (m) by linear interpolation.
  void at(double r, double& v, double& n) const;
};

/// Parameters of the ray scanner on the right side of the chest.
struct RangeParams {
  int count = 10;                  ///< n_s
  double first_angle_deg = 22.5;   ///< first ray's angle off the vertical (coronal plane)
  double step_deg = 5.0;           ///< between neighbouring rays
  double mount_height = 0.164;     ///< m above the floor when standing (sets the z offset on the torso)
  double max_range = 1.0;          ///< ray length, m; no hit reads as the table's last row
  RangeLookup lookup{};
};

/// Ten rays in the torso's sagittal plane pointing forward-down, cast by hand
/// against the floor and the obstacle only: they are in no space, have
/// category bits 0 and never create contacts.
class RangeScanner {
 public:
  RangeScanner(const RangeParams& params, std::uint64_t seed);
  ~RangeScanner();
  RangeScanner(const RangeScanner&) = delete;
  RangeScanner& operator=(const RangeScanner&) = delete;

  /// Mount point in the torso frame (m); set once the standing height is known.
  void set_mount(double x, double y, double z) { mount_[0] = x, mount_[1] = y, mount_[2] = z; }
  /// Casts every ray from the torso's pose against the given geoms; fills
  /// distance() (true, m) and reading() (Table 4.2 with noise).
  void scan(dBodyID torso, dGeomID floor, dGeomID obstacle);

  const std::array<double, 16>& distance() const { return distance_; }
  const std::array<double, 16>& reading() const { return reading_; }
  /// World position of the mount point after the last scan.
  const std::array<double, 3>& origin() const { return origin_; }
  int count() const { return p_.count; }
  const RangeParams& params() const { return p_; }

 private:
  RangeParams p_;
  std::array<dGeomID, 16> rays_{};
  std::array<double, 16> distance_{}, reading_{};
  std::array<double, 3> mount_{}, origin_{};
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// Touch sensors of one paw, from this step's contacts, each "on the ground"
/// or "on the obstacle". A contact is classified by its normal (the paw is a
/// round capsule, so the normal says which side of the paw is touched):
/// pushed up (normal within 50 degrees of vertical) -> base; pushed backward
/// (touched on its front) -> fore; pushed forward -> back. On the obstacle
/// the back sensor counts only after stepping over, i.e. with the paw centre
/// beyond the obstacle's far face; before that a touch that is not on the
/// front of the paw (on top of the obstacle, or clipping its edge from
/// above) is a base touch. The sensors also cover the shank: a shank on the
/// obstacle counts as back once the paw centre is beyond the far face, as
/// fore before (otherwise the shin could rest on the obstacle unnoticed).
struct PawTouch {
  bool base_ground = false, base_obstacle = false;
  bool fore_ground = false, fore_obstacle = false;
  bool back_ground = false, back_obstacle = false;
  bool base() const { return base_ground || base_obstacle; }
  bool obstacle() const { return base_obstacle || fore_obstacle || back_obstacle; }
};

}  // namespace quadruped
