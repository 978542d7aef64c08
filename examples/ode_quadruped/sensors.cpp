// SPDX-License-Identifier: MIT
/// @file
/// Range lookup, ray casting and (in world.cpp) touch classification.
#include "quadruped/sensors.hpp"

#include <algorithm>
#include <cmath>

namespace quadruped {

void RangeLookup::at(double r, double& v, double& n) const {
  if (r <= distance.front()) {
    v = value.front();
    n = noise.front() * noise_scale;
    return;
  }
  for (std::size_t k = 1; k < distance.size(); ++k) {
    if (r <= distance[k]) {
      const double t = (r - distance[k - 1]) / (distance[k] - distance[k - 1]);
      v = value[k - 1] + t * (value[k] - value[k - 1]);
      n = (noise[k - 1] + t * (noise[k] - noise[k - 1])) * noise_scale;
      return;
    }
  }
  v = value.back();
  n = noise.back() * noise_scale;
}

RangeScanner::RangeScanner(const RangeParams& params, std::uint64_t seed) : p_(params), rng_(seed) {
  p_.count = std::clamp(p_.count, 1, static_cast<int>(rays_.size()));
  for (int i = 0; i < p_.count; ++i) {
    rays_[i] = dCreateRay(nullptr, p_.max_range);
    dGeomSetCategoryBits(rays_[i], 0);
    dGeomSetCollideBits(rays_[i], 0);
    dGeomRaySetFirstContact(rays_[i], 0);
    dGeomRaySetBackfaceCull(rays_[i], 1);
    dGeomRaySetClosestHit(rays_[i], 1);
  }
}

RangeScanner::~RangeScanner() {
  for (int i = 0; i < p_.count; ++i) dGeomDestroy(rays_[i]);
}

void RangeScanner::scan(dBodyID torso, dGeomID floor, dGeomID obstacle) {
  dVector3 o;
  dBodyGetRelPointPos(torso, mount_[0], mount_[1], mount_[2], o);
  origin_ = {o[0], o[1], o[2]};
  constexpr double deg = M_PI / 180.0;
  for (int i = 0; i < p_.count; ++i) {
    const double a = (p_.first_angle_deg + p_.step_deg * i) * deg;
    dVector3 d;
    dBodyVectorToWorld(torso, std::sin(a), 0.0, -std::cos(a), d);
    dGeomRaySet(rays_[i], o[0], o[1], o[2], d[0], d[1], d[2]);
    double nearest = p_.max_range;
    dContactGeom c[4];
    for (dGeomID target : {floor, obstacle}) {
      if (target == nullptr) continue;
      const int n = dCollide(rays_[i], target, 4, c, sizeof(dContactGeom));
      for (int k = 0; k < n; ++k) nearest = std::min(nearest, static_cast<double>(c[k].depth));
    }
    distance_[i] = nearest;
    double v = 0, rel = 0;
    p_.lookup.at(nearest, v, rel);
    reading_[i] = v * (1.0 + rel * normal_(rng_));
  }
}

}  // namespace quadruped
