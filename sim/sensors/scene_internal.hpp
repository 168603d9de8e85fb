#pragma once
// Internal to sim/sensors: the Embree side of Scene and the surface lookup the
// renderers share. Includes Embree; not for use outside sim/sensors/*.cpp.
//
// The Embree scene is flat (no instances): rays through instances cost about 1.6x
// those through the same triangles in world coordinates, whatever the number of
// instances. All static meshes share one geometry, built once; the bodies of one group
// with one ray mask share one geometry whose world vertices are rewritten when a body
// moves and whose BVH is refit (rebuilt when the bodies drifted apart since the last
// build). The scene is RTC_SCENE_FLAG_DYNAMIC, so a commit rebuilds only the top level
// over the geometries.

#include <embree3/rtcore.h>

#include <cmath>
#include <vector>

#include "sim/sensors/scene.hpp"

namespace cocarry::sim::detail {

// A mesh as placed in one Embree geometry: its triangles are [first_tri, first_tri + n).
struct PartRecord {
  Mesh mesh;                                        // in the part's frame (static: world)
  std::vector<Eigen::Vector3f> normals;             // unit, per triangle, in the mesh frame
  std::vector<Eigen::Vector3f> texture_vertices_m;  // vertices in the frame the texture is defined in
  std::vector<Rgb8> square_colors;                  // of the texture, row j = i / squares_x (if textured)
  Eigen::Matrix3f R_world_part = Eigen::Matrix3f::Identity();
  bool in_world_frame = false;  // static: baked into world coordinates, R_world_part = I
  unsigned first_tri = 0;
  float radius_m = 0;  // of the vertices about the part's origin (for the drift test)
};

struct BodyRecord {
  PartRecord part;
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  int group = 0;
  std::uint32_t mask = kRayMaskAll;
  bool visible = true;
  bool moved = true;
  int slot = -1;  // index in SceneImpl::slots; -1 while hidden
};

// One Embree geometry: the visible bodies of one group with one mask.
struct GeometrySlot {
  RTCGeometry geometry = nullptr;
  unsigned geom_id = RTC_INVALID_GEOMETRY_ID;
  std::vector<int> bodies;
  // World poses of the bodies at the last BVH build, and the radius of the group about
  // its first body then: for the drift test that decides between refit and rebuild.
  std::vector<Eigen::Isometry3d> T_world_body_at_build;
  double radius_m = 0;
};

struct SceneImpl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<PartRecord> statics;  // baked into world coordinates
  RTCGeometry static_geometry = nullptr;
  std::vector<BodyRecord> bodies;
  std::vector<GeometrySlot> slots;
  // Per Embree geomID: per triangle, the part it belongs to (empty for free ids).
  std::vector<std::vector<const PartRecord*>> triangle_parts;
  int groups = 0;
  bool static_dirty = false;
  bool layout_dirty = true;  // bodies added, hidden, shown or re-masked
  bool top_dirty = true;
  std::size_t triangles = 0;
  // Scratch of commit(): a moved slot's meshes and poses (capacity kept, no allocation
  // per commit).
  std::vector<const Mesh*> moved_meshes;
  std::vector<const Eigen::Isometry3d*> moved_poses;
};

// Colour (shaded) and world normal of a hit, from Embree's ids and barycentrics.
struct SurfaceSample {
  Rgb8 albedo;
  Eigen::Vector3f normal_world;
};

// Unit normal of a part's triangle tri in world coordinates. Static parts skip the
// product with their identity rotation: the same floats, and most pixels see them.
inline Eigen::Vector3f world_normal(const PartRecord& part, unsigned tri) {
  return part.in_world_frame ? part.normals[tri] : Eigen::Vector3f(part.R_world_part * part.normals[tri]);
}

inline SurfaceSample surface_at(const SceneImpl& s, unsigned geom_id, unsigned prim_id, float u, float v) {
  const PartRecord& part = *s.triangle_parts[geom_id][prim_id];
  const unsigned tri = prim_id - part.first_tri;
  SurfaceSample out;
  out.normal_world = world_normal(part, tri);
  out.albedo = part.mesh.colors[tri];
  if (part.mesh.textured[tri]) {
    const Eigen::Vector3i& t = part.mesh.triangles[tri];
    const auto& tv = part.texture_vertices_m;
    const Eigen::Vector3f p = (1.0f - u - v) * tv[t[0]] + u * tv[t[1]] + v * tv[t[2]];
    const CheckerTexture& tx = part.mesh.texture;
    // Square indices; truncation is the floor where it matters (inside, >= 0).
    const float fi = (p.x() - tx.origin_m.x()) / tx.square_m, fj = (p.y() - tx.origin_m.y()) / tx.square_m;
    if (fi >= 0.0f && fj >= 0.0f) {
      const int i = static_cast<int>(fi), j = static_cast<int>(fj);
      if (i < tx.squares_x && j < tx.squares_y)
        out.albedo = part.square_colors[static_cast<std::size_t>(j * tx.squares_x + i)];
    }
  }
  return out;
}

}  // namespace cocarry::sim::detail
