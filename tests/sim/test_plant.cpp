#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "cocarry/model/arm_kinematics.hpp"
#include "cocarry/sim/plant.hpp"

using namespace cocarry;
using namespace cocarry::sim;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.81;

Vector11d withArm(const Vector7d& q_deg) {
  Vector11d q = Vector11d::Zero();
  q.tail<7>() = q_deg * kDeg;
  return q;
}
// A configuration that holds 3 kg without saturating (tau2 = -31.6 N m) and one that loads every joint.
Vector11d qFolded() {
  return withArm((Vector7d() << 0, 15, 0, 130, 0, -40, 0).finished());
}
Vector11d qGeneric() {
  return withArm((Vector7d() << 30, 10, 20, 110, 10, -60, 40).finished());
}

void run(Plant& p, int steps, const PlantInput& in = PlantInput()) {
  for (int i = 0; i < steps; ++i) p.step(in);
}

Vector7d gravityRef(const Plant& p, double payload) {
  const auto& s = p.sample();
  return p.kinematics().arm().gravityTorques(Vector7d(s.q.tail<7>()), GravityOptions{true, payload, kG});
}

// Statics tolerance [N m], absolute, the same on every joint. At rest (settled, velocity motors at zero command) the
// measured torque may differ from the gravity model only by the constraint solver's residual: the default direct
// (Dantzig) LCP solve leaves ~2e-5 N m (measured), Bullet's PGS with 50 iterations ~3e-4 N m (platform notes: 50
// iterations held the Gen3's gravity torques to within 3e-4 N m). 1e-3 N m is 3x the PGS figure. It is not relative
// to the torque: the solver's residual does not scale with the load. What it must catch (StaticsToleranceCatches...
// below): a 1 % error of a 1 kg payload is 0.077 N m on joint 2 at q0; the former 2 %-of-torque tolerance allowed
// 0.6 N m there, so an 8 % payload error passed.
constexpr double kStaticsTolNm = 1e-3;
// Bullet's iterative PGS (the Dantzig solver's fallback) does not converge in its 50 iterations when a payload loads
// the chain: measured 9.3e-3 N m on joint 2 with 1 kg at q0 (3e-4 of the torque; the platform notes' 3e-4 N m is the
// bare arm), the residual showing as a slow drift of joint 6 (plant.hpp). 2x that: 0.02 N m, still 4x below the
// 0.077 N m of a 1 % payload error, which the PGS test checks too.
constexpr double kPgsStaticsTolNm = 0.02;

// Largest |tau_measured - gravityTorques(q, payload_ref)| over the joints, with the joint.
double worstStaticsError(const Plant& p, double payload_ref, double g, int* joint = nullptr) {
  const auto& s = p.sample();
  const Vector7d ref =
      p.kinematics().arm().gravityTorques(Vector7d(s.q.tail<7>()), GravityOptions{true, payload_ref, g});
  Eigen::Index j = 0;
  const double worst = (s.tau_measured - ref).cwiseAbs().maxCoeff(&j);
  if (joint) *joint = static_cast<int>(j);
  return worst;
}

void expectStatics(const Plant& p, double payload, const char* label, double tol = kStaticsTolNm) {
  const auto& s = p.sample();
  const Vector7d ref = gravityRef(p, payload);
  const Vector7d err = s.tau_measured - ref;
  std::printf("[statics %s] tau_err [N m] = %s\n", label, [&] {
    static char buf[256];
    std::snprintf(buf, sizeof buf, "%.2e %.2e %.2e %.2e %.2e %.2e %.2e (ref tau2 %.3f)", err[0], err[1], err[2], err[3],
                  err[4], err[5], err[6], ref[1]);
    return buf;
  }());
  for (int i = 0; i < 7; ++i) {
    EXPECT_LE(std::abs(err[i]), tol) << label << " joint " << i + 1 << ": measured " << s.tau_measured[i]
                                     << " reference " << ref[i];
    EXPECT_FALSE(s.saturated[i]) << label << " joint " << i + 1;
  }
}

PlantConfig quietConfig() {
  PlantConfig c;
  c.ft_force_noise = 0;
  c.ft_torque_noise = 0;
  c.handle_force_noise = 0;
  return c;
}

}  // namespace

TEST(Plant, MassesAndFramesMatchTheModelLibrary) {
  PlantConfig cfg;
  cfg.q_init = qGeneric();
  cfg.pose_init = PlatformPose{0.3, -0.2, 0.7};
  Plant p(cfg);
  const RobotModel& m = p.kinematics().model();
  double arm = m.toolMass();
  for (const auto& j : m.joints) arm += j.link.mass;
  EXPECT_NEAR(p.totalArmMass(), arm, 1e-12);
  EXPECT_EQ(p.numBulletLinks(), 10);
  // The flange of the simulated bodies (principal-axis link frames, lumped tool) is where the model's FK puts it.
  const auto& s = p.sample();
  const Eigen::Isometry3d ref = p.kinematics().flangeWorld(s.pose, Vector7d(s.q.tail<7>()));
  EXPECT_LT((s.flange_world.translation() - ref.translation()).norm(), 2e-6);
  EXPECT_LT((s.flange_world.linear() - ref.linear()).cwiseAbs().maxCoeff(), 2e-6);
  // ... and stays there while the whole robot moves.
  PlantInput in;
  in.v_ref << 3, -2, 1, 4, 0.2, -0.3, 0.4, 0.5, -0.6, 0.7, -0.8;
  run(p, 300, in);
  const Eigen::Isometry3d ref2 = p.kinematics().flangeWorld(p.sample().pose, Vector7d(p.sample().q.tail<7>()));
  EXPECT_LT((p.sample().flange_world.translation() - ref2.translation()).norm(), 1e-5);
  EXPECT_LT((p.sample().flange_world.linear() - ref2.linear()).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Plant, StaticsWithoutPayloadAndWith1kgAtQ0) {
  Plant p(quietConfig());
  run(p, 300);
  expectStatics(p, 0.0, "q0, no payload");
  p.attachObject(1.0, false);
  run(p, 500);
  expectStatics(p, 1.0, "q0, 1 kg");
  // robot-facts: the arm alone at q0 would give tau2 = -21.31 with 1 kg at the flange; here the tool and the
  // payload at the tool frame (0.145 m further) give more.
  EXPECT_LT(p.sample().tau_measured[1], -30.0);
  EXPECT_LT((p.sample().q - paperQ0()).cwiseAbs().maxCoeff(), 1e-5);  // held still
}

// The statics check must fail on a wrong model: the same held plant judged against a reference with the payload
// 1 % heavier or lighter, or with gravity of the wrong sign, exceeds the tolerance (by the margins printed).
TEST(Plant, StaticsToleranceCatchesA1PercentPayloadErrorAndAWrongSign) {
  Plant p(quietConfig());
  p.attachObject(1.0, false);
  run(p, 500);
  int j = -1;
  ASSERT_LE(worstStaticsError(p, 1.0, kG), kStaticsTolNm);
  for (const double seeded : {1.01, 0.99, 1.08}) {
    const double e = worstStaticsError(p, seeded, kG, &j);
    std::printf("[statics] payload %.2f kg in the reference: worst error %.4f N m (joint %d) = %.0fx the tolerance\n",
                seeded, e, j + 1, e / kStaticsTolNm);
    EXPECT_GT(e, 10 * kStaticsTolNm) << "payload " << seeded;
  }
  EXPECT_GT(worstStaticsError(p, 1.0, -kG), 10 * kStaticsTolNm);
  // Without a payload: the arm's own masses, 1 % off (gravity 1 % off scales every mass alike).
  Plant bare(quietConfig());
  run(bare, 300);
  ASSERT_LE(worstStaticsError(bare, 0.0, kG), kStaticsTolNm);
  const double e = worstStaticsError(bare, 0.0, 1.01 * kG, &j);
  std::printf("[statics] arm masses 1 %% off: worst error %.4f N m (joint %d)\n", e, j + 1);
  EXPECT_GT(e, 10 * kStaticsTolNm);
}

TEST(Plant, Statics3kgWhereTheArmCanHoldIt) {
  PlantConfig cfg = quietConfig();
  cfg.q_init = qFolded();
  Plant p(cfg);
  p.attachObject(3.0, false);
  run(p, 500);
  expectStatics(p, 3.0, "folded, 3 kg");
  PlantConfig g = quietConfig();
  g.q_init = qGeneric();
  Plant p2(g);
  p2.attachObject(3.0, false);
  run(p2, 500);
  expectStatics(p2, 3.0, "generic, 3 kg");
}

TEST(Plant, PgsSolverStaticsAreWithinTolerance) {
  PlantConfig cfg = quietConfig();
  cfg.solver = SolverType::PGS;
  Plant p(cfg);
  p.attachObject(1.0, false);
  run(p, 500);
  expectStatics(p, 1.0, "q0, 1 kg, PGS 50 it", kPgsStaticsTolNm);
  EXPECT_GT(worstStaticsError(p, 1.01, kG), 2 * kPgsStaticsTolNm);  // a 1 % payload error still fails
  EXPECT_GT(worstStaticsError(p, 0.99, kG), 2 * kPgsStaticsTolNm);
}

TEST(Plant, Joint2SaturatesWith3kgAtQ0AndTheArmSags) {
  Plant p(quietConfig());
  const Vector7d ref =
      p.kinematics().arm().gravityTorques(Vector7d(paperQ0().tail<7>()), GravityOptions{true, 3.0, kG});
  ASSERT_LT(ref[1], -40.0);  // about -46.5 N m with the sensor and gripper
  const double z0 = p.sample().flange_world.translation().z();
  p.attachObject(3.0, false);
  run(p, 100);
  const auto& s = p.sample();
  EXPECT_TRUE(s.saturated[1]);
  EXPECT_NEAR(s.tau_measured[1], -40.0, 1e-3);  // the motor gives all it has, and no more
  for (int i = 2; i < 7; ++i) EXPECT_FALSE(s.saturated[i]) << "joint " << i + 1;
  EXPECT_GT(s.q[5] - paperQ0()[5], 1e-3);  // joint 2 gives way
  EXPECT_LT(s.flange_world.translation().z(), z0 - 1e-3);
}

TEST(Plant, ArmJointVelocitiesAreTracked) {
  PlantConfig cfg = quietConfig();
  cfg.q_init = qFolded();
  Plant p(cfg);
  p.attachObject(1.0, false);
  PlantInput in;
  in.v_ref.tail<7>() << 0.2, -0.15, 0.3, -0.1, 0.4, 0.25, -0.5;
  run(p, 100, in);  // accelerate
  const Vector11d q_start = p.sample().q;
  run(p, 400, in);
  const auto& s = p.sample();
  EXPECT_LT((s.qd.tail<7>() - in.v_ref.tail<7>()).cwiseAbs().maxCoeff(), 1e-4);
  const Vector7d moved = s.q.tail<7>() - q_start.tail<7>();
  EXPECT_LT((moved - in.v_ref.tail<7>() * 0.4).cwiseAbs().maxCoeff(), 2e-4);
  for (bool sat : s.saturated) EXPECT_FALSE(sat);
}

TEST(Plant, VelocityCommandsAreClampedToTheUrdfLimits) {
  Plant p(quietConfig());
  PlantInput in;
  in.v_ref[4] = 10.0;  // joint 1, limit 1.3963 rad/s
  run(p, 200, in);
  EXPECT_NEAR(p.sample().qd[4], p.kinematics().model().joints[0].velocity_limit, 1e-4);
  EXPECT_EQ(p.sample().clamped_inputs, 200u);
}

TEST(Plant, PlatformFollowsIntegratePlatformOfTheWheelRates) {
  PlantConfig cfg = quietConfig();
  cfg.pose_init = PlatformPose{0.1, -0.2, 0.3};
  cfg.max_wheel_accel = 1e4;  // a step of 6 rad/s within one step: the kinematics alone
  Plant p(cfg);
  p.attachObject(1.0, false);
  PlantInput in;
  in.v_ref.head<4>() << 4.0, 6.0, -2.0, 3.0;  // translation + rotation
  PlatformPose ref = cfg.pose_init;
  for (int i = 0; i < 1000; ++i) {
    p.step(in);
    ref = p.kinematics().integratePlatform(ref, Eigen::Vector4d(in.v_ref.head<4>()), cfg.dt);
  }
  const auto& s = p.sample();
  EXPECT_NEAR(s.pose.x, ref.x, 1e-6);
  EXPECT_NEAR(s.pose.y, ref.y, 1e-6);
  EXPECT_NEAR(s.pose.yaw, ref.yaw, 1e-6);
  EXPECT_GT(std::hypot(s.pose.x - 0.1, s.pose.y + 0.2), 0.1);                         // it really moved
  EXPECT_LT((s.q.head<4>() - in.v_ref.head<4>() * 1.0).cwiseAbs().maxCoeff(), 1e-9);  // wheel angles
  // The Bullet bodies moved with the pose: the flange is where the model puts it.
  const Eigen::Isometry3d f = p.kinematics().flangeWorld(s.pose, Vector7d(s.q.tail<7>()));
  EXPECT_LT((s.flange_world.translation() - f.translation()).norm(), 1e-5);
  // The twist is G(yaw) w (within the secant's O(dt) rotation).
  const Eigen::Vector3d tw = p.kinematics().mecanum().G(s.pose.yaw) * in.v_ref.head<4>();
  EXPECT_LT((s.twist - tw).norm(), 1e-3);
}

TEST(Plant, WheelRatesChangeAtMostAtTheDriveAccelerationAndAHoldBrakes) {
  PlantConfig cfg = quietConfig();
  Plant p(cfg);
  PlantInput in;
  in.v_ref.head<4>() << 2.0, 2.0, 2.0, 2.0;  // forward at 2 rad/s (0.15 m/s)
  const double a = cfg.max_wheel_accel * cfg.dt;
  double prev = 0;
  for (int i = 0; i < 100; ++i) {
    p.step(in);
    const double w = p.sample().qd[0];
    ASSERT_LE(w - prev, a + 1e-12);
    prev = w;
  }
  EXPECT_NEAR(p.sample().qd[0], 2.0, 1e-12);  // reached after 2 / a steps
  PlantInput hold;
  hold.hold = true;
  int steps_to_stop = 0;
  while (p.sample().qd[0] > 0 && steps_to_stop < 1000) {
    p.step(hold);
    ++steps_to_stop;
  }
  // Brakes from 2 rad/s at max_wheel_accel (100 rad/s^2: 20 steps, 20 ms), within the 60 ms the contract allows.
  EXPECT_EQ(steps_to_stop, static_cast<int>(std::ceil(2.0 / a - 1e-9)));
}

TEST(Plant, HoldKeepsTheFlangeWithin2mmFor2sWith3kg) {
  PlantConfig cfg = quietConfig();
  cfg.q_init = qFolded();
  Plant p(cfg);
  p.attachObject(3.0, false);
  run(p, 200);  // settle the grasp
  PlantInput hold;
  hold.hold = true;
  hold.v_ref << 3, 3, 3, 3, 0.2, 0.2, -0.2, 0.2, 0.2, 0.2, 0.2;  // a stale command must be ignored
  const Eigen::Vector3d start = p.sample().flange_world.translation();
  const PlatformPose pose = p.sample().pose;
  double drift = 0;
  for (int i = 0; i < 2000; ++i) {
    p.step(hold);
    drift = std::max(drift, (p.sample().flange_world.translation() - start).norm());
  }
  std::printf("[hold] max flange drift over 2 s with 3 kg (from rest): %.3g mm\n", drift * 1e3);
  EXPECT_LT(drift, 2e-3);
  EXPECT_TRUE(p.sample().hold_active);
  EXPECT_EQ(p.sample().pose.x, pose.x);
  EXPECT_EQ(p.sample().pose.yaw, pose.yaw);
}

TEST(Plant, HoldDuringMotionBrakesAndReturnsToTheLatchedPose) {
  PlantConfig cfg = quietConfig();
  cfg.q_init = qFolded();
  Plant p(cfg);
  p.attachObject(3.0, false);
  PlantInput moving;
  moving.v_ref << 3, 3, 3, 3, 0.2, 0.2, -0.2, 0.2, 0.2, 0.2, 0.2;
  run(p, 200, moving);
  PlantInput hold = moving;
  hold.hold = true;
  const Vector7d q_latched = p.sample().q.tail<7>();  // hold latches the joints measured when it begins
  const PlatformPose pose = p.sample().pose;
  const Eigen::Vector3d start = p.sample().flange_world.translation() - Eigen::Vector3d(pose.x, pose.y, 0);
  double overshoot = 0;
  for (int i = 0; i < 2000; ++i) {
    p.step(hold);
    const Eigen::Vector3d f = p.sample().flange_world.translation() - Eigen::Vector3d(pose.x, pose.y, 0);
    overshoot = std::max(overshoot, (f - start).norm());
  }
  std::printf("[hold] braking from 0.2 rad/s on all joints with 3 kg: overshoot %.3g mm\n", overshoot * 1e3);
  EXPECT_LT((p.sample().q.tail<7>() - q_latched).cwiseAbs().maxCoeff(), 1e-4);
  // The wheels brake from 3 rad/s at max_wheel_accel: the platform rolls on by v^2 / (2 a r-scaled) and stops.
  const double a = cfg.max_wheel_accel, w0 = 3.0, r = p.kinematics().model().wheels.radius;
  const double roll = r * w0 * w0 / (2 * a);  // forward motion with all four wheels equal: v = r w
  EXPECT_NEAR(p.sample().pose.x - pose.x, roll, r * w0 * cfg.dt + 1e-9);
  EXPECT_EQ(p.sample().qd[0], 0.0);
  // Leaving hold resumes velocity control.
  run(p, 10, moving);
  EXPECT_FALSE(p.sample().hold_active);
  EXPECT_NEAR(p.sample().qd[4], 0.2, 1e-3);
}

TEST(Plant, NonFiniteCommandsAreTreatedAsHoldAndCounted) {
  Plant p(quietConfig());
  PlantInput in;
  in.v_ref[0] = std::numeric_limits<double>::quiet_NaN();
  in.v_ref[5] = std::numeric_limits<double>::infinity();
  const Vector11d q = p.sample().q;
  run(p, 100, in);
  EXPECT_EQ(p.sample().nonfinite_inputs, 100u);
  EXPECT_TRUE(p.sample().hold_active);
  EXPECT_TRUE(p.sample().q.allFinite());
  EXPECT_LT((p.sample().q - q).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(p.sample().pose.x, 0.0);
}

TEST(Plant, WristSensorReadsThePayloadWeight) {
  PlantConfig cfg;  // with noise
  Plant p(cfg);
  const double m = 1.0;
  p.attachObject(m, false);
  run(p, 300);
  const int n = 1000;
  Vector6d mean = Vector6d::Zero();
  double worst_force = 0;
  for (int i = 0; i < n; ++i) {
    p.step(PlantInput());
    const auto& s = p.sample();
    mean += s.ft_wrist / n;
    worst_force = std::max(worst_force, std::abs(s.ft_wrist[2] + m * kG));
  }
  const auto& s = p.sample();
  // Single readings: within 6 sigma of the weight. The mean: within 5 sigma / sqrt(n) plus 1 mN of physics.
  EXPECT_LT(worst_force, 6 * cfg.ft_force_noise);
  const double fs = 5 * cfg.ft_force_noise / std::sqrt(n) + 1e-3, ts = 5 * cfg.ft_torque_noise / std::sqrt(n) + 1e-4;
  EXPECT_NEAR(mean[0], 0.0, fs);
  EXPECT_NEAR(mean[1], 0.0, fs);
  EXPECT_NEAR(mean[2], -m * kG, fs);
  // Torque at the sensor origin: the weight acts at the tool point.
  const Eigen::Vector3d sensor = (s.flange_world * p.kinematics().model().last_link_to_flange.inverse() *
                                  p.kinematics().model().last_link_to_ft_sensor)
                                     .translation();
  const Eigen::Vector3d moment = (s.tool_world.translation() - sensor).cross(Eigen::Vector3d(0, 0, -m * kG));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mean[3 + i], moment[i], ts) << "torque axis " << i;
  EXPECT_GT(moment.norm(), 1.0);  // 0.145 m lever: a real check
  // Ground truth at the flange: the weight and its moment arm, exactly.
  const Eigen::Vector3d mf =
      (s.tool_world.translation() - s.flange_world.translation()).cross(Eigen::Vector3d(0, 0, -m * kG));
  EXPECT_LT((s.truth.wrench_flange.head<3>() - Eigen::Vector3d(0, 0, -m * kG)).norm(), 1e-3);
  EXPECT_LT((s.truth.wrench_flange.tail<3>() - mf).norm(), 1e-3);
  EXPECT_TRUE(s.truth.attached);
  EXPECT_DOUBLE_EQ(s.truth.payload_kg, m);
}

TEST(Plant, BoxHeldRigidlyAtItsEndLoadsTheToolWithItsWeightAndMoment) {
  PlantConfig cfg = quietConfig();
  cfg.object.pivot_grasp = false;  // rigid grasp: the box's moment reaches the wrist
  Plant p(cfg);
  const double m = 0.8;
  p.attachObject(m, true);
  p.stopScript();  // nobody holds the far end
  run(p, 400);
  const auto& s = p.sample();
  const Eigen::Vector3d w(0, 0, -m * kG);
  const Eigen::Vector3d r = s.truth.object_pose.translation() - s.tool_world.translation();
  EXPECT_NEAR(r.norm(), 0.3, 1e-3);  // COM half a length beyond the grasp
  EXPECT_LT((s.truth.wrench_tool.head<3>() - w).norm(), 2e-3);
  EXPECT_LT((s.truth.wrench_tool.tail<3>() - r.cross(w)).norm(), 2e-3);
  // The statics include the box's moment: compare with the joint torques of that wrench.
  ArmState st;
  const auto& arm = p.kinematics().arm();
  arm.forward(Vector7d(s.q.tail<7>()), st);
  const Matrix6x7d j = arm.pointJacobian(st, st.tool.translation());  // arm-base = task frame at pose 0
  Vector6d wrench;
  wrench << w, r.cross(w);
  const Vector7d ref = arm.gravityTorques(st, GravityOptions{true, 0.0, kG}) - j.transpose() * wrench;
  EXPECT_LT((s.tau_measured - ref).cwiseAbs().maxCoeff(), 0.02);
}

TEST(Plant, ReleasedObjectFallsAndTheWristUnloads) {
  Plant p(quietConfig());
  p.attachObject(2.0, false);
  run(p, 100);
  const double z = p.sample().truth.object_pose.translation().z();
  p.releaseObject();
  run(p, 200);
  const auto& s = p.sample();
  EXPECT_FALSE(s.truth.attached);
  EXPECT_TRUE(s.truth.object_present);
  EXPECT_NEAR(s.truth.object_pose.translation().z(), z - 0.5 * kG * 0.2 * 0.2, 5e-3);
  EXPECT_LT(s.truth.wrench_flange.norm(), 1e-6);
  EXPECT_THROW(p.attachObject(-1.0, false), InputError);
  EXPECT_THROW(p.attachObject(8.5, false), InputError);
  EXPECT_THROW(p.attachObject(std::nan(""), true), InputError);
}

TEST(Plant, UserAndDemonstratorForcesFollowTheSpringDamperLaw) {
  PlantConfig cfg = quietConfig();
  cfg.people.timing_variation = 0;  // known gains and timing
  cfg.people.gain_variation = 0;
  cfg.people.path_variation = 0;
  cfg.script.start_delay = 0.05;
  cfg.script.lift_duration = 0.5;
  Plant p(cfg);
  const double m = 2.0;
  p.attachObject(m, true);
  p.startScript(People::UserAndDemonstrator, 3);
  const Eigen::Vector3d tool_start = p.sample().tool_world.translation(), hand_start = p.sample().truth.user_hand;
  const PeopleConfig& pc = cfg.people;
  int checked = 0;
  bool saw_lift = false;
  for (int i = 0; i < 700; ++i) {  // lift ends at 0.55 s
    const GroundTruth before = p.sample().truth;
    PlantInput in;  // the robot holds still: the springs stretch
    p.step(in);
    const GroundTruth& t = p.sample().truth;
    ASSERT_TRUE(t.user_active);
    ASSERT_TRUE(t.demonstrator_active);
    const Eigen::Vector3d fu = personForce(pc.user_stiffness, pc.user_damping, t.user_target, t.user_target_vel,
                                           before.user_hand, before.user_hand_vel, pc.user_weight_share * m * kG);
    const Eigen::Vector3d fd =
        personForce(pc.demonstrator_stiffness, pc.demonstrator_damping, t.demonstrator_target,
                    t.demonstrator_target_vel, before.tool_pos, before.tool_vel, (1 - pc.user_weight_share) * m * kG);
    ASSERT_LT((t.user_force - fu).norm(), 1e-9) << "step " << i;
    ASSERT_LT((t.demonstrator_force - fd).norm(), 1e-9) << "step " << i;
    // The handle sensor reads the demonstrator force (noise off here); the wrist adds it to the object's wrench.
    ASSERT_LT((p.sample().demo_handle_force - t.demonstrator_force).norm(), 1e-12);
    ASSERT_LT((t.wrench_tool.head<3>() - t.object_wrench_tool.head<3>() - t.demonstrator_force).norm(), 1e-9);
    saw_lift |= t.stage == 1;
    ++checked;
  }
  EXPECT_TRUE(saw_lift);
  EXPECT_EQ(checked, 700);
  // After the lift the targets are 16 cm up; the demonstrator's target started at the tool.
  const GroundTruth& t = p.sample().truth;
  EXPECT_EQ(t.stage, 1);  // in the pause after the lift
  EXPECT_NEAR(t.demonstrator_target.z() - tool_start.z(), 0.16, 1e-9);
  EXPECT_NEAR(t.user_target.z() - hand_start.z(), 0.16, 1e-9);
  // The arm is commanded still, but 0.16 m x 300 N/m + m g / 2 at the tool exceeds joint 2's 40 N m: it yields.
  EXPECT_GT(t.demonstrator_force.z(), 20.0);
}

TEST(Plant, SameSeedsAndInputsGiveBitIdenticalSamples) {
  auto make = [] {
    PlantConfig cfg;
    cfg.seed = 42;
    cfg.script.start_delay = 0.1;
    auto p = std::make_unique<Plant>(cfg);
    p->attachObject(3.0, true);
    p->startScript(People::UserAndDemonstrator, 7);
    return p;
  };
  auto a = make(), b = make();
  PlantInput in;
  for (int i = 0; i < 1500; ++i) {
    in.v_ref << std::sin(i * 1e-3), 0.5, -0.5, 1.0, 0.1 * std::cos(i * 2e-3), 0.05, 0, -0.05, 0.1, 0, 0.2;
    in.hold = (i / 300) % 4 == 3;
    a->step(in);
    b->step(in);
    const PlantSample &sa = a->sample(), &sb = b->sample();
    ASSERT_TRUE(sa.q == sb.q) << i;
    ASSERT_TRUE(sa.qd == sb.qd) << i;
    ASSERT_TRUE(sa.tau_measured == sb.tau_measured) << i;
    ASSERT_TRUE(sa.ft_wrist == sb.ft_wrist) << i;
    ASSERT_TRUE(sa.demo_handle_force == sb.demo_handle_force) << i;
    ASSERT_TRUE(sa.truth.wrench_flange == sb.truth.wrench_flange) << i;
    ASSERT_TRUE(sa.truth.object_pose.matrix() == sb.truth.object_pose.matrix()) << i;
    ASSERT_TRUE(sa.flange_world.matrix() == sb.flange_world.matrix()) << i;
    ASSERT_EQ(sa.pose.x, sb.pose.x);
  }
  // A different noise seed changes the sensor noise only.
  PlantConfig c2;
  c2.seed = 43;
  Plant p1{PlantConfig()}, p2(c2);
  p1.step(PlantInput());
  p2.step(PlantInput());
  EXPECT_NE(p1.sample().ft_wrist, p2.sample().ft_wrist);
  EXPECT_EQ(p1.sample().q, p2.sample().q);
}

TEST(Plant, ConfigValidationNamesTheField) {
  auto expectError = [](const PlantConfig& c, const std::string& field) {
    try {
      Plant p(c);
      ADD_FAILURE() << "no error for " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  PlantConfig c;
  c.dt = 0;
  expectError(c, "plant.dt");
  c = PlantConfig();
  c.solver_iterations = 0;
  expectError(c, "plant.solver_iterations");
  c = PlantConfig();
  c.q_init[5] = 3.0;  // joint 2 beyond +-2.24
  expectError(c, "plant.q_init[5]");
  c = PlantConfig();
  c.q_init[6] = std::nan("");
  expectError(c, "plant.q_init[6]");
  c = PlantConfig();
  c.ft_force_noise = -1;
  expectError(c, "plant.ft_force_noise");
  c = PlantConfig();
  c.object.length = 0;
  expectError(c, "object.length");
  c = PlantConfig();
  c.people.user_weight_share = 1.5;
  expectError(c, "people.user_weight_share");
  c = PlantConfig();
  c.script.carry_duration = -2;
  expectError(c, "script.carry_duration");
}

TEST(Plant, UserHoldingTheFarEndTakesHalfTheWeight) {
  Plant p(quietConfig());  // default: the box hangs on a pivot at the tool point
  const double m = 4.0;
  p.attachObject(m, true);  // the user holds still at the far end, carrying m g / 2
  run(p, 1000);
  const auto& s = p.sample();
  EXPECT_TRUE(s.truth.user_active);
  EXPECT_NEAR(s.truth.user_force.z(), 0.5 * m * kG, 0.05);
  // The wrist sees half the weight and no moment (the two supports are symmetric about the COM).
  EXPECT_NEAR(s.ft_wrist[2], -0.5 * m * kG, 0.05);
  EXPECT_LT(s.truth.wrench_tool.tail<3>().norm(), 0.05);
}

TEST(Plant, FullScriptWithAStillRobotStaysFinite) {
  PlantConfig cfg;
  cfg.script.start_delay = 0.1;
  cfg.script.lift_duration = 0.3;
  cfg.script.carry_duration = 1.0;
  cfg.script.lower_duration = 0.3;
  cfg.script.pause = 0.1;
  Plant p(cfg);
  p.attachObject(5.0, true);
  p.startScript(People::UserAndDemonstrator, 11);
  int max_stage = 0;
  for (int i = 0; i < 2500; ++i) {
    p.step(PlantInput());
    const auto& s = p.sample();
    ASSERT_TRUE(s.q.allFinite() && s.ft_wrist.allFinite() && s.tau_measured.allFinite()) << i;
    ASSERT_GE(s.truth.stage, max_stage);  // stages only advance
    max_stage = s.truth.stage;
  }
  EXPECT_EQ(max_stage, 4);
  EXPECT_EQ(p.sample().solver_fallbacks, 0);
}
