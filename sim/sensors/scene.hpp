#pragma once
// The scene the ray-cast sensors see: static geometry (floor, walls, obstacles, the
// printed marker) built once, and moving bodies (table, person, robot arms) that are
// instances of their own meshes and only change their pose between frames.
//
// Threading: rendering reads a committed scene from several threads; add_*, set_* and
// commit() must not run while a sensor renders. Embree stays behind the pimpl.

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>

#include "sim/sensors/mesh.hpp"

namespace cocarry::sim {

using BodyId = int;

// Ray masks: a ray sees a body when (ray mask & body mask) != 0. Sensors use one bit
// each so that, e.g., the base laser does not see the inside of the base it sits in.
inline constexpr std::uint32_t kRayMaskCamera = 1u << 0;
inline constexpr std::uint32_t kRayMaskBaseLaser = 1u << 1;
inline constexpr std::uint32_t kRayMaskChestLaser = 1u << 2;
inline constexpr std::uint32_t kRayMaskAll = 0xffffffffu;

namespace detail {
struct SceneImpl;
}

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Geometry that never moves, baked into world coordinates.
  void add_static(const Mesh& mesh, const Eigen::Isometry3d& T_world_mesh = Eigen::Isometry3d::Identity());
  // A rigid moving body; its mesh is given in the body frame.
  BodyId add_body(const Mesh& mesh, const Eigen::Isometry3d& T_world_body = Eigen::Isometry3d::Identity());
  // Moves a body; takes effect at the next commit(). Cheap: only the instance
  // transform changes, the body's BVH is kept.
  void set_body_pose(BodyId body, const Eigen::Isometry3d& T_world_body);
  // A hidden body is skipped by all rays (e.g. a person who left the scene).
  void set_body_visible(BodyId body, bool visible);
  // Which sensors see the body (default kRayMaskAll); takes effect at commit().
  void set_body_mask(BodyId body, std::uint32_t mask);
  const Eigen::Isometry3d& body_pose(BodyId body) const;
  int body_count() const;

  // Builds what changed: static geometry after add_static, otherwise only the top
  // level over the instances. Must be called before rendering after any change.
  void commit();

  std::size_t triangle_count() const;

  detail::SceneImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<detail::SceneImpl> impl_;
};

}  // namespace cocarry::sim
