#include "tests/core/people/scan_synth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace cocarry::people::synth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double hit_circle(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Eigen::Vector2d& c, double r) {
  const Eigen::Vector2d oc = o - c;
  const double b = d.dot(oc);
  const double cc = oc.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0) return kInf;
  const double s = std::sqrt(disc);
  const double t0 = -b - s;
  if (t0 > 1e-9) return t0;
  const double t1 = -b + s;
  return t1 > 1e-9 && cc > 0 ? t1 : kInf;  // origin inside: no return
}

double hit_ellipse(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Ellipse& e) {
  const Eigen::Rotation2Dd R_inv(-e.yaw_rad);
  Eigen::Vector2d lo = R_inv * (o - e.center_m);
  Eigen::Vector2d ld = R_inv * d;
  lo = Eigen::Vector2d(lo.x() / e.semi_x_m, lo.y() / e.semi_y_m);
  ld = Eigen::Vector2d(ld.x() / e.semi_x_m, ld.y() / e.semi_y_m);
  // Solve |lo + t ld| = 1 with a non-unit direction.
  const double a = ld.squaredNorm();
  const double b = lo.dot(ld);
  const double c = lo.squaredNorm() - 1.0;
  const double disc = b * b - a * c;
  if (disc < 0 || c < 0) return kInf;
  const double t = (-b - std::sqrt(disc)) / a;
  return t > 1e-9 ? t : kInf;
}

double hit_segment(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Eigen::Vector2d& a,
                   const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double denom = d.x() * e.y() - d.y() * e.x();
  if (std::abs(denom) < 1e-12) return kInf;
  const Eigen::Vector2d ao = a - o;
  const double t = (ao.x() * e.y() - ao.y() * e.x()) / denom;
  const double u = (ao.x() * d.y() - ao.y() * d.x()) / denom;
  return t > 1e-9 && u >= 0 && u <= 1 ? t : kInf;
}

}  // namespace

void Layer::add_square(const Eigen::Vector2d& center_m, double side_m, double yaw_rad, Tag tag) {
  const Eigen::Rotation2Dd R(yaw_rad);
  const double h = 0.5 * side_m;
  const Eigen::Vector2d corners[4] = {
      center_m + R * Eigen::Vector2d(h, h), center_m + R * Eigen::Vector2d(-h, h),
      center_m + R * Eigen::Vector2d(-h, -h), center_m + R * Eigen::Vector2d(h, -h)};
  for (int i = 0; i < 4; ++i) segments.push_back({corners[i], corners[(i + 1) % 4], tag});
}

int ScannerModel::beams() const {
  return static_cast<int>(std::floor((angle_max_rad - angle_min_rad) / angle_increment_rad + 1e-9)) + 1;
}

void render(const Layer& layer, const Eigen::Isometry2d& T_world_laser, const ScannerModel& model,
            double stamp_s, std::mt19937& rng, LaserScan& scan, std::vector<Tag>* tags) {
  const int n = model.beams();
  scan.stamp_s = stamp_s;
  scan.angle_min_rad = model.angle_min_rad;
  scan.angle_increment_rad = model.angle_increment_rad;
  scan.range_min_m = 0.05;
  scan.range_max_m = model.range_max_m;
  scan.ranges_m.assign(n, std::numeric_limits<float>::infinity());
  if (tags) tags->assign(n, Tag{});
  std::normal_distribution<double> noise(0.0, model.noise_sigma_m);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector2d o = T_world_laser.translation();
  const Eigen::Matrix2d R = T_world_laser.linear();
  for (int i = 0; i < n; ++i) {
    const double a = model.angle_min_rad + i * model.angle_increment_rad;
    const Eigen::Vector2d d = R * Eigen::Vector2d(std::cos(a), std::sin(a));
    double best = kInf;
    Tag tag;
    for (const Circle& c : layer.circles) {
      const double t = hit_circle(o, d, c.center_m, c.radius_m);
      if (t < best) best = t, tag = c.tag;
    }
    for (const Ellipse& e : layer.ellipses) {
      const double t = hit_ellipse(o, d, e);
      if (t < best) best = t, tag = e.tag;
    }
    for (const LineSegment& s : layer.segments) {
      const double t = hit_segment(o, d, s.a_m, s.b_m);
      if (t < best) best = t, tag = s.tag;
    }
    // Draw both random numbers for every beam so that one object more or less does not
    // shift the noise of all following beams.
    const double dn = noise(rng);
    const double du = unit(rng);
    if (best > model.range_max_m || du < model.dropout_probability) continue;
    scan.ranges_m[i] = static_cast<float>(std::max(0.0, best + dn));
    if (tags) (*tags)[i] = tag;
  }
}

double Path::length_m() const {
  double l = 0;
  for (std::size_t i = 1; i < waypoints_m.size(); ++i) l += (waypoints_m[i] - waypoints_m[i - 1]).norm();
  return l;
}

Eigen::Vector2d Path::point_at(double s, double* heading) const {
  if (waypoints_m.empty()) return Eigen::Vector2d::Zero();
  if (waypoints_m.size() == 1) {
    if (heading) *heading = 0;
    return waypoints_m.front();
  }
  s = std::max(0.0, s);
  for (std::size_t i = 1; i < waypoints_m.size(); ++i) {
    const Eigen::Vector2d e = waypoints_m[i] - waypoints_m[i - 1];
    const double l = e.norm();
    if (s <= l || i + 1 == waypoints_m.size()) {
      if (heading) *heading = std::atan2(e.y(), e.x());
      return waypoints_m[i - 1] + e * (l > 0 ? std::min(s, l) / l : 0.0);
    }
    s -= l;
  }
  return waypoints_m.back();
}

double Path::arc_length_at(double t) const { return std::clamp((t - start_s) * speed_m_s, 0.0, length_m()); }

Eigen::Vector2d WalkingPerson::position_at(double t, double* heading) const {
  double h = 0;
  const Eigen::Vector2d p = path.point_at(path.arc_length_at(t), &h);
  if (facing_backwards) h += std::numbers::pi;
  if (heading) *heading = h;
  return p;
}

void WalkingPerson::add_to(double t, Layer* base, Layer* chest) const {
  double heading = 0;
  const Eigen::Vector2d p = position_at(t, &heading);
  const double s = path.arc_length_at(t);
  const Eigen::Vector2d fwd(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d left(-fwd.y(), fwd.x());
  // Legs swing in antiphase; one full gait cycle covers two steps.
  const double phase = std::numbers::pi * s / step_length_m;
  const double swing = swing_fraction * step_length_m * std::sin(phase);
  if (base) {
    base->circles.push_back({p + hip_half_width_m * left + swing * fwd, leg_radius_m, {Label::leg, id}});
    base->circles.push_back({p - hip_half_width_m * left - swing * fwd, leg_radius_m, {Label::leg, id}});
  }
  if (chest) chest->ellipses.push_back({p, 0.12, 0.2, heading, {Label::trunk, id}});
}

}  // namespace cocarry::people::synth
