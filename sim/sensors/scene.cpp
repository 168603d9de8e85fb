#include "sim/sensors/scene.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "sim/sensors/scene_internal.hpp"

namespace cocarry::sim {

namespace {

using detail::BodyRecord;
using detail::GeometrySlot;
using detail::PartRecord;
using detail::SceneImpl;

// A group's BVH is refit while its bodies keep their relative poses (and the group its
// orientation) to within this; beyond, refit boxes grow loose and it is rebuilt.
constexpr double kRebuildDrift_m = 0.05;
constexpr unsigned kStaticGeomId = 0;  // body slot k has geomID k + 1

void check_mesh(const Mesh& m) {
  const auto n = m.triangles.size();
  if (m.colors.size() != n || m.textured.size() != n)
    throw std::invalid_argument("Scene: mesh has " + std::to_string(n) + " triangles but " +
                                std::to_string(m.colors.size()) + " colours and " +
                                std::to_string(m.textured.size()) + " texture flags");
  const int nv = static_cast<int>(m.vertices_m.size());
  for (const auto& t : m.triangles)
    if ((t.array() < 0).any() || (t.array() >= nv).any())
      throw std::invalid_argument("Scene: triangle index out of range (" + std::to_string(nv) + " vertices)");
}

PartRecord make_part(Mesh mesh, std::vector<Eigen::Vector3f> texture_vertices_m) {
  PartRecord rec;
  rec.texture_vertices_m = std::move(texture_vertices_m);
  rec.normals.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n =
        (mesh.vertices_m[t[1]] - mesh.vertices_m[t[0]]).cross(mesh.vertices_m[t[2]] - mesh.vertices_m[t[0]]);
    const float len = n.norm();
    rec.normals.push_back(len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ());
  }
  for (const auto& v : mesh.vertices_m) rec.radius_m = std::max(rec.radius_m, v.norm());
  if (std::find(mesh.textured.begin(), mesh.textured.end(), std::uint8_t{1}) != mesh.textured.end()) {
    const CheckerTexture& tx = mesh.texture;
    rec.square_colors.reserve(static_cast<std::size_t>(tx.squares_x) *
                              static_cast<std::size_t>(tx.squares_y));
    for (int j = 0; j < tx.squares_y; ++j)
      for (int i = 0; i < tx.squares_x; ++i) rec.square_colors.push_back(texture_square_color(tx, i, j));
  }
  rec.mesh = std::move(mesh);
  return rec;
}

// A triangle geometry over the given parts (index buffer filled, vertex buffer
// allocated, not written); sets each part's first_tri.
RTCGeometry new_geometry(RTCDevice device, const std::vector<PartRecord*>& parts,
                         std::vector<const PartRecord*>& triangle_parts) {
  std::size_t nv = 0, nt = 0;
  for (const PartRecord* p : parts) {
    nv += p->mesh.vertices_m.size();
    nt += p->mesh.triangles.size();
  }
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv);
  auto* idx = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
  triangle_parts.clear();
  triangle_parts.reserve(nt);
  unsigned v0 = 0;
  for (PartRecord* p : parts) {
    p->first_tri = static_cast<unsigned>(triangle_parts.size());
    for (const auto& t : p->mesh.triangles) {
      for (int k = 0; k < 3; ++k) *idx++ = v0 + static_cast<unsigned>(t[k]);
      triangle_parts.push_back(p);
    }
    v0 += static_cast<unsigned>(p->mesh.vertices_m.size());
  }
  return g;
}

// Writes the world vertices of `parts` (placed by `poses`) into g's vertex buffer.
void write_vertices(RTCGeometry g, const std::vector<const Mesh*>& meshes,
                    const std::vector<const Eigen::Isometry3d*>& poses) {
  auto* v = static_cast<float*>(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_VERTEX, 0));
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const Eigen::Matrix3f R = poses[i]->linear().cast<float>();
    const Eigen::Vector3f t = poses[i]->translation().cast<float>();
    for (const Eigen::Vector3f& p : meshes[i]->vertices_m) {
      const Eigen::Vector3f w = R * p + t;
      v[0] = w.x();
      v[1] = w.y();
      v[2] = w.z();
      v += 3;
    }
  }
  rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
}

void attach(SceneImpl& s, RTCGeometry g, unsigned geom_id) {
  rtcAttachGeometryByID(s.top, g, geom_id);
  if (s.triangle_parts.size() <= geom_id) s.triangle_parts.resize(geom_id + 1);
}

void detach(SceneImpl& s, RTCGeometry& g, unsigned geom_id) {
  if (!g) return;
  rtcDetachGeometry(s.top, geom_id);
  rtcReleaseGeometry(g);
  g = nullptr;
  if (geom_id < s.triangle_parts.size()) s.triangle_parts[geom_id].clear();
}

void rebuild_static(SceneImpl& s) {
  detach(s, s.static_geometry, kStaticGeomId);
  if (!s.statics.empty()) {
    std::vector<PartRecord*> parts;
    std::vector<const Mesh*> meshes;
    std::vector<const Eigen::Isometry3d*> poses;
    static const Eigen::Isometry3d kIdentity = Eigen::Isometry3d::Identity();
    for (PartRecord& p : s.statics) {
      parts.push_back(&p);
      meshes.push_back(&p.mesh);
      poses.push_back(&kIdentity);
    }
    if (s.triangle_parts.size() <= kStaticGeomId) s.triangle_parts.resize(kStaticGeomId + 1);
    RTCGeometry g = new_geometry(s.device, parts, s.triangle_parts[kStaticGeomId]);
    write_vertices(g, meshes, poses);
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(g);
    attach(s, g, kStaticGeomId);
    s.static_geometry = g;
  }
  s.static_dirty = false;
  s.top_dirty = true;
}

// (Re)creates slot k's geometry from its bodies' current poses: a fresh BVH build.
void build_slot(SceneImpl& s, std::size_t k) {
  GeometrySlot& slot = s.slots[k];
  const unsigned geom_id = static_cast<unsigned>(k) + 1;
  std::vector<const PartRecord*> triangle_parts;
  std::vector<PartRecord*> parts;
  std::vector<const Mesh*> meshes;
  std::vector<const Eigen::Isometry3d*> poses;
  slot.T_world_body_at_build.clear();
  slot.radius_m = 0;
  const Eigen::Vector3d origin =
      s.bodies[static_cast<std::size_t>(slot.bodies.front())].T_world_body.translation();
  for (int b : slot.bodies) {
    BodyRecord& body = s.bodies[static_cast<std::size_t>(b)];
    parts.push_back(&body.part);
    meshes.push_back(&body.part.mesh);
    poses.push_back(&body.T_world_body);
    body.part.R_world_part = body.T_world_body.linear().cast<float>();
    body.moved = false;
    slot.T_world_body_at_build.push_back(body.T_world_body);
    slot.radius_m =
        std::max(slot.radius_m, (body.T_world_body.translation() - origin).norm() + body.part.radius_m);
  }
  RTCGeometry g = new_geometry(s.device, parts, triangle_parts);
  write_vertices(g, meshes, poses);
  rtcSetGeometryMask(g, s.bodies[static_cast<std::size_t>(slot.bodies.front())].mask);
  // REFIT: built once now, refit by later commits of this geometry.
  rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
  rtcCommitGeometry(g);
  detach(s, slot.geometry, geom_id);
  attach(s, g, geom_id);
  s.triangle_parts[geom_id] = std::move(triangle_parts);
  slot.geometry = g;
  slot.geom_id = geom_id;
  s.top_dirty = true;
}

// Regroups the visible bodies into slots by (group, mask) and builds them all.
void rebuild_layout(SceneImpl& s) {
  for (std::size_t k = 0; k < s.slots.size(); ++k)
    detach(s, s.slots[k].geometry, static_cast<unsigned>(k) + 1);
  s.slots.clear();
  std::map<std::pair<int, std::uint32_t>, std::size_t> slot_of;
  for (std::size_t b = 0; b < s.bodies.size(); ++b) {
    BodyRecord& body = s.bodies[b];
    body.slot = -1;
    if (!body.visible) continue;
    const auto key = std::make_pair(body.group, body.mask);
    auto it = slot_of.find(key);
    if (it == slot_of.end()) {
      it = slot_of.emplace(key, s.slots.size()).first;
      s.slots.emplace_back();
    }
    body.slot = static_cast<int>(it->second);
    s.slots[it->second].bodies.push_back(static_cast<int>(b));
  }
  for (std::size_t k = 0; k < s.slots.size(); ++k) build_slot(s, k);
  s.layout_dirty = false;
  s.top_dirty = true;
}

// How far the slot's bodies moved from a rigid motion of the whole group since the
// last build, counting the group's rotation too: a bound on how much looser refit boxes
// got [m].
double drift_m(const SceneImpl& s, const GeometrySlot& slot) {
  const Eigen::Isometry3d& T0 = s.bodies[static_cast<std::size_t>(slot.bodies.front())].T_world_body;
  const Eigen::Isometry3d M = T0 * slot.T_world_body_at_build.front().inverse();
  double drift = Eigen::AngleAxisd(M.linear()).angle() * slot.radius_m;
  for (std::size_t i = 1; i < slot.bodies.size(); ++i) {
    const BodyRecord& body = s.bodies[static_cast<std::size_t>(slot.bodies[i])];
    const Eigen::Isometry3d predicted = M * slot.T_world_body_at_build[i];
    const double angle =
        Eigen::AngleAxisd(predicted.linear().transpose() * body.T_world_body.linear()).angle();
    drift = std::max(drift, (body.T_world_body.translation() - predicted.translation()).norm() +
                                angle * body.part.radius_m);
  }
  return drift;
}

void update_slot(SceneImpl& s, std::size_t k) {
  GeometrySlot& slot = s.slots[k];
  bool moved = false;
  for (int b : slot.bodies) moved |= s.bodies[static_cast<std::size_t>(b)].moved;
  if (!moved) return;
  if (drift_m(s, slot) > kRebuildDrift_m) {
    build_slot(s, k);
    return;
  }
  s.moved_meshes.clear();
  s.moved_poses.clear();
  for (int b : slot.bodies) {
    BodyRecord& body = s.bodies[static_cast<std::size_t>(b)];
    s.moved_meshes.push_back(&body.part.mesh);
    s.moved_poses.push_back(&body.T_world_body);
    body.part.R_world_part = body.T_world_body.linear().cast<float>();
    body.moved = false;
  }
  write_vertices(slot.geometry, s.moved_meshes, s.moved_poses);
  rtcCommitGeometry(slot.geometry);
  s.top_dirty = true;
}

BodyRecord& body_record(SceneImpl& s, BodyId body) {
  if (body < 0 || body >= static_cast<int>(s.bodies.size()))
    throw std::out_of_range("Scene: no body " + std::to_string(body));
  return s.bodies[static_cast<std::size_t>(body)];
}

}  // namespace

Scene::Scene() : impl_(std::make_unique<SceneImpl>()) {
  SceneImpl& s = *impl_;
  // One build thread: scene builds are small, and the sensors own the two cores.
  s.device = rtcNewDevice("threads=1");
  if (!s.device)
    throw std::runtime_error("Scene: rtcNewDevice failed, error " +
                             std::to_string(rtcGetDeviceError(nullptr)));
  s.top = rtcNewScene(s.device);
  // DYNAMIC: a commit keeps the BVHs of unchanged geometries and rebuilds the top level.
  rtcSetSceneFlags(s.top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(s.top, RTC_BUILD_QUALITY_LOW);
}

Scene::~Scene() {
  if (!impl_) return;
  SceneImpl& s = *impl_;
  if (s.static_geometry) rtcReleaseGeometry(s.static_geometry);
  for (auto& slot : s.slots)
    if (slot.geometry) rtcReleaseGeometry(slot.geometry);
  if (s.top) rtcReleaseScene(s.top);
  if (s.device) rtcReleaseDevice(s.device);
}

Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&& other) noexcept {
  if (this != &other) {
    Scene dead(std::move(*this));
    impl_ = std::move(other.impl_);
  }
  return *this;
}

void Scene::add_static(const Mesh& mesh, const Eigen::Isometry3d& T_world_mesh) {
  check_mesh(mesh);
  Mesh world = mesh;
  world.transform(T_world_mesh.cast<float>());
  impl_->statics.push_back(make_part(std::move(world), mesh.vertices_m));
  impl_->statics.back().in_world_frame = true;
  impl_->static_dirty = true;
  impl_->triangles += mesh.triangle_count();
}

BodyGroupId Scene::add_group() { return impl_->groups++; }

BodyId Scene::add_body(const Mesh& mesh, const Eigen::Isometry3d& T_world_body, BodyGroupId group) {
  check_mesh(mesh);
  SceneImpl& s = *impl_;
  if (group != kOwnGroup && (group < 0 || group >= s.groups))
    throw std::out_of_range("Scene: no body group " + std::to_string(group));
  BodyRecord body;
  body.part = make_part(mesh, mesh.vertices_m);
  body.T_world_body = T_world_body;
  body.group = group == kOwnGroup ? add_group() : group;
  s.bodies.push_back(std::move(body));
  s.triangles += mesh.triangle_count();
  s.layout_dirty = true;
  return static_cast<BodyId>(s.bodies.size()) - 1;
}

void Scene::set_body_pose(BodyId body, const Eigen::Isometry3d& T_world_body) {
  BodyRecord& b = body_record(*impl_, body);
  // A body at rest (a standing table, a robot waiting) costs no refit at the next commit.
  if (b.T_world_body.matrix() == T_world_body.matrix()) return;
  b.T_world_body = T_world_body;
  b.moved = true;
}

void Scene::set_body_visible(BodyId body, bool visible) {
  BodyRecord& b = body_record(*impl_, body);
  if (b.visible == visible) return;
  b.visible = visible;
  impl_->layout_dirty = true;
}

void Scene::set_body_mask(BodyId body, std::uint32_t mask) {
  BodyRecord& b = body_record(*impl_, body);
  if (b.mask == mask) return;
  b.mask = mask;
  impl_->layout_dirty = true;
}

const Eigen::Isometry3d& Scene::body_pose(BodyId body) const {
  return body_record(*impl_, body).T_world_body;
}

int Scene::body_count() const { return static_cast<int>(impl_->bodies.size()); }

std::size_t Scene::triangle_count() const { return impl_->triangles; }

void Scene::commit() {
  SceneImpl& s = *impl_;
  if (s.static_dirty) rebuild_static(s);
  if (s.layout_dirty)
    rebuild_layout(s);
  else
    for (std::size_t k = 0; k < s.slots.size(); ++k) update_slot(s, k);
  if (s.top_dirty) {
    rtcCommitScene(s.top);
    s.top_dirty = false;
  }
}

}  // namespace cocarry::sim
