#pragma once
// The scene the ray-cast sensors see: static geometry (floor, walls, obstacles, the
// printed marker) built once, and moving bodies (table, person, robot links) that keep
// their mesh and only change their pose between frames. Bodies that move together
// (the parts of one person, the links of one robot) should share a group: a group is
// traced as one mesh whose bounding volume hierarchy is refit as its parts move, which
// is much cheaper to trace than separate bodies.
//
// Threading: rendering reads a committed scene from several threads; add_*, set_* and
// commit() must not run while a sensor renders. Embree stays behind the pimpl.

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>

#include "sim/sensors/mesh.hpp"

namespace cocarry::sim {

using BodyId = int;
using BodyGroupId = int;
inline constexpr BodyGroupId kOwnGroup = -1;  // add_body: a group of its own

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
  // A new, empty group for add_body.
  BodyGroupId add_group();
  // A rigid moving body; its mesh is given in the body frame. group: from add_group(),
  // or kOwnGroup.
  BodyId add_body(const Mesh& mesh, const Eigen::Isometry3d& T_world_body = Eigen::Isometry3d::Identity(),
                  BodyGroupId group = kOwnGroup);
  // Moves a body; takes effect at the next commit(). Cheap: the group's vertices are
  // rewritten and its BVH refit.
  void set_body_pose(BodyId body, const Eigen::Isometry3d& T_world_body);
  // A hidden body is skipped by all rays (e.g. a person who left the scene). Changing
  // visibility rebuilds the body geometry at the next commit (rare events only).
  void set_body_visible(BodyId body, bool visible);
  // Which sensors see the body (default kRayMaskAll); takes effect at commit(), which
  // then rebuilds the body geometry.
  void set_body_mask(BodyId body, std::uint32_t mask);
  const Eigen::Isometry3d& body_pose(BodyId body) const;
  int body_count() const;

  // Builds what changed: static geometry after add_static, the moved groups' vertices
  // and BVHs, the top level. Must be called before rendering after any change.
  void commit();

  std::size_t triangle_count() const;

  detail::SceneImpl& impl() const { return *impl_; }

 private:
  std::unique_ptr<detail::SceneImpl> impl_;
};

}  // namespace cocarry::sim
