// SPDX-License-Identifier: MIT
/// @file
/// The pose log's writer (quadruped/pose_log.hpp); the format is docs/pose-log.md.
#include "quadruped/pose_log.hpp"

#include <zlib.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace quadruped {

namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the pose log is little-endian: write it on such a host");

enum Record : std::uint8_t {
  kHeader = 1,
  kFrame = 2,
  kTouch = 3,
  kReflex = 4,
  kDetection = 5,
  kTrialStart = 6,
  kSignal = 7,
  kTrialEnd = 8,
  kStride = 9,
  kEnd = 10,
};

constexpr char kMagic[8] = {'H', 'R', 'D', 'L', 'P', 'O', 'S', 'E'};
constexpr std::uint32_t kVersion = 1;

/// Appends values in their little-endian bytes.
struct Bytes {
  explicit Bytes(std::vector<unsigned char>& out) : v(out) {}
  std::vector<unsigned char>& v;
  template <class T>
  Bytes& put(T x) {
    static_assert(std::is_arithmetic_v<T>);
    const auto* p = reinterpret_cast<const unsigned char*>(&x);
    v.insert(v.end(), p, p + sizeof x);
    return *this;
  }
  Bytes& f32(double x) { return put(static_cast<float>(x)); }
};

const char* part_name(Part p) {
  switch (p) {
    case Part::Torso: return "torso";
    case Part::Thigh: return "thigh";
    case Part::Shank: return "shank";
    case Part::Paw: return "paw";
    default: return "other";
  }
}

/// A body's geoms as ODE holds them: shape, sizes and offset from the body frame.
nlohmann::json geoms_of(dBodyID body, Part& part, int& leg) {
  nlohmann::json out = nlohmann::json::array();
  for (dGeomID g = dBodyGetFirstGeom(body); g != nullptr; g = dBodyGetNextGeom(g)) {
    nlohmann::json j;
    const auto* tag = static_cast<const GeomTag*>(dGeomGetData(g));
    if (tag != nullptr) {
      if (tag->part != Part::Paw) part = tag->part;
      leg = tag->leg;
      j["paw"] = tag->part == Part::Paw;
    }
    switch (dGeomGetClass(g)) {
      case dBoxClass: {
        dVector3 s;
        dGeomBoxGetLengths(g, s);
        j["shape"] = "box", j["size"] = {s[0], s[1], s[2]};
        break;
      }
      case dCapsuleClass: {
        dReal r, l;
        dGeomCapsuleGetParams(g, &r, &l);
        j["shape"] = "capsule", j["size"] = {r, l};
        break;
      }
      case dSphereClass:
        j["shape"] = "sphere", j["size"] = {dGeomSphereGetRadius(g)};
        break;
      default:
        continue;
    }
    const dReal* p = dGeomGetOffsetPosition(g);
    dQuaternion q;
    dGeomGetOffsetQuaternion(g, q);
    j["position"] = {p[0], p[1], p[2]};
    j["quaternion"] = {q[0], q[1], q[2], q[3]};
    out.push_back(j);
  }
  return out;
}

std::uint8_t sensor_code(const std::string& s) {
  if (s == "fore") return 1;
  if (s == "base") return 2;
  if (s == "back") return 3;
  return 0;
}

}  // namespace

std::uint8_t touch_code(const PawTouch& t) {
  return static_cast<std::uint8_t>((t.base_ground ? 1 : 0) | (t.base_obstacle ? 2 : 0) | (t.fore_obstacle ? 4 : 0) |
                                   (t.back_obstacle ? 8 : 0) | (t.fore_ground ? 16 : 0) | (t.back_ground ? 32 : 0));
}

PoseLog::PoseLog(const std::string& path, double rate_hz, const World& world, const PoseRunInfo& info)
    : path_(path), w_(world), rate_(rate_hz) {
  if (!(rate_hz > 0) || rate_hz * world.params().dt > 1.0 + 1e-9) {
    throw std::invalid_argument("--poses-rate " + std::to_string(rate_hz) + ": must be in (0, 1/dt = " +
                                std::to_string(1.0 / world.params().dt) + "] Hz");
  }
  gz_ = gzopen(path.c_str(), "wb6");
  if (gz_ == nullptr) throw std::runtime_error("--poses '" + path + "': cannot write (" + std::strerror(errno) + ")");

  const Robot& robot = w_.robot();
  const RobotModel& m = robot.model();
  nlohmann::json bodies = nlohmann::json::array();
  for (std::size_t k = 0; k < m.links.size(); ++k) {
    const dBodyID b = robot.link_body(k);
    if (b == nullptr) continue;
    Part part = Part::Torso;
    int leg = -1;
    nlohmann::json geoms = geoms_of(b, part, leg);
    bodies.push_back({{"name", m.links[k].name}, {"part", part_name(part)}, {"leg", leg}, {"geoms", geoms}});
    body_ids_.push_back(b);
  }
  const RangeScanner& rs = w_.range();
  const WorldParams& wp = w_.params();
  const nlohmann::json header = {
      {"format", "hurdle-pose-log"},
      {"version", kVersion},
      {"scenario", info.scenario},
      {"seed", info.seed},
      {"dt", wp.dt},
      {"rate_hz", rate_hz},
      {"robot", {{"name", m.name}, {"json", m.json_path}, {"urdf", m.urdf_path}}},
      {"legs", {"left_fore", "right_fore", "left_hind", "right_hind"}},
      {"bodies", bodies},
      {"obstacle", {{"depth", wp.obstacle_depth}, {"width", wp.obstacle_width}, {"height", wp.obstacle_height}}},
      {"rays",
       {{"count", rs.count()}, {"max_range", rs.params().max_range}, {"first_angle_deg", rs.params().first_angle_deg},
        {"step_deg", rs.params().step_deg}}},
      {"learner", {{"threshold", info.threshold}, {"phases", info.phases}}}};
  const std::string text = header.dump();
  try {
    if (gzwrite(static_cast<gzFile>(gz_), kMagic, sizeof kMagic) != static_cast<int>(sizeof kMagic)) {
      throw std::runtime_error("--poses '" + path + "': cannot write");
    }
    record(kHeader, std::vector<unsigned char>(text.begin(), text.end()));
  } catch (...) {
    gzclose(static_cast<gzFile>(gz_));
    throw;
  }
}

PoseLog::~PoseLog() {
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; finish() reports to a caller that asks.
  }
}

void PoseLog::record(std::uint8_t type, const std::vector<unsigned char>& payload) {
  auto* f = static_cast<gzFile>(gz_);
  unsigned char head[5] = {type};
  const auto n = static_cast<std::uint32_t>(payload.size());
  std::memcpy(head + 1, &n, 4);
  if (gzwrite(f, head, 5) != 5 || (n > 0 && gzwrite(f, payload.data(), n) != static_cast<int>(n))) {
    throw std::runtime_error("--poses '" + path_ + "': write failed");
  }
}

void PoseLog::tick(double time, const PoseBrainSample& brain) {
  if (finished_) return;
  for (int leg = 0; leg < kLegs; ++leg) {
    const std::uint8_t code = touch_code(w_.touch()[leg]);
    touch_seen_[leg] |= code;
    if (code == touch_now_[leg]) continue;
    touch_now_[leg] = code;
    buf_.clear();
    Bytes(buf_).put(time).put(static_cast<std::uint8_t>(leg)).put(code);
    record(kTouch, buf_);
  }
  if (brain.reflex != reflex_) {
    reflex_ = brain.reflex;
    buf_.clear();
    Bytes(buf_).put(time).put(static_cast<std::uint8_t>(reflex_ ? 1 : 0));
    record(kReflex, buf_);
  }
  if (brain.detections != nullptr && brain.completed_phase >= 0) {
    const int ns = w_.range().count();
    bool any = false;
    for (int i = 0; i < ns; ++i) any = any || brain.detections[i] != 0.0;
    if (any) {
      buf_.clear();
      Bytes b(buf_);
      b.put(time).put(static_cast<std::int32_t>(trial_)).put(static_cast<std::uint16_t>(brain.completed_phase));
      b.put(static_cast<std::uint16_t>(ns));
      for (int i = 0; i < ns; ++i) b.f32(brain.detections[i]);
      record(kDetection, buf_);
    }
  }
  // Frame k is due at k / rate; a tick writes at most one.
  if (time * rate_ + 1e-9 >= static_cast<double>(next_frame_)) {
    write_frame(time, brain);
    next_frame_ = static_cast<long>(std::floor(time * rate_ + 1e-9)) + 1;
  }
}

void PoseLog::write_frame(double time, const PoseBrainSample& brain) {
  buf_.clear();
  Bytes b(buf_);
  const std::uint8_t flags = static_cast<std::uint8_t>((w_.obstacle_active() ? 1 : 0) | (brain.reflex ? 2 : 0));
  b.put(time).put(static_cast<std::int32_t>(trial_)).put(flags);
  for (int leg = 0; leg < kLegs; ++leg) b.put(touch_seen_[leg]);
  touch_seen_.fill(0);
  b.f32(brain.bl).f32(brain.stride_phase);
  const auto oc = w_.obstacle_center();
  b.f32(oc[0]).f32(oc[1]).f32(oc[2]);
  for (dBodyID body : body_ids_) {
    const dReal* p = dBodyGetPosition(body);
    const dReal* q = dBodyGetQuaternion(body);
    b.f32(p[0]).f32(p[1]).f32(p[2]).f32(q[0]).f32(q[1]).f32(q[2]).f32(q[3]);
  }
  const RangeScanner& rs = w_.range();
  const auto& o = rs.origin();
  b.f32(o[0]).f32(o[1]).f32(o[2]);
  const dBodyID torso = w_.robot().torso();
  for (int i = 0; i < rs.count(); ++i) {
    const double a = (rs.params().first_angle_deg + rs.params().step_deg * i) * M_PI / 180.0;
    dVector3 v;
    dBodyVectorToWorld(torso, std::sin(a), 0.0, -std::cos(a), v);
    const double d = rs.distance()[i];
    // What the ray met: the floor where its length matches the floor's
    // distance along it, nothing at full range, else the obstacle.
    const double floor = v[2] < -1e-6 ? o[2] / -v[2] : std::numeric_limits<double>::infinity();
    const std::uint8_t what = d >= rs.params().max_range ? 2 : (w_.obstacle_active() && d < floor - 1e-4) ? 1 : 0;
    b.f32(o[0] + d * v[0]).f32(o[1] + d * v[1]).f32(o[2] + d * v[2]).put(what);
  }
  record(kFrame, buf_);
  ++frames_;
}

void PoseLog::trial_start(const TrialStart& s) {
  if (finished_) return;
  trial_ = s.index;
  buf_.clear();
  const auto oc = w_.obstacle_center();
  Bytes(buf_).put(w_.time()).put(static_cast<std::int32_t>(s.index)).f32(s.distance).f32(oc[0]).f32(oc[1]).f32(oc[2]);
  record(kTrialStart, buf_);
}

void PoseLog::signal(const TrialResult& r) {
  if (finished_) return;
  buf_.clear();
  Bytes(buf_)
      .put(w_.time())
      .put(static_cast<std::int32_t>(r.index))
      .put(static_cast<std::int8_t>(r.signal))
      .put(static_cast<std::uint8_t>(r.signal_applied ? 1 : 0))
      .put(sensor_code(r.sensor));
  record(kSignal, buf_);
  ++signals_;
}

void PoseLog::trial_end(const TrialResult& r) {
  if (finished_) return;
  buf_.clear();
  const std::uint8_t flags =
      static_cast<std::uint8_t>((r.cleared ? 1 : 0) | (r.fallen ? 2 : 0) | (r.signal_applied ? 4 : 0));
  Bytes(buf_)
      .put(w_.time())
      .put(static_cast<std::int32_t>(r.index))
      .put(static_cast<std::int8_t>(r.signal))
      .put(flags)
      .put(sensor_code(r.sensor))
      .put(static_cast<std::uint16_t>(std::min(r.collisions, 65535)))
      .put(static_cast<std::uint16_t>(std::min(r.reflexes, 65535)))
      .f32(r.distance)
      .f32(r.duration)
      .f32(r.mean_stride);
  record(kTrialEnd, buf_);
  trial_ = -1;
  ++trials_;
}

void PoseLog::stride(const StrideRecord& s) {
  if (finished_) return;
  buf_.clear();
  Bytes(buf_).put(s.time).put(static_cast<std::int32_t>(s.trial)).f32(s.length).put(static_cast<std::uint8_t>(s.reflex));
  record(kStride, buf_);
}

void PoseLog::finish() {
  if (finished_) return;
  finished_ = true;
  buf_.clear();
  Bytes(buf_)
      .put(w_.time())
      .put(static_cast<std::uint32_t>(frames_))
      .put(static_cast<std::uint32_t>(trials_))
      .put(static_cast<std::uint32_t>(signals_));
  record(kEnd, buf_);
  const int rc = gzclose(static_cast<gzFile>(gz_));
  gz_ = nullptr;
  if (rc != Z_OK) throw std::runtime_error("--poses '" + path_ + "': closing failed (disk full?)");
}

}  // namespace quadruped
