// SPDX-License-Identifier: MIT
/// @file
/// Builds the quadruped's bodies, geoms and hinges and runs its servos.
#include "quadruped/robot.hpp"

#include <algorithm>
#include <cmath>

namespace quadruped {

namespace {

void rotate_z(double angle, const dReal* v, dReal* out) {
  const double c = std::cos(angle), s = std::sin(angle);
  out[0] = c * v[0] - s * v[1];
  out[1] = s * v[0] + c * v[1];
  out[2] = v[2];
}

}  // namespace

Robot::Robot(dWorldID world, dSpaceID space, const RobotParams& params, double torso_x, double torso_y) : p_(params) {
  // Built with straight vertical legs (every hinge angle is 0 there) and the
  // paws just above the floor; the servos then bend it into the gait's posture.
  const double z0 = leg_length() + 0.002;
  int g = 0;
  auto tag = [&](dGeomID geom, Part part, int leg) {
    tags_[g] = GeomTag{part, leg};
    geoms_[g] = geom;
    dGeomSetData(geom, &tags_[g]);
    ++g;
  };

  dMass m;
  torso_ = dBodyCreate(world);
  dBodySetPosition(torso_, torso_x, torso_y, z0);
  dMassSetBoxTotal(&m, p_.torso_mass, p_.torso_length, p_.torso_width, p_.torso_height);
  dBodySetMass(torso_, &m);
  dGeomID torso_geom = dCreateBox(space, p_.torso_length, p_.torso_width, p_.torso_height);
  dGeomSetBody(torso_geom, torso_);
  tag(torso_geom, Part::Torso, -1);
  bodies_[0] = torso_;

  for (int leg = 0; leg < kLegs; ++leg) {
    const double hx = torso_x + (is_fore(leg) ? p_.hip_dx : -p_.hip_dx);
    const double hy = torso_y + (is_left(leg) ? p_.hip_dy : -p_.hip_dy);
    const double knee_z = z0 - p_.thigh_length;
    const double paw_z = knee_z - p_.shank_length;

    thigh_[leg] = dBodyCreate(world);
    dBodySetPosition(thigh_[leg], hx, hy, z0 - 0.5 * p_.thigh_length);
    dMassSetCapsuleTotal(&m, p_.thigh_mass, 3, p_.thigh_radius, p_.thigh_length - 2 * p_.thigh_radius);
    dBodySetMass(thigh_[leg], &m);
    dGeomID tg = dCreateCapsule(space, p_.thigh_radius, p_.thigh_length - 2 * p_.thigh_radius);
    dGeomSetBody(tg, thigh_[leg]);
    tag(tg, Part::Thigh, leg);

    shank_[leg] = dBodyCreate(world);
    dBodySetPosition(shank_[leg], hx, hy, knee_z - 0.5 * p_.shank_length);
    // The paw's mass is lumped into the shank (ODE wants the centre of mass
    // at the body origin); it is small next to the torso's.
    dMassSetCapsuleTotal(&m, p_.shank_mass, 3, p_.shank_radius, p_.shank_length - 2 * p_.shank_radius);
    dBodySetMass(shank_[leg], &m);
    dGeomID sg = dCreateCapsule(space, p_.shank_radius, p_.shank_length - 2 * p_.shank_radius);
    dGeomSetBody(sg, shank_[leg]);
    tag(sg, Part::Shank, leg);

    dGeomID pg = dCreateCapsule(space, p_.paw_radius, p_.paw_width);
    dGeomSetBody(pg, shank_[leg]);
    dGeomSetOffsetPosition(pg, 0, 0, paw_z - (knee_z - 0.5 * p_.shank_length));
    dMatrix3 r;
    dRFromAxisAndAngle(r, 1, 0, 0, M_PI / 2);  // capsule axis z -> lateral y
    dGeomSetOffsetRotation(pg, r);
    paw_geom_[leg] = pg;
    tag(pg, Part::Paw, leg);

    // ODE measures the hinge angle as the child's rotation about the axis
    // with the opposite sign of the right-hand rule here, so hip axis +y: a
    // positive angle swings the leg forward (checked by the sim test). Knee
    // axis +y on the fore legs (paw flexes forward), -y on the hind legs.
    hip_[leg] = dJointCreateHinge(world, nullptr);
    dJointAttach(hip_[leg], torso_, thigh_[leg]);
    dJointSetHingeAnchor(hip_[leg], hx, hy, z0);
    dJointSetHingeAxis(hip_[leg], 0, 1, 0);
    knee_[leg] = dJointCreateHinge(world, nullptr);
    dJointAttach(knee_[leg], thigh_[leg], shank_[leg]);
    dJointSetHingeAnchor(knee_[leg], hx, hy, knee_z);
    dJointSetHingeAxis(knee_[leg], 0, is_fore(leg) && p_.fore_paw_flexes_forward ? 1 : -1, 0);

    const double hs = p_.stop_factor * p_.hip_travel;
    dJointSetHingeParam(hip_[leg], dParamLoStop, -hs);
    dJointSetHingeParam(hip_[leg], dParamHiStop, hs);
    dJointSetHingeParam(knee_[leg], dParamLoStop, -0.2 * p_.stop_factor);
    dJointSetHingeParam(knee_[leg], dParamHiStop, std::min(p_.stop_factor * p_.knee_travel, 3.0));
    for (dJointID j : {hip_[leg], knee_[leg]}) {
      dJointSetHingeParam(j, dParamFMax, p_.servo_max_torque);
      dJointSetHingeParam(j, dParamFudgeFactor, 0.5);
    }
    bodies_[1 + leg] = thigh_[leg];
    bodies_[5 + leg] = shank_[leg];
  }
  for (int k = 0; k < 4; ++k) targets_[k] = 0.0;
  for (int k = 4; k < 8; ++k) targets_[k] = 0.0;
}

Robot::~Robot() = default;  // bodies, joints and geoms belong to the world and space

void Robot::servo() {
  auto drive = [&](dJointID j, double target) {
    const double q = dJointGetHingeAngle(j);
    const double v = std::clamp(p_.servo_gain * (target - q), -p_.servo_max_speed, p_.servo_max_speed);
    dJointSetHingeParam(j, dParamVel, v);
  };
  for (int leg = 0; leg < kLegs; ++leg) {
    drive(hip_[leg], std::clamp(targets_[leg], -p_.hip_travel, p_.hip_travel));
    drive(knee_[leg], std::clamp(targets_[4 + leg], -0.2, p_.knee_travel));
  }
}

double Robot::hip_angle(int leg) const { return dJointGetHingeAngle(hip_[leg]); }
double Robot::knee_flexion(int leg) const { return dJointGetHingeAngle(knee_[leg]); }

void Robot::paw_position(int leg, double out[3]) const {
  const dReal* p = dGeomGetPosition(paw_geom_[leg]);
  out[0] = p[0];
  out[1] = p[1];
  out[2] = p[2];
}

double Robot::paw_front_x(int leg) const { return dGeomGetPosition(paw_geom_[leg])[0] + p_.paw_radius; }
double Robot::paw_back_x(int leg) const { return dGeomGetPosition(paw_geom_[leg])[0] - p_.paw_radius; }

void Robot::attitude(double& yaw, double& pitch, double& roll) const {
  const dReal* r = dBodyGetRotation(torso_);  // row-major 3x4: r[4*i + j] = R(i, j)
  yaw = std::atan2(r[4], r[0]);
  pitch = std::asin(std::clamp(-static_cast<double>(r[8]), -1.0, 1.0));
  roll = std::atan2(r[9], r[10]);
}

void Robot::rotate_about_vertical(double angle) {
  const dReal* c = dBodyGetPosition(torso_);
  const dReal cx = c[0], cy = c[1];
  dMatrix3 rz;
  dRFromAxisAndAngle(rz, 0, 0, 1, angle);
  for (dBodyID b : bodies_) {
    const dReal* p = dBodyGetPosition(b);
    const dReal rel[3] = {p[0] - cx, p[1] - cy, p[2]};
    dReal out[3];
    rotate_z(angle, rel, out);
    dBodySetPosition(b, cx + out[0], cy + out[1], out[2]);
    dMatrix3 r;
    dMultiply0_333(r, rz, dBodyGetRotation(b));
    dBodySetRotation(b, r);
    rotate_z(angle, dBodyGetLinearVel(b), out);
    dBodySetLinearVel(b, out[0], out[1], out[2]);
    rotate_z(angle, dBodyGetAngularVel(b), out);
    dBodySetAngularVel(b, out[0], out[1], out[2]);
  }
}

void Robot::translate(double dx, double dy) {
  for (dBodyID b : bodies_) {
    const dReal* p = dBodyGetPosition(b);
    dBodySetPosition(b, p[0] + dx, p[1] + dy, p[2]);
  }
}

}  // namespace quadruped
