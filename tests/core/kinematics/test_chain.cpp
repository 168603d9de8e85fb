#include <gtest/gtest.h>

#include "core/kinematics/chain.hpp"

namespace cocarry {
namespace {

// A 4-joint spatial chain with offsets in every direction and one prismatic joint, so
// that a wrong axis, order or sign shows up in the comparison.
Chain test_chain() {
  Chain chain;
  auto add = [&](JointType type, Eigen::Vector3d offset, Eigen::Vector3d axis) {
    ChainJoint j;
    j.type = type;
    j.T_parent_joint =
        Eigen::Translation3d(offset) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized());
    j.axis = axis.normalized();
    chain.joints.push_back(j);
  };
  add(JointType::revolute, {0.1, 0.0, 0.3}, {0, 0, 1});
  add(JointType::prismatic, {0.0, 0.2, 0.0}, {0, 1, 1});
  add(JointType::revolute, {0.3, 0.0, 0.1}, {1, 0, 0});
  add(JointType::revolute, {0.0, -0.1, 0.25}, {0, 1, 0});
  chain.T_last_tip = Eigen::Translation3d(0.05, 0.02, 0.12) * Eigen::Isometry3d::Identity();
  return chain;
}

TEST(Chain, JacobianMatchesFiniteDifferences) {
  const Chain chain = test_chain();
  Eigen::VectorXd q(4);
  q << 0.4, 0.07, -0.9, 1.2;
  Jacobian6 J(6, chain.dof());
  const Eigen::Isometry3d T = jacobian(chain, q, J);
  EXPECT_TRUE(T.isApprox(forward_kinematics(chain, q), 1e-12));

  const double h = 1e-6;
  for (int i = 0; i < chain.dof(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Eigen::Isometry3d Tp = forward_kinematics(chain, qp), Tm = forward_kinematics(chain, qm);
    const Eigen::Vector3d v = (Tp.translation() - Tm.translation()) / (2 * h);
    const Eigen::AngleAxisd dR(Tp.linear() * Tm.linear().transpose());
    const Eigen::Vector3d w = dR.axis() * dR.angle() / (2 * h);
    EXPECT_NEAR((J.col(i).head<3>() - v).norm(), 0.0, 1e-6) << "joint " << i;
    EXPECT_NEAR((J.col(i).tail<3>() - w).norm(), 0.0, 1e-6) << "joint " << i;
  }
}

TEST(Chain, ZeroConfigurationComposesOffsets) {
  Chain chain;
  ChainJoint j;
  j.T_parent_joint = Eigen::Translation3d(0, 0, 1) * Eigen::Isometry3d::Identity();
  chain.joints = {j, j};
  chain.T_last_tip = Eigen::Translation3d(1, 0, 0) * Eigen::Isometry3d::Identity();
  Eigen::VectorXd q(2);
  q << 0.0, M_PI / 2;
  const Eigen::Vector3d p = forward_kinematics(chain, q).translation();
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 1.0, 1e-12);
  EXPECT_NEAR(p.z(), 2.0, 1e-12);
}

}  // namespace
}  // namespace cocarry
