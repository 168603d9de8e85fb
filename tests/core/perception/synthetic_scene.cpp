#include "tests/core/perception/synthetic_scene.hpp"

#include <cmath>
#include <limits>

#include "core/perception/model_learning.hpp"

namespace cocarry::test {

std::vector<Box> make_table(const Eigen::Isometry3d& T_world_table, const TableGeometry& g) {
  std::vector<Box> boxes;
  Box top;
  top.T_world_box = T_world_table * Eigen::Translation3d(0, 0, g.height_m - 0.5 * g.top_thickness_m);
  top.half_extent_m = Eigen::Vector3d(0.5 * g.length_m, 0.5 * g.width_m, 0.5 * g.top_thickness_m);
  top.texture = Texture::table_top;
  boxes.push_back(top);
  const double leg_h = g.height_m - g.top_thickness_m;
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      Box leg;
      const double x = sx * (0.5 * g.length_m - g.leg_inset_m - 0.5 * g.leg_size_m);
      const double y = sy * (0.5 * g.width_m - g.leg_inset_m - 0.5 * g.leg_size_m);
      leg.T_world_box = T_world_table * Eigen::Translation3d(x, y, 0.5 * leg_h);
      leg.half_extent_m = Eigen::Vector3d(0.5 * g.leg_size_m, 0.5 * g.leg_size_m, 0.5 * leg_h);
      leg.texture = Texture::leg;
      boxes.push_back(leg);
    }
  }
  return boxes;
}

Box make_checkerboard(const Eigen::Isometry3d& T_world_board_centre, int nx, int ny, double square_m) {
  Box b;
  b.texture = Texture::checkerboard;
  b.T_world_box = T_world_board_centre * Eigen::Translation3d(0, 0, 0.001);
  b.half_extent_m =
      Eigen::Vector3d(0.5 * (nx + 1) * square_m + 0.03, 0.5 * (ny + 1) * square_m + 0.03, 0.001);
  b.board_nx = nx;
  b.board_ny = ny;
  b.board_square_m = square_m;
  return b;
}

CameraIntrinsics kinect_intrinsics(int width, int height) {
  const double s = width / 640.0;
  return {width, height, 525.0 * s, 525.0 * s, 0.5 * width - 0.5, 0.5 * height - 0.5};
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

namespace {

// Deterministic pseudo-random spots on the table top (positions in the top's frame).
int spot_at(double x, double y) {
  struct Spot {
    double x, y, r;
  };
  static const std::vector<Spot> spots = [] {
    std::vector<Spot> v;
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> ux(-0.38, 0.38), uy(-0.2, 0.2), ur(0.02, 0.045);
    for (int i = 0; i < 14; ++i) v.push_back({ux(rng), uy(rng), ur(rng)});
    return v;
  }();
  for (std::size_t i = 0; i < spots.size(); ++i) {
    const double dx = x - spots[i].x, dy = y - spots[i].y;
    // Squares and discs alternate.
    const bool inside = (i % 2) ? std::max(std::abs(dx), std::abs(dy)) < spots[i].r
                                : dx * dx + dy * dy < spots[i].r * spots[i].r;
    if (inside) return static_cast<int>(i);
  }
  return -1;
}

void shade(const Box& box, const Eigen::Vector3d& p_box, std::uint8_t* rgb) {
  switch (box.texture) {
    case Texture::table_top: {
      // Wood-like stripes along the length plus a darker border band: colour structure
      // at 5-20 cm scale.
      const double x = p_box.x(), y = p_box.y();
      const bool band =
          std::abs(y) > box.half_extent_m.y() - 0.06 || std::abs(x) > box.half_extent_m.x() - 0.06;
      const double stripe = 0.5 + 0.5 * std::sin(2 * M_PI * y / 0.15);
      if (p_box.z() < box.half_extent_m.z() - 1e-6) {  // edges
        rgb[0] = 120, rgb[1] = 70, rgb[2] = 40;
      } else if (band) {
        rgb[0] = 90, rgb[1] = 50, rgb[2] = 30;
      } else if (const int spot = spot_at(x, y); spot >= 0) {
        // Distinct spots ("stickers"): corner-like texture for SIFT keypoints.
        static constexpr std::uint8_t kSpot[4][3] = {
            {30, 90, 160}, {200, 200, 60}, {150, 30, 40}, {40, 130, 60}};
        rgb[0] = kSpot[spot % 4][0], rgb[1] = kSpot[spot % 4][1], rgb[2] = kSpot[spot % 4][2];
      } else {
        rgb[0] = static_cast<std::uint8_t>(170 + 40 * stripe);
        rgb[1] = static_cast<std::uint8_t>(110 + 30 * stripe);
        rgb[2] = static_cast<std::uint8_t>(60 + 20 * stripe);
      }
      return;
    }
    case Texture::leg:
      rgb[0] = 60, rgb[1] = 40, rgb[2] = 30;
      return;
    case Texture::checkerboard: {
      const double sq = box.board_square_m;
      const int nxs = box.board_nx + 1, nys = box.board_ny + 1;  // squares
      const double gx = (p_box.x() + 0.5 * nxs * sq) / sq, gy = (p_box.y() + 0.5 * nys * sq) / sq;
      bool white = true;
      if (gx >= 0 && gx < nxs && gy >= 0 && gy < nys)
        white = ((static_cast<int>(std::floor(gx)) + static_cast<int>(std::floor(gy))) % 2) != 0;
      rgb[0] = rgb[1] = rgb[2] = white ? 235 : 20;
      return;
    }
    case Texture::floor:
    case Texture::occluder:
      rgb[0] = box.rgb[0], rgb[1] = box.rgb[1], rgb[2] = box.rgb[2];
      return;
  }
}

// Slab test in the box frame; returns the entry distance or +inf.
double intersect_box(const Box& b, const Eigen::Isometry3d& T_box_world, const Eigen::Vector3d& o_w,
                     const Eigen::Vector3d& d_w) {
  const Eigen::Vector3d o = T_box_world * o_w;
  const Eigen::Vector3d d = T_box_world.linear() * d_w;
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > b.half_extent_m[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double ta = (-b.half_extent_m[a] - o[a]) / d[a], tb = (b.half_extent_m[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0 > 0 ? t0 : std::numeric_limits<double>::infinity();
}

}  // namespace

void render(const std::vector<Box>& boxes, const Eigen::Isometry3d& T_world_camera, const CameraIntrinsics& K,
            const SceneRenderParams& params, std::mt19937& rng, RgbdFrame& frame) {
  frame.intrinsics = K;
  frame.rgb.assign(3 * K.width * K.height, 0);
  frame.depth_m.assign(K.width * K.height, 0.0f);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d o = T_world_camera.translation();
  std::vector<Eigen::Isometry3d> T_box_world;
  for (const Box& b : boxes) T_box_world.push_back(b.T_world_box.inverse());
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d ray_c((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);  // z = 1
      const Eigen::Vector3d d = R * ray_c;
      double best = std::numeric_limits<double>::infinity();
      int best_box = -1;
      for (std::size_t b = 0; b < boxes.size(); ++b) {
        const double t = intersect_box(boxes[b], T_box_world[b], o, d);
        if (t < best) best = t, best_box = static_cast<int>(b);
      }
      std::uint8_t* rgb = &frame.rgb[3 * (v * K.width + u)];
      if (params.floor && d.z() < -1e-9) {
        const double t = -o.z() / d.z();
        if (t < best) {
          best = t;
          best_box = -2;
          const Eigen::Vector3d p = o + t * d;
          const bool check =
              (static_cast<int>(std::floor(p.x() / 0.5)) + static_cast<int>(std::floor(p.y() / 0.5))) % 2;
          rgb[0] = check ? 150 : 110, rgb[1] = check ? 160 : 120, rgb[2] = check ? 170 : 135;
        }
      }
      if (best_box == -1 || best > params.max_range_m) continue;  // t is the depth (ray z = 1)
      if (best_box >= 0) {
        const Box& b = boxes[best_box];
        shade(b, T_box_world[best_box] * (o + best * d), rgb);
      }
      double z = best;
      if (params.depth_noise_coeff > 0) z += params.depth_noise_coeff * z * z * noise(rng);
      frame.depth_m[v * K.width + u] = static_cast<float>(z);
    }
  }
}

}  // namespace cocarry::test

namespace cocarry::test {

SurfelMapParams model_map_params() {
  SurfelMapParams p;
  p.lambda = 0.005;
  return p;
}

SurfelMap build_table_model(const SurfelMapParams& params, int n_views, int width, int height,
                            const TableGeometry& geometry, std::vector<Eigen::Vector3f>* points_out) {
  SurfelMap model(params);
  const auto boxes = make_table(Eigen::Isometry3d::Identity(), geometry);
  std::mt19937 rng(99);
  SceneRenderParams rp;
  rp.floor = false;
  rp.depth_noise_coeff = 1.425e-3;
  RgbdFrame frame;
  for (int i = 0; i < n_views; ++i) {
    const double a = 2 * M_PI * i / n_views + 0.3;
    const double dist = 1.6 + 0.2 * (i % 2);
    const Eigen::Vector3d eye(dist * std::cos(a), dist * std::sin(a), 1.3 + 0.3 * (i % 3));
    const Eigen::Isometry3d T_table_camera = look_at(eye, Eigen::Vector3d(0, 0, 0.45));
    render(boxes, T_table_camera, kinect_intrinsics(width, height), rp, rng, frame);
    model.add_frame(frame, T_table_camera);
    if (points_out) {
      const CameraIntrinsics& K = frame.intrinsics;
      for (int i = 0; i < K.width * K.height; i += 4) {
        const float z = frame.depth_m[i];
        if (z <= 0) continue;
        const int u = i % K.width, v = i / K.width;
        const Eigen::Vector3d p((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
        points_out->push_back((T_table_camera * p).cast<float>());
      }
    }
  }
  model.finalize();
  return model;
}

}  // namespace cocarry::test

namespace cocarry::test {

ObjectModel learn_table_all_around() {
  ModelLearningParams p;
  p.hull_board_m = {{-0.6, -0.4}, {0.6, -0.4}, {0.6, 0.4}, {-0.6, 0.4}};
  ModelLearner learner(p);
  std::mt19937 rng(8);
  SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  const auto boxes = make_table(Eigen::Isometry3d::Identity());
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12;
    const Eigen::Vector3d eye(1.7 * std::cos(a), 1.7 * std::sin(a), 1.3 + 0.2 * (i % 2));
    const Eigen::Isometry3d T_world_camera = look_at(eye, Eigen::Vector3d(0, 0, 0.45));
    RgbdFrame frame;
    render(boxes, T_world_camera, kinect_intrinsics(640, 480), rp, rng, frame);
    learner.add_view(frame, T_world_camera.inverse());  // board frame = world = table frame
  }
  return learner.finish();
}

}  // namespace cocarry::test
