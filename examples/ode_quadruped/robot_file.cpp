// SPDX-License-Identifier: MIT
/// @file
/// Loads a robot's URDF (urdfdom) and JSON side file (nlohmann-json) and checks them.
#include "quadruped/robot_file.hpp"

#include <nlohmann/json.hpp>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "quadruped/scenario.hpp"

#ifndef HURDLE_QUADRUPED_ROBOTS_DIR
#define HURDLE_QUADRUPED_ROBOTS_DIR "robots"
#endif

namespace quadruped {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const char* const kLegNames[kLegs] = {"left_fore", "right_fore", "left_hind", "right_hind"};

/// Reads one side file, naming the file and the element in every complaint.
class SideFile {
 public:
  explicit SideFile(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& problem) const {
    throw RobotFileError(file_ + ": " + element + ": " + problem);
  }
  const json& need(const json& obj, const std::string& key, const std::string& path) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }
  const json& object(const json& obj, const std::string& key, const std::string& path) const {
    const json& v = need(obj, key, path);
    if (!v.is_object()) fail(join(path, key), "must be an object, got " + v.dump());
    return v;
  }
  /// A number in [lo, hi] (lo excluded when lo_open).
  double number(const json& obj, const std::string& key, const std::string& path, double lo, double hi,
                bool lo_open = false) const {
    const json& v = need(obj, key, path);
    if (!v.is_number()) fail(join(path, key), "must be a number, got " + v.dump());
    const double x = v.get<double>();
    if (!std::isfinite(x) || x > hi || (lo_open ? x <= lo : x < lo)) {
      std::ostringstream s;
      s << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "], got " << v.dump();
      fail(join(path, key), s.str());
    }
    return x;
  }
  int integer(const json& obj, const std::string& key, const std::string& path, int lo, int hi) const {
    const json& v = need(obj, key, path);
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi) {
      fail(join(path, key), "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                                v.dump());
    }
    return v.get<int>();
  }
  std::string string(const json& obj, const std::string& key, const std::string& path) const {
    const json& v = need(obj, key, path);
    if (!v.is_string() || v.get<std::string>().empty()) fail(join(path, key), "must be a name, got " + v.dump());
    return v.get<std::string>();
  }
  /// A typo in a key would otherwise silently keep a default.
  void only(const json& obj, std::initializer_list<const char*> keys, const std::string& path) const {
    for (const auto& [k, v] : obj.items()) {
      (void)v;
      if (std::none_of(keys.begin(), keys.end(), [&k](const char* a) { return k == a; })) {
        std::string known;
        for (const char* a : keys) known += (known.empty() ? "" : ", ") + std::string(a);
        fail(join(path, k), "unknown key (known here: " + known + ")");
      }
    }
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

bool is_identity(const urdf::Rotation& r) { return r.x == 0 && r.y == 0 && r.z == 0; }

/// Turns urdfdom's model into LinkSpecs and JointSpecs, checking what ODE needs.
void read_body(const std::string& urdf_file, const urdf::ModelInterface& u, RobotModel& m) {
  auto fail = [&urdf_file](const std::string& element, const std::string& problem) {
    throw RobotFileError(urdf_file + ": " + element + ": " + problem);
  };
  const urdf::LinkConstSharedPtr root = u.getRoot();
  if (!root) fail("robot", "has no root link");
  std::map<std::string, int> index;
  std::vector<urdf::LinkConstSharedPtr> order{root};
  for (const auto& [name, link] : u.links_) {
    if (link != root) order.push_back(link);
  }
  for (const auto& link : order) {
    const std::string el = "link '" + link->name + "'";
    LinkSpec l;
    l.name = link->name;
    if (!link->inertial) fail(el, "has no <inertial> (every link is a rigid body here and needs a mass)");
    const urdf::Inertial& in = *link->inertial;
    if (!(in.mass > 0) || !std::isfinite(in.mass)) {
      std::ostringstream s;
      s << "mass must be > 0 kg, got " << in.mass;
      fail(el, s.str());
    }
    l.mass = in.mass;
    l.inertia = {in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz};
    // Positive definite (Sylvester's criterion), as ODE's dMassCheck requires.
    const double d1 = in.ixx, d2 = in.ixx * in.iyy - in.ixy * in.ixy;
    const double d3 = in.ixx * (in.iyy * in.izz - in.iyz * in.iyz) - in.ixy * (in.ixy * in.izz - in.iyz * in.ixz) +
                      in.ixz * (in.ixy * in.iyz - in.iyy * in.ixz);
    if (!(d1 > 0 && d2 > 0 && d3 > 0)) fail(el, "inertia is not positive definite");
    if (!(in.ixx + in.iyy >= in.izz && in.iyy + in.izz >= in.ixx && in.izz + in.ixx >= in.iyy)) {
      fail(el, "inertia breaks the triangle inequality (no rigid body has it)");
    }
    if (!is_identity(in.origin.rotation)) fail(el, "<inertial><origin rpy> must be 0 0 0 (give the inertia in link axes)");
    l.com = {in.origin.position.x, in.origin.position.y, in.origin.position.z};
    for (const auto& c : link->collision_array) {
      const std::string gel = el + " collision '" + c->name + "'";
      if (!c->geometry) fail(gel, "has no geometry");
      GeomSpec g;
      g.name = c->name;
      g.position = {c->origin.position.x, c->origin.position.y, c->origin.position.z};
      g.rotated = !is_identity(c->origin.rotation);
      g.quaternion = {c->origin.rotation.w, c->origin.rotation.x, c->origin.rotation.y, c->origin.rotation.z};
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*c->geometry);
          g.shape = GeomSpec::Shape::box;
          g.size = {b.dim.x, b.dim.y, b.dim.z};
          if (!(b.dim.x > 0 && b.dim.y > 0 && b.dim.z > 0)) fail(gel, "box sizes must be > 0 m");
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
          g.shape = GeomSpec::Shape::capsule;
          g.size = {cy.radius, cy.length, 0.0};
          if (!(cy.radius > 0)) fail(gel, "cylinder radius must be > 0 m");
          if (!(cy.length > 0)) fail(gel, "cylinder length must be > 0 m");
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(*c->geometry);
          g.shape = GeomSpec::Shape::sphere;
          g.size = {s.radius, 0.0, 0.0};
          if (!(s.radius > 0)) fail(gel, "sphere radius must be > 0 m");
          break;
        }
        default:
          fail(gel, "meshes are not supported (use boxes, cylinders and spheres)");
      }
      l.geoms.push_back(g);
    }
    index[l.name] = static_cast<int>(m.links.size());
    m.links.push_back(std::move(l));
  }
  for (const auto& [name, j] : u.joints_) {
    const std::string el = "joint '" + name + "'";
    JointSpec s;
    s.name = name;
    s.parent = index.at(j->parent_link_name);
    s.child = index.at(j->child_link_name);
    if (j->type != urdf::Joint::REVOLUTE) fail(el, "must be revolute (every joint is a servoed hinge here)");
    if (!is_identity(j->parent_to_joint_origin_transform.rotation)) {
      fail(el, "<origin rpy> must be 0 0 0 (links keep the torso's axes in the zero pose)");
    }
    const auto& o = j->parent_to_joint_origin_transform.position;
    s.origin = {o.x, o.y, o.z};
    const double n = std::sqrt(j->axis.x * j->axis.x + j->axis.y * j->axis.y + j->axis.z * j->axis.z);
    if (!(n > 0)) fail(el, "axis must not be zero");
    s.axis = {j->axis.x / n, j->axis.y / n, j->axis.z / n};
    if (n == 1.0) s.axis = {j->axis.x, j->axis.y, j->axis.z};
    if (!j->limits) fail(el, "needs <limit lower upper effort velocity>");
    s.lower = j->limits->lower, s.upper = j->limits->upper;
    s.effort = j->limits->effort, s.velocity = j->limits->velocity;
    if (!(s.lower < s.upper)) fail(el, "limit lower must be below upper");
    if (!(s.effort > 0)) fail(el, "limit effort (servo torque, N m) must be > 0");
    if (!(s.velocity > 0)) fail(el, "limit velocity (servo speed, rad/s) must be > 0");
    m.joints.push_back(s);
  }
}

int joint_named(const RobotModel& m, const std::string& name) {
  for (std::size_t k = 0; k < m.joints.size(); ++k) {
    if (m.joints[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

std::string joint_list(const RobotModel& m) {
  std::string s;
  for (const auto& j : m.joints) s += (s.empty() ? "" : ", ") + j.name;
  return s;
}

}  // namespace

std::string robot_json_path(const std::string& name_or_path) {
  const bool is_name = name_or_path.find('/') == std::string::npos && name_or_path.find('.') == std::string::npos;
  if (is_name) return std::string(HURDLE_QUADRUPED_ROBOTS_DIR) + "/" + name_or_path + ".json";
  return name_or_path;
}

void apply_robot(Options& o, const std::string& name_or_path) {
  const std::string json_file = robot_json_path(name_or_path);
  const SideFile f(json_file);
  std::ifstream in(json_file);
  if (!in) {
    throw RobotFileError(json_file + ": cannot open" +
                         (json_file == name_or_path ? std::string() : " (robot '" + name_or_path + "'; built in: bioloid, aibo)"));
  }
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw RobotFileError(json_file + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) f.fail("(top level)", "must be an object");
  f.only(j, {"urdf", "legs", "held_joints", "servo", "range_sensors", "touch", "gait", "reflex", "learner", "physics",
             "about"}, "");

  auto m = std::make_shared<RobotModel>();
  m->json_path = json_file;
  m->urdf_path = (fs::path(json_file).parent_path() / f.string(j, "urdf", "")).lexically_normal().string();
  if (!fs::is_regular_file(m->urdf_path)) f.fail("urdf", "no such file: " + m->urdf_path);
  const urdf::ModelInterfaceSharedPtr u = urdf::parseURDFFile(m->urdf_path);
  if (!u) throw RobotFileError(m->urdf_path + ": not a URDF urdfdom can read (its own message is above)");
  m->name = u->getName();
  read_body(m->urdf_path, *u, *m);

  // Legs: hip and knee by name, the paw by its collision's name; the chain
  // from the torso to the paw's link is the leg.
  const json& legs = f.object(j, "legs", "");
  f.only(legs, {"left_fore", "right_fore", "left_hind", "right_hind"}, "legs");
  const json empty = json::object();
  const json& held = j.contains("held_joints") ? f.object(j, "held_joints", "") : empty;
  std::vector<int> owner(m->joints.size(), -1);
  for (int leg = 0; leg < kLegs; ++leg) {
    const std::string path = std::string("legs.") + kLegNames[leg];
    const json& lj = f.object(legs, kLegNames[leg], "legs");
    f.only(lj, {"hip", "knee", "paw"}, path);
    LegSpec& ls = m->legs[leg];
    for (const char* key : {"hip", "knee"}) {
      const std::string name = f.string(lj, key, path);
      const int k = joint_named(*m, name);
      if (k < 0) f.fail(path + "." + key, "joint '" + name + "' is not in " + m->urdf_path + " (its joints: " + joint_list(*m) + ")");
      (std::string(key) == "hip" ? ls.hip : ls.knee) = k;
    }
    const std::string paw = f.string(lj, "paw", path);
    // Walk up from the knee's child to the torso, then take the paw from the
    // links at and below the knee.
    std::vector<int> chain;
    for (int link = m->joints[ls.knee].child; link != 0;) {
      chain.push_back(link);
      int up = -1;
      for (std::size_t k = 0; k < m->joints.size(); ++k) {
        if (m->joints[k].child == link) up = static_cast<int>(k);
      }
      if (up < 0) f.fail(path + ".knee", "link '" + m->links[link].name + "' is not connected to the torso");
      link = m->joints[up].parent;
    }
    std::reverse(chain.begin(), chain.end());
    // Links below the knee's child (a foot on its own joint) are followed too.
    for (bool grew = true; grew;) {
      grew = false;
      for (std::size_t k = 0; k < m->joints.size(); ++k) {
        if (m->joints[k].parent == chain.back() && owner[k] < 0) {
          chain.push_back(m->joints[k].child);
          grew = true;
          break;
        }
      }
    }
    for (int link : chain) {
      for (std::size_t k = 0; k < m->joints.size(); ++k) {
        if (m->joints[k].child != link) continue;
        if (owner[k] >= 0) f.fail(path, "joint '" + m->joints[k].name + "' is already on leg " + kLegNames[owner[k]]);
        owner[k] = leg;
        ls.links.push_back(link);
        ls.joints.push_back(static_cast<int>(k));
      }
    }
    if (std::find(ls.joints.begin(), ls.joints.end(), ls.hip) == ls.joints.end()) {
      f.fail(path + ".hip", "joint '" + m->joints[ls.hip].name + "' is not above the knee '" + m->joints[ls.knee].name + "'");
    }
    if (ls.joints.front() != ls.hip) {
      f.fail(path + ".hip", "joint '" + m->joints[ls.hip].name + "' must be the first joint below the torso (it is '" +
                                m->joints[ls.joints.front()].name + "')");
    }
    const auto knee_at = std::find(ls.joints.begin(), ls.joints.end(), ls.knee) - ls.joints.begin();
    for (std::size_t k = static_cast<std::size_t>(knee_at); k < ls.links.size() && ls.paw_link < 0; ++k) {
      const auto& geoms = m->links[ls.links[k]].geoms;
      for (std::size_t g = 0; g < geoms.size(); ++g) {
        if (geoms[g].name == paw) ls.paw_link = ls.links[k], ls.paw_geom = static_cast<int>(g);
      }
    }
    if (ls.paw_link < 0) f.fail(path + ".paw", "no collision named '" + paw + "' on the links below the knee in " + m->urdf_path);
    for (int k : ls.joints) {
      if (k == ls.hip || k == ls.knee) continue;
      JointSpec& js = m->joints[k];
      if (!held.contains(js.name)) {
        f.fail(path, "joint '" + js.name + "' is neither the leg's hip nor its knee: list it in held_joints");
      }
      js.held = true;
      js.hold_angle = f.number(held, js.name, "held_joints", js.lower, js.upper);
    }
  }
  for (const auto& [name, v] : held.items()) {
    (void)v;
    const int k = joint_named(*m, name);
    if (k < 0) f.fail("held_joints." + name, "joint '" + name + "' is not in " + m->urdf_path + " (its joints: " + joint_list(*m) + ")");
    if (!m->joints[k].held) f.fail("held_joints." + name, "is a leg's hip or knee, or on no leg");
  }
  for (std::size_t k = 0; k < m->joints.size(); ++k) {
    if (owner[k] < 0) {
      throw RobotFileError(m->urdf_path + ": joint '" + m->joints[k].name +
                           "': on no leg (every link hangs from the torso through one of the four legs)");
    }
  }
  // One servo model drives every joint (the command line's --servo-speed).
  const JointSpec& first = m->joints[m->legs[0].hip];
  for (const auto& js : m->joints) {
    if (js.effort != first.effort || js.velocity != first.velocity) {
      throw RobotFileError(m->urdf_path + ": joint '" + js.name + "': limit effort and velocity must be those of '" +
                           first.name + "' (one servo model drives every joint)");
    }
  }

  RobotParams& rp = o.robot;
  rp.servo_max_torque = first.effort;
  rp.servo_max_speed = first.velocity;
  if (j.contains("servo")) {
    const json& s = f.object(j, "servo", "");
    f.only(s, {"gain", "fudge_factor", "stop_factor"}, "servo");
    if (s.contains("gain")) rp.servo_gain = f.number(s, "gain", "servo", 0, 1e4, true);
    if (s.contains("fudge_factor")) m->servo_fudge = f.number(s, "fudge_factor", "servo", 0, 1, true);
    if (s.contains("stop_factor")) rp.stop_factor = f.number(s, "stop_factor", "servo", 1, 3);
  }

  const json& rs = f.object(j, "range_sensors", "");
  const std::string rsp = "range_sensors";
  f.only(rs, {"link", "point", "height", "stance_height_factor", "first_angle_deg", "spacing_deg", "count", "max_range", "table"}, rsp);
  const std::string mount = f.string(rs, "link", rsp);
  if (mount != m->links[0].name) f.fail(rsp + ".link", "must be the root link '" + m->links[0].name + "', got '" + mount + "'");
  const json& pt = f.need(rs, "point", rsp);
  if (!pt.is_array() || pt.size() != 2 || !pt[0].is_number() || !pt[1].is_number()) {
    f.fail(rsp + ".point", "must be [x, y] in m on the torso, got " + pt.dump());
  }
  m->sensor_point = {pt[0].get<double>(), pt[1].get<double>()};
  RangeParams& r = o.range;
  r.count = f.integer(rs, "count", rsp, 1, 16);
  r.mount_height = f.number(rs, "height", rsp, 0, 10, true);
  if (rs.contains("stance_height_factor")) m->stance_height_factor = f.number(rs, "stance_height_factor", rsp, 0, 1.5, true);
  r.first_angle_deg = f.number(rs, "first_angle_deg", rsp, 0, 90);
  r.step_deg = f.number(rs, "spacing_deg", rsp, 0, 90, true);
  if (r.first_angle_deg + r.step_deg * (r.count - 1) >= 90) {
    f.fail(rsp, "the last ray (first_angle_deg + (count - 1) spacing_deg) must point below the horizon (< 90)");
  }
  r.max_range = f.number(rs, "max_range", rsp, 0, 100, true);
  if (rs.contains("table")) {
    const json& t = f.object(rs, "table", rsp);
    f.only(t, {"distance", "value", "noise"}, rsp + ".table");
    std::array<std::array<double, 4>*, 3> rows{&r.lookup.distance, &r.lookup.value, &r.lookup.noise};
    const char* names[3] = {"distance", "value", "noise"};
    for (int k = 0; k < 3; ++k) {
      const json& a = f.need(t, names[k], rsp + ".table");
      if (!a.is_array() || a.size() != 4) f.fail(rsp + ".table." + names[k], "must be 4 numbers, got " + a.dump());
      for (std::size_t i = 0; i < 4; ++i) {
        if (!a[i].is_number() || !(a[i].get<double>() >= 0)) f.fail(rsp + ".table." + names[k], "must be numbers >= 0, got " + a.dump());
        (*rows[k])[i] = a[i].get<double>();
      }
    }
    for (std::size_t i = 1; i < 4; ++i) {
      if (!(r.lookup.distance[i] > r.lookup.distance[i - 1])) f.fail(rsp + ".table.distance", "must increase");
    }
  }

  if (j.contains("touch")) {
    const json& t = f.object(j, "touch", "");
    f.only(t, {"base_normal_z"}, "touch");
    m->base_normal_z = f.number(t, "base_normal_z", "touch", 0, 1, true);
  }

  const json& g = f.object(j, "gait", "");
  f.only(g, {"period", "duty_factor", "phase_relation", "hip_amplitude", "knee_amplitude", "knee_offset",
             "fore_hip_offset", "hind_hip_offset"}, "gait");
  GaitSettings& gs = o.gait;
  gs.period = f.number(g, "period", "gait", 0, 100, true);
  gs.duty_factor = f.number(g, "duty_factor", "gait", 0.5, 1, false);
  gs.phase_relation = f.number(g, "phase_relation", "gait", 0, 1);
  gs.hip_amplitude = f.number(g, "hip_amplitude", "gait", 0, 3, true);
  gs.knee_amplitude = f.number(g, "knee_amplitude", "gait", 0, 3);
  gs.knee_offset = f.number(g, "knee_offset", "gait", -3, 3);
  gs.fore_hip_offset = f.number(g, "fore_hip_offset", "gait", -3, 3);
  gs.hind_hip_offset = f.number(g, "hind_hip_offset", "gait", -3, 3);

  const json& rf = f.object(j, "reflex", "");
  f.only(rf, {"hip", "knee", "hip_hold", "distance_factor", "arming_hysteresis"}, "reflex");
  gs.reflex_hip = f.number(rf, "hip", "reflex", 0, 3);
  gs.reflex_knee = f.number(rf, "knee", "reflex", 0, 3);
  if (rf.contains("hip_hold")) gs.reflex_hip_hold = f.number(rf, "hip_hold", "reflex", 0, 5);
  if (rf.contains("arming_hysteresis"))
    gs.reflex_hysteresis = f.number(rf, "arming_hysteresis", "reflex", 0, 0.49);
  if (rf.contains("distance_factor")) o.trial.reflex_k = f.number(rf, "distance_factor", "reflex", 0.01, 5);

  if (j.contains("physics")) {
    const json& ph = f.object(j, "physics", "");
    f.only(ph, {"quickstep_iterations"}, "physics");
    o.world.quickstep_iterations = f.integer(ph, "quickstep_iterations", "physics", 1, 1000);
  }

  const json& l = f.object(j, "learner", "");
  f.only(l, {"sensors", "phases", "features", "stride_gain"}, "learner");
  const int sensors = f.integer(l, "sensors", "learner", 1, 16);
  if (sensors != r.count) {
    f.fail("learner.sensors", "the learner's grid has " + std::to_string(sensors) + " sensors but range_sensors.count is " +
                                  std::to_string(r.count));
  }
  o.learner.phases = f.integer(l, "phases", "learner", 2, 1000);
  // k_bl is rad of this robot's hip amplitude per unit of bl: the robot's.
  if (l.contains("stride_gain")) o.learner.stride_gain = f.number(l, "stride_gain", "learner", 0, 100);
  const json& feats = f.need(l, "features", "learner");
  if (!feats.is_array() || feats.empty()) f.fail("learner.features", "must be a list of feature names");
  const std::map<std::string, Feature> kinds = {{"hip_swing", Feature::hip_swing},
                                                {"knee", Feature::knee},
                                                {"base_touch", Feature::base_touch},
                                                {"pitch", Feature::pitch},
                                                {"roll", Feature::roll}};
  for (const json& e : feats) {
    const auto it = e.is_string() ? kinds.find(e.get<std::string>()) : kinds.end();
    if (it == kinds.end()) {
      f.fail("learner.features", "unknown feature " + e.dump() + " (hip_swing, knee, base_touch: one per leg; pitch, roll)");
    }
    const bool per_leg = it->second != Feature::pitch && it->second != Feature::roll;
    for (int leg = 0; leg < (per_leg ? kLegs : 1); ++leg) {
      m->features.push_back(it->second);
      m->feature_legs.push_back(per_leg ? leg : -1);
    }
  }
  if (m->features.size() > 16) f.fail("learner.features", "at most 16 features");
  o.learner.features = static_cast<int>(m->features.size());
  rp.model = std::move(m);
}

}  // namespace quadruped
