// Kinematic invariants over the whole motion on hand-built trees of every
// kind, and the closed-form facts of PMs and VMs.
#include <gtest/gtest.h>

#include <cmath>

#include "popup/degrees_of_freedom.h"
#include "popup/invariants.h"
#include "popup/motion.h"
#include "support.h"

namespace popup {
namespace {

using testing::example;
using testing::patch_of;

class EveryExample : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryExample, KeepsItsInvariantsOverTheMotion) {
  const Design d = example(GetParam());
  MotionOptions sampling;
  sampling.max_step_mm = 0.5;
  const Motion motion = sample_motion(d.mechanism, sampling);
  ASSERT_GE(motion.t.size(), 64u);
  const InvariantReport r = check_invariants(d.mechanism, motion);
  EXPECT_TRUE(r.ok()) << (r.failures.empty() ? "" : r.failures.front());
  EXPECT_LT(r.max_rigidity_error, 1e-9);
  EXPECT_LT(r.max_hinge_gap_mm, 1e-6);
  EXPECT_LT(r.max_flatness_mm, 1e-6);
  EXPECT_LT(r.max_hinge_turn_error, 1e-6);
  // Every hinge of a PM or VM (the pull-tab's too) turns by exactly pi.
  for (const Hinge& h : d.mechanism.hinges) {
    if (h.index == 0) continue;
    EXPECT_NEAR(std::abs(hinge_turn(motion.poses.back(), h)), kPi, 1e-6) << "hinge " << h.id;
  }
}

TEST_P(EveryExample, HasOneDegreeOfFreedom) {
  const Design d = example(GetParam());
  const DegreesOfFreedom dof = degrees_of_freedom(d.mechanism);
  EXPECT_EQ(dof.value(), 1) << dof.moving_bodies << " bodies, " << dof.joints << " joints";
}

TEST_P(EveryExample, RockersEndFaceDownAndCouplersFaceUp) {
  const Design d = example(GetParam());
  const std::vector<Pose> end = body_poses(d.mechanism, 1.0);
  const FourBar& root = d.mechanism.four_bars[d.mechanism.root_bar];
  EXPECT_NEAR((end[root.bodies[1]].linear() * Vec3::UnitZ()).z(), -1.0, 1e-9);
  EXPECT_NEAR((end[root.bodies[3]].linear() * Vec3::UnitZ()).z(), -1.0, 1e-9);
  EXPECT_NEAR((end[root.bodies[2]].linear() * Vec3::UnitZ()).z(), 1.0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Examples, EveryExample, ::testing::ValuesIn(testing::example_names()));

TEST(ParallelMechanism, CouplerTranslatesByTwiceTheRockerLength) {
  const Design d = example("pm_root");
  const double b = d.tree.nodes[0].parameters[2];  // d2: the distance h1 -> h2
  const Pose coupler = patch_poses(d.mechanism, 1.0)[patch_of(d.mechanism, 0, 3).id];
  EXPECT_TRUE(coupler.linear().isIdentity(1e-12));
  // h1 is the line y = -40 with T1 on its +y side: the coupler moves by 2b to -y.
  EXPECT_NEAR(coupler.translation().x(), 0.0, 1e-9);
  EXPECT_NEAR(coupler.translation().y(), -2.0 * b, 1e-9);
  EXPECT_NEAR(coupler.translation().z(), 0.0, 1e-9);
}

TEST(ParallelMechanism, RockersTurnTogetherAndCouplerStaysLevel) {
  const Design d = example("pm_root");
  const Mechanism& m = d.mechanism;
  for (double t : {0.1, 0.37, 0.5, 0.81}) {
    const std::vector<Pose> p = patch_poses(m, t);
    const Pose& t2 = p[patch_of(m, 0, 2).id];
    const Pose& t4 = p[patch_of(m, 0, 4).id];
    EXPECT_TRUE(t2.linear().isApprox(t4.linear(), 1e-12));
    EXPECT_TRUE(p[patch_of(m, 0, 3).id].linear().isIdentity(1e-12));
    // T2 has turned by the drive angle about h1.
    EXPECT_NEAR(std::acos(std::clamp((t2.linear() * Vec3::UnitZ()).z(), -1.0, 1.0)), drive_angle(t), 1e-9);
  }
}

TEST(VFold, FollowerAngleMatchesTheSphericalLoopClosure) {
  // angle(h1,h2) = 25 degrees, angle(h1,h4) = 50 degrees: phi(90) is about 78.2.
  const double alpha = deg2rad(50), beta = deg2rad(25);
  const int branch = vm_branch(alpha, beta);
  EXPECT_NEAR(rad2deg(vm_follower_angle(alpha, beta, kPi / 2, branch)), 78.2, 0.05);
  double previous = 0.0;
  for (int i = 1; i <= 180; ++i) {
    const double phi = vm_follower_angle(alpha, beta, deg2rad(i), branch);
    EXPECT_GT(phi, previous) << "at " << i << " degrees";
    previous = phi;
  }
  EXPECT_NEAR(previous, kPi, 1e-12);
  EXPECT_NEAR(vm_follower_angle(alpha, beta, 1e-6, branch), 0.0, 1e-5);
}

TEST(VFold, RootFollowerIsAtTheClosedFormAngle) {
  // vm_root has angle(h1,h2) = 25 and angle(h1,h4) = 50 degrees.
  const Design d = example("vm_root");
  const Mechanism& m = d.mechanism;
  const FourBar& bar = m.four_bars[0];
  const std::vector<Pose> p = body_poses(m, 0.5);  // the driver at 90 degrees
  const double follower = std::abs(signed_angle_about(p[bar.bodies[3]], lift(bar.hinge_lines[3].direction)));
  EXPECT_NEAR(rad2deg(follower), 78.2, 0.05);
}

TEST(VFold, AFanTurningClockwiseStillRisesFromThePage) {
  // vm_root mirrored: its fan turns clockwise from h1.
  LinkageTree tree = example("vm_root").tree;
  std::vector<double>& p = tree.nodes[0].parameters;
  p[2] = 180.0 - p[2];
  p[3] = -p[3];
  p[4] = -p[4];
  const Mechanism m = build_mechanism(tree);
  for (double t : {0.01, 0.25, 0.5, 0.75, 0.99}) {
    const std::vector<Pose> poses = patch_poses(m, t);
    double lowest = 0.0;
    for (const Patch& patch : m.patches)
      for (const Vec2& v : patch.polygon) lowest = std::min(lowest, (poses[patch.id] * lift(v)).z());
    EXPECT_GT(lowest, -1e-9) << "t = " << t;
  }
  EXPECT_NEAR(rad2deg(std::abs(signed_angle_about(body_poses(m, 0.5)[m.four_bars[0].bodies[3]],
                                                  lift(m.four_bars[0].hinge_lines[3].direction)))),
              78.2, 0.05);
}

TEST(VFold, CouplerTurnsAboutTheApexByTwiceAngleH1H2) {
  const Design d = example("vm_root");
  const Mechanism& m = d.mechanism;
  const Vec3 apex(d.tree.nodes[0].parameters[0], d.tree.nodes[0].parameters[1], 0.0);
  const double beta = deg2rad(d.tree.nodes[0].parameters[3]);
  const Pose coupler = patch_poses(m, 1.0)[patch_of(m, 0, 3).id];
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(-2.0 * beta, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(coupler.linear().isApprox(expected, 1e-9));
  EXPECT_LT((coupler * apex - apex).norm(), 1e-9);
  // The apex stays put on every patch of the V-fold all the way.
  for (double t : {0.2, 0.5, 0.9}) {
    const std::vector<Pose> poses = body_poses(m, t);
    for (int body : m.four_bars[0].bodies) EXPECT_LT((poses[body] * apex - apex).norm(), 1e-9);
  }
}

TEST(HingeLinkage, ChildInputIsTheParentsDihedralChange) {
  for (const char* name : {"pm_on_pm_inner", "vm_on_pm_opposite", "pm_on_vm_supplemental"}) {
    const Design d = example(name);
    const Mechanism& m = d.mechanism;
    const LinkageNode& child = d.tree.nodes[1];
    const Hinge* parent_hinge = nullptr;
    const Hinge* child_h1 = nullptr;
    for (const Hinge& h : m.hinges) {
      if (h.node == 0 && h.index == child.parent_hinge) parent_hinge = &h;
      if (h.node == 1 && h.index == 1) child_h1 = &h;
    }
    ASSERT_TRUE(parent_hinge && child_h1);
    for (double t : {0.05, 0.3, 0.6, 0.95}) {
      const std::vector<Pose> p = patch_poses(m, t);
      EXPECT_NEAR(std::abs(hinge_turn(p, *child_h1)), std::abs(hinge_turn(p, *parent_hinge)), 1e-9)
          << name << " t=" << t;
    }
  }
}

TEST(SlideMechanism, SlidePatchStaysInThePlaneOfItsHingeAndSlit) {
  for (const char* name : {"sm_on_pm", "sm_on_vm"}) {
    const Design d = example(name);
    const Mechanism& m = d.mechanism;
    ASSERT_EQ(m.sliders.size(), 1u);
    const Slider& s = m.sliders[0];
    for (double t : {0.1, 0.5, 0.9}) {
      const std::vector<Pose> p = body_poses(m, t);
      const Pose& slide = p[s.body];
      const Vec3 normal = slide.linear() * Vec3::UnitZ();
      const Vec3 origin = slide * lift(s.hinge_line.point);
      for (double along : {0.0, 30.0}) {
        const Vec3 on_slit = p[s.slit_body] * lift(s.slit_line.at(along));
        EXPECT_NEAR(normal.dot(on_slit - origin), 0.0, 1e-9) << name;
      }
      // and stays hinged on its host
      for (const Hinge& h : m.hinges) {
        if (h.node != s.node) continue;
        for (const Vec2& end : h.line) EXPECT_LT((slide * lift(end) - p[s.hinge_body] * lift(end)).norm(), 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace popup
