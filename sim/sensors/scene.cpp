#include "sim/sensors/scene.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "sim/sensors/scene_internal.hpp"

namespace cocarry::sim {

namespace {

using detail::InstanceRecord;
using detail::MeshRecord;
using detail::Prototype;
using detail::SceneImpl;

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

MeshRecord make_record(Mesh mesh, std::vector<Eigen::Vector3f> texture_vertices_m) {
  MeshRecord rec;
  rec.texture_vertices_m = std::move(texture_vertices_m);
  rec.normals.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n =
        (mesh.vertices_m[t[1]] - mesh.vertices_m[t[0]]).cross(mesh.vertices_m[t[2]] - mesh.vertices_m[t[0]]);
    const float len = n.norm();
    rec.normals.push_back(len > 0.0f ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ());
  }
  rec.mesh = std::move(mesh);
  return rec;
}

void attach_mesh(RTCDevice device, RTCScene scene, const MeshRecord& rec) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  const Mesh& m = rec.mesh;
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), m.vertices_m.size()));
  for (std::size_t i = 0; i < m.vertices_m.size(); ++i) {
    v[3 * i + 0] = m.vertices_m[i].x();
    v[3 * i + 1] = m.vertices_m[i].y();
    v[3 * i + 2] = m.vertices_m[i].z();
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), m.triangles.size()));
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + k] = static_cast<unsigned>(m.triangles[i][k]);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
}

void set_instance_transform(InstanceRecord& inst) {
  const Eigen::Matrix<float, 3, 4> M = inst.T_world_body.matrix().topRows<3>().cast<float>();
  float xfm[12];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) xfm[3 * c + r] = M(r, c);
  rtcSetGeometryTransform(inst.geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  inst.R_world_body = inst.T_world_body.linear().cast<float>();
  rtcCommitGeometry(inst.geometry);
  inst.pose_dirty = false;
}

void add_instance(SceneImpl& s, Prototype* proto, const Eigen::Isometry3d& T_world_body) {
  InstanceRecord inst;
  inst.geometry = rtcNewGeometry(s.device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(inst.geometry, proto->scene);
  inst.prototype = proto;
  inst.T_world_body = T_world_body;
  const unsigned id = rtcAttachGeometry(s.top, inst.geometry);
  if (id != s.instances.size())
    throw std::logic_error("Scene: Embree assigned instance id " + std::to_string(id) + ", expected " +
                           std::to_string(s.instances.size()));
  s.instances.push_back(inst);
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
  rtcSetSceneBuildQuality(s.top, RTC_BUILD_QUALITY_MEDIUM);
  auto proto = std::make_unique<Prototype>();
  proto->scene = rtcNewScene(s.device);
  rtcSetSceneBuildQuality(proto->scene, RTC_BUILD_QUALITY_HIGH);
  add_instance(s, proto.get(), Eigen::Isometry3d::Identity());
  s.prototypes.push_back(std::move(proto));
}

Scene::~Scene() {
  if (!impl_) return;
  for (auto& inst : impl_->instances) rtcReleaseGeometry(inst.geometry);
  if (impl_->top) rtcReleaseScene(impl_->top);
  for (auto& p : impl_->prototypes)
    if (p->scene) rtcReleaseScene(p->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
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
  Prototype& p = *impl_->prototypes[0];
  p.meshes.push_back(make_record(std::move(world), mesh.vertices_m));
  p.dirty = true;
  impl_->triangles += mesh.triangle_count();
}

BodyId Scene::add_body(const Mesh& mesh, const Eigen::Isometry3d& T_world_body) {
  check_mesh(mesh);
  SceneImpl& s = *impl_;
  auto proto = std::make_unique<Prototype>();
  proto->scene = rtcNewScene(s.device);
  rtcSetSceneBuildQuality(proto->scene, RTC_BUILD_QUALITY_HIGH);
  proto->meshes.push_back(make_record(mesh, mesh.vertices_m));
  attach_mesh(s.device, proto->scene, proto->meshes.back());
  rtcCommitScene(proto->scene);
  proto->dirty = false;
  add_instance(s, proto.get(), T_world_body);
  s.prototypes.push_back(std::move(proto));
  s.triangles += mesh.triangle_count();
  s.top_dirty = true;
  return static_cast<BodyId>(s.instances.size()) - 2;
}

static InstanceRecord& body_instance(SceneImpl& s, BodyId body) {
  if (body < 0 || body + 1 >= static_cast<int>(s.instances.size()))
    throw std::out_of_range("Scene: no body " + std::to_string(body));
  return s.instances[static_cast<std::size_t>(body) + 1];
}

void Scene::set_body_pose(BodyId body, const Eigen::Isometry3d& T_world_body) {
  InstanceRecord& inst = body_instance(*impl_, body);
  inst.T_world_body = T_world_body;
  inst.pose_dirty = true;
  impl_->top_dirty = true;
}

void Scene::set_body_visible(BodyId body, bool visible) {
  InstanceRecord& inst = body_instance(*impl_, body);
  if (inst.visible == visible) return;
  inst.visible = visible;
  if (visible)
    rtcEnableGeometry(inst.geometry);
  else
    rtcDisableGeometry(inst.geometry);
  impl_->top_dirty = true;
}

void Scene::set_body_mask(BodyId body, std::uint32_t mask) {
  InstanceRecord& inst = body_instance(*impl_, body);
  rtcSetGeometryMask(inst.geometry, mask);
  inst.pose_dirty = true;  // recommit the instance geometry
  impl_->top_dirty = true;
}

const Eigen::Isometry3d& Scene::body_pose(BodyId body) const {
  return body_instance(*impl_, body).T_world_body;
}

int Scene::body_count() const { return static_cast<int>(impl_->instances.size()) - 1; }

std::size_t Scene::triangle_count() const { return impl_->triangles; }

void Scene::commit() {
  SceneImpl& s = *impl_;
  Prototype& st = *s.prototypes[0];
  if (st.dirty) {
    // Rebuilding the static scene from scratch keeps geomIDs equal to mesh indices.
    rtcReleaseScene(st.scene);
    st.scene = rtcNewScene(s.device);
    rtcSetSceneBuildQuality(st.scene, RTC_BUILD_QUALITY_HIGH);
    for (const auto& rec : st.meshes) attach_mesh(s.device, st.scene, rec);
    rtcCommitScene(st.scene);
    rtcSetGeometryInstancedScene(s.instances[0].geometry, st.scene);
    s.instances[0].pose_dirty = true;
    st.dirty = false;
    s.top_dirty = true;
  }
  for (auto& inst : s.instances)
    if (inst.pose_dirty) set_instance_transform(inst);
  if (s.top_dirty) {
    rtcCommitScene(s.top);
    s.top_dirty = false;
  }
}

}  // namespace cocarry::sim
