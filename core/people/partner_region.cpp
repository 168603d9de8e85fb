#include "core/people/partner_region.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry::people {

std::optional<PartnerCandidate> find_partner_at_far_side(const std::vector<PersonTrack>& tracks,
                                                         const Eigen::Isometry2d& T_odom_table,
                                                         const PartnerRegionParams& p) {
  if (!(p.table_length_m > 0) || !(p.table_width_m > 0) || !(p.depth_m > 0) || p.lateral_margin_m < 0)
    throw std::invalid_argument(
        "PartnerRegionParams: need table_length_m > 0, table_width_m > 0, depth_m > 0, "
        "lateral_margin_m >= 0; got " +
        std::to_string(p.table_length_m) + ", " + std::to_string(p.table_width_m) + ", " +
        std::to_string(p.depth_m) + ", " + std::to_string(p.lateral_margin_m));
  const Eigen::Isometry2d T_table_odom = T_odom_table.inverse();
  const double x_min = 0.5 * p.table_length_m + p.min_gap_m;
  const double x_max = x_min + p.depth_m;
  const double y_max = 0.5 * p.table_width_m + p.lateral_margin_m;
  std::optional<PartnerCandidate> best;
  for (const PersonTrack& t : tracks) {
    if (!t.confirmed || t.confidence < p.min_confidence || t.velocity_m_s.norm() > p.max_speed_m_s) continue;
    const Eigen::Vector2d q = T_table_odom * t.position_m;
    if (q.x() < x_min || q.x() > x_max || std::abs(q.y()) > y_max) continue;
    const double gap = q.x() - 0.5 * p.table_length_m;
    if (!best || gap < best->distance_to_table_edge_m) best = PartnerCandidate{t.id, q, gap};
  }
  return best;
}

}  // namespace cocarry::people
