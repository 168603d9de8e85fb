#include "core/people/segments.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cocarry::people {
namespace {

// Jump to a beam with no return (or beyond the scan's edge): a large but finite value
// so that features stay finite and comparable.
constexpr double kNoReturnJump_m = 10.0;

double jump(double neighbour_range_m, double end_range_m) {
  if (!std::isfinite(neighbour_range_m)) return kNoReturnJump_m;
  return std::min(neighbour_range_m - end_range_m, kNoReturnJump_m);
}

}  // namespace

SegmentFeatures compute_segment_features(const Eigen::Vector2d* points, int count, double range_before_m,
                                         double range_after_m, Eigen::Vector2d* circle_center_m) {
  SegmentFeatures f;
  f.num_points = count;
  if (count <= 0) return f;
  const double inv_n = 1.0 / count;

  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int i = 0; i < count; ++i) centroid += points[i];
  centroid *= inv_n;
  f.range_m = centroid.norm();

  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d d = points[i] - centroid;
    cov += d * d.transpose();
  }
  cov *= inv_n;
  f.std_dev_m = std::sqrt(std::max(0.0, cov.trace()));
  // Smallest eigenvalue of a symmetric 2x2 in closed form.
  const double half_tr = 0.5 * cov.trace();
  const double det = cov.determinant();
  const double lambda_min = half_tr - std::sqrt(std::max(0.0, half_tr * half_tr - det));
  f.linearity_m = std::sqrt(std::max(0.0, lambda_min));

  const Eigen::Vector2d& median = points[count / 2];
  double med_dev = 0;
  for (int i = 0; i < count; ++i) med_dev += (points[i] - median).norm();
  f.avg_median_dev_m = med_dev * inv_n;

  f.jump_prev_m = jump(range_before_m, points[0].norm());
  f.jump_next_m = jump(range_after_m, points[count - 1].norm());
  f.width_m = (points[count - 1] - points[0]).norm();
  if (f.range_m > 1e-9) {
    const Eigen::Vector2d across(-centroid.y() / f.range_m, centroid.x() / f.range_m);
    f.lateral_width_m = std::abs(across.dot(points[count - 1] - points[0]));
    f.depth_extent_m = std::abs((centroid / f.range_m).dot(points[count - 1] - points[0]));
  }
  if (count >= 3) {
    // Outer thirds vs middle third in range: averages many points (unlike a chord between
    // the two end points, which carries their full noise) and cancels a linear trend
    // (a flat surface seen obliquely).
    const int k = std::max(1, count / 3);
    double outer = 0, middle = 0;
    for (int i = 0; i < k; ++i) outer += points[i].norm() + points[count - 1 - i].norm();
    for (int i = k; i < count - k; ++i) middle += points[i].norm();
    f.convexity_m = outer / (2 * k) - middle / (count - 2 * k);
  }

  double length = 0, length_sq = 0;
  for (int i = 1; i < count; ++i) {
    const double d = (points[i] - points[i - 1]).norm();
    length += d;
    length_sq += d * d;
  }
  f.boundary_length_m = length;
  if (count > 1) {
    const double mean = length / (count - 1);
    f.boundary_regularity_m = std::sqrt(std::max(0.0, length_sq / (count - 1) - mean * mean));
  }

  if (count >= 3) {
    double curvature = 0, turning = 0;
    for (int i = 1; i + 1 < count; ++i) {
      const Eigen::Vector2d a = points[i] - points[i - 1];
      const Eigen::Vector2d b = points[i + 1] - points[i];
      const Eigen::Vector2d c = points[i + 1] - points[i - 1];
      const double cross = a.x() * b.y() - a.y() * b.x();
      const double denom = a.norm() * b.norm() * c.norm();
      // Menger curvature: 4 * triangle area / product of its sides = 2 |cross| / product.
      if (denom > 1e-12) curvature += 2.0 * std::abs(cross) / denom;
      turning += std::abs(std::atan2(cross, a.dot(b)));
    }
    f.mean_curvature_1_m = curvature / (count - 2);
    f.mean_angular_diff_rad = turning / (count - 2);

    // Algebraic (Kasa) circle fit on centred data: u^2 + v^2 + D u + E v + F = 0.
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector2d p = points[i] - centroid;
      const Eigen::Vector3d row(p.x(), p.y(), 1.0);
      ata += row * row.transpose();
      atb -= row * p.squaredNorm();
    }
    // Collinear points make the system singular: compare the conditioning with the
    // spread of the points rather than with an absolute epsilon.
    const double scale = std::max(cov.trace(), 1e-12);
    if (std::abs(ata.determinant()) > 1e-10 * std::pow(scale * count, 2) * count) {
      const Eigen::Vector3d sol = ata.ldlt().solve(atb);
      const Eigen::Vector2d center(-0.5 * sol.x(), -0.5 * sol.y());
      const double r2 = center.squaredNorm() - sol.z();
      if (r2 > 0 && std::isfinite(r2)) {
        f.radius_m = std::sqrt(r2);
        double res = 0;
        for (int i = 0; i < count; ++i) {
          const double e = (points[i] - centroid - center).norm() - f.radius_m;
          res += e * e;
        }
        f.circularity_m = std::sqrt(res * inv_n);
        if (circle_center_m) *circle_center_m = centroid + center;
        return f;
      }
    }
  }
  f.radius_m = std::numeric_limits<double>::infinity();
  f.circularity_m = f.linearity_m;
  if (circle_center_m) *circle_center_m = centroid;
  return f;
}

void segment_scan(const LaserScan& scan, const SegmentationParams& params, SegmentationWorkspace& ws) {
  if (!(params.jump_distance_m > 0) || params.min_points < 1 || !(params.max_range_m > params.min_range_m)) {
    throw std::invalid_argument("SegmentationParams: need jump_distance_m > 0 (got " +
                                std::to_string(params.jump_distance_m) + "), min_points >= 1 (got " +
                                std::to_string(params.min_points) + "), max_range_m > min_range_m (got " +
                                std::to_string(params.max_range_m) +
                                " <= " + std::to_string(params.min_range_m) + ")");
  }
  const int n = static_cast<int>(scan.ranges_m.size());
  ws.points_m.resize(n);
  ws.segments.clear();
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  auto valid_range = [&](int i) {
    const double r = scan.ranges_m[i];
    return std::isfinite(r) && r >= params.min_range_m && r <= params.max_range_m;
  };
  for (int i = 0; i < n; ++i) {
    if (valid_range(i)) {
      const double a = scan.angle_min_rad + i * scan.angle_increment_rad;
      const double r = scan.ranges_m[i];
      ws.points_m[i] = Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
    } else {
      ws.points_m[i] = Eigen::Vector2d(kNan, kNan);
    }
  }
  // Range of a neighbour beam for jump features; returns that were discarded as too
  // close count as real (nearer) returns, discarded far ones as no return.
  auto neighbour_range = [&](int i) {
    if (i < 0 || i >= n) return std::numeric_limits<double>::infinity();
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r > params.max_range_m) return std::numeric_limits<double>::infinity();
    return r;
  };
  const double step = std::abs(scan.angle_increment_rad);
  int i = 0;
  while (i < n) {
    if (!valid_range(i)) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < n && valid_range(j + 1)) {
      const double r = scan.ranges_m[j];
      const double threshold = std::max(params.jump_distance_m, params.jump_angle_factor * r * step);
      if ((ws.points_m[j + 1] - ws.points_m[j]).norm() > threshold) break;
      ++j;
    }
    const int count = j - i + 1;
    if (count >= params.min_points) {
      Segment& s = ws.segments.emplace_back();
      s.first = i;
      s.last = j;
      s.features = compute_segment_features(&ws.points_m[i], count, neighbour_range(i - 1),
                                            neighbour_range(j + 1), &s.circle_center_m);
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (int k = i; k <= j; ++k) c += ws.points_m[k];
      s.centroid_m = c / count;
    }
    i = j + 1;
  }
}

}  // namespace cocarry::people
