#pragma once
// Internal to sim/sensors: the Embree side of Scene and the surface lookup the
// renderers share. Includes Embree; not for use outside sim/sensors/*.cpp.

#include <embree3/rtcore.h>

#include <cmath>
#include <vector>

#include "sim/sensors/scene.hpp"

namespace cocarry::sim::detail {

struct MeshRecord {
  Mesh mesh;
  std::vector<Eigen::Vector3f> normals;             // unit, per triangle, in the mesh frame
  std::vector<Eigen::Vector3f> texture_vertices_m;  // vertices in the frame the texture is defined in
};

// One Embree scene that instances point to; the static world is one of them.
struct Prototype {
  RTCScene scene = nullptr;
  std::vector<MeshRecord> meshes;  // indexed by Embree geomID inside `scene`
  bool dirty = true;
};

struct InstanceRecord {
  RTCGeometry geometry = nullptr;
  Prototype* prototype = nullptr;
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  Eigen::Matrix3f R_world_body = Eigen::Matrix3f::Identity();
  bool visible = true;
  bool pose_dirty = true;
};

struct SceneImpl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<std::unique_ptr<Prototype>> prototypes;  // [0] = static world
  std::vector<InstanceRecord> instances;  // indexed by geomID in `top`: [0] static, [1 + b] body b
  bool top_dirty = true;
  std::size_t triangles = 0;
};

// Colour (shaded) and world normal of a hit, from Embree's ids and barycentrics.
struct SurfaceSample {
  Rgb8 albedo;
  Eigen::Vector3f normal_world;
};

inline SurfaceSample surface_at(const SceneImpl& s, unsigned inst_id, unsigned geom_id, unsigned prim_id,
                                float u, float v) {
  const InstanceRecord& inst = s.instances[inst_id];
  const MeshRecord& rec = inst.prototype->meshes[geom_id];
  SurfaceSample out;
  out.normal_world = inst.R_world_body * rec.normals[prim_id];
  out.albedo = rec.mesh.colors[prim_id];
  if (rec.mesh.textured[prim_id]) {
    const Eigen::Vector3i& t = rec.mesh.triangles[prim_id];
    const auto& tv = rec.texture_vertices_m;
    const Eigen::Vector3f p = (1.0f - u - v) * tv[t[0]] + u * tv[t[1]] + v * tv[t[2]];
    const CheckerTexture& tx = rec.mesh.texture;
    const int i = static_cast<int>(std::floor((p.x() - tx.origin_m.x()) / tx.square_m));
    const int j = static_cast<int>(std::floor((p.y() - tx.origin_m.y()) / tx.square_m));
    if (i >= 0 && j >= 0 && i < tx.squares_x && j < tx.squares_y) out.albedo = texture_square_color(tx, i, j);
  }
  return out;
}

}  // namespace cocarry::sim::detail
