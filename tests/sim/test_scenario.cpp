#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/sim/scenario.hpp"
#include "scenario_error.hpp"

using namespace cocarry;
using namespace cocarry::sim;

using test::errorOf;

TEST(Scenario, DefaultFileHasThePaperValues) {
  const Scenario s = loadScenario(defaultScenarioPath());
  const PlantConfig& p = s.plant;
  EXPECT_EQ(p.urdf, defaultUrdfPath());
  EXPECT_DOUBLE_EQ(p.dt, 1e-3);
  EXPECT_EQ(p.solver_iterations, 50);
  EXPECT_EQ(p.solver, SolverType::Dantzig);
  EXPECT_LT((p.q_init - paperQ0()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_DOUBLE_EQ(p.script.lift_height, 0.16);
  EXPECT_DOUBLE_EQ(p.script.carry_dx, 0.9);
  EXPECT_DOUBLE_EQ(p.script.carry_dy, -1.35);
  EXPECT_DOUBLE_EQ(p.object.length, 0.6);
  EXPECT_EQ(s.experiment.payloads_kg, (std::vector<double>{1, 3, 5}));
  EXPECT_EQ(s.experiment.demonstrations, 4);
  EXPECT_DOUBLE_EQ(p.people.user_weight_share, 0.5);
  EXPECT_DOUBLE_EQ(p.people.user_stiffness, 300);
}

TEST(Scenario, DumpLoadsBackToTheSameValues) {
  Scenario s = loadScenario(defaultScenarioPath());
  s.plant.pose_init = PlatformPose{0.25, -1.5, 0.3};
  s.plant.seed = 18446744073709551615ull;
  s.plant.solver = SolverType::PGS;
  s.plant.q_init[6] = 0.123456789012345;
  s.experiment.payloads_kg = {0.5, 2};
  const std::string text = dumpScenario(s);
  const Scenario r = parseScenario(text, "dump");
  EXPECT_EQ(dumpScenario(r), text);
  EXPECT_EQ(r.plant.seed, s.plant.seed);
  EXPECT_EQ(r.plant.solver, SolverType::PGS);
  EXPECT_NEAR(r.plant.q_init[6], 0.123456789012345, 1e-15);
  EXPECT_NEAR(r.plant.pose_init.yaw, 0.3, 1e-15);
  EXPECT_EQ(r.experiment.payloads_kg, s.experiment.payloads_kg);
}

TEST(Scenario, PartialFilesKeepTheDefaults) {
  const Scenario s = parseScenario("script:\n  lift_height: 0.2\n");
  EXPECT_DOUBLE_EQ(s.plant.script.lift_height, 0.2);
  EXPECT_DOUBLE_EQ(s.plant.script.carry_dx, 0.9);
}

TEST(Scenario, ErrorsNameTheKeyAndTheValue) {
  std::string e = errorOf("plant:\n  dtt: 0.001\n");
  EXPECT_NE(e.find("plant.dtt"), std::string::npos) << e;
  EXPECT_NE(e.find("0.001"), std::string::npos) << e;
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  e = errorOf("experiment:\n  payloads_kg: [1, -3, 5]\n");
  EXPECT_NE(e.find("experiment.payloads_kg[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("-3"), std::string::npos) << e;
  e = errorOf("plant:\n  dt: .nan\n");
  EXPECT_NE(e.find("plant.dt"), std::string::npos) << e;
  EXPECT_NE(e.find(".nan"), std::string::npos) << e;
  e = errorOf("plant:\n  dt: nan\n");
  EXPECT_NE(e.find("plant.dt"), std::string::npos) << e;
  e = errorOf("plant:\n  dt: -0.001\n");
  EXPECT_NE(e.find("plant.dt"), std::string::npos) << e;
  e = errorOf("people:\n  user_stiffness: abc\n");
  EXPECT_NE(e.find("people.user_stiffness"), std::string::npos) << e;
  EXPECT_NE(e.find("abc"), std::string::npos) << e;
  e = errorOf("plant:\n  q_init_deg: [0, 0, 0]\n");
  EXPECT_NE(e.find("plant.q_init_deg"), std::string::npos) << e;
  e = errorOf("plant:\n  solver: magic\n");
  EXPECT_NE(e.find("magic"), std::string::npos) << e;
  e = errorOf("plant:\n  pose_init: {x: 0, z: 1}\n");
  EXPECT_NE(e.find("plant.pose_init.z"), std::string::npos) << e;
  e = errorOf("robot: 1\n");
  EXPECT_NE(e.find("'robot'"), std::string::npos) << e;
  e = errorOf("experiment:\n  demonstrations: 2.5\n");
  EXPECT_NE(e.find("experiment.demonstrations"), std::string::npos) << e;
  e = errorOf("plant:\n  noise_seed: -4\n");
  EXPECT_NE(e.find("plant.noise_seed"), std::string::npos) << e;
  e = errorOf("script: [1, 2]\n");
  EXPECT_NE(e.find("script"), std::string::npos) << e;
  e = errorOf("plant: {dt: [1\n");
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
  e = errorOf("");
  EXPECT_NE(e.find("empty"), std::string::npos) << e;
  EXPECT_THROW(loadScenario("/nonexistent/scenario.yaml"), InputError);
}

// Demonstrations to several goals (docs/goals.md): experiment.demonstration_goals [dx, dy, dz] become each
// demonstration's script (carry_dx, carry_dy, place_dz), cycling; the lowering ends on the placing surface.
TEST(Scenario, DemonstrationGoalsBecomeEachDemonstrationsScript) {
  const std::string base = "experiment: {demonstration_goals: [[0.7, -1.15, 0.05], [1.1, -1.55, -0.05]]}\n";
  const Scenario s = parseScenario(base, "goals");
  ASSERT_EQ(s.experiment.demonstration_goals.size(), 2u);
  const ScriptConfig s1 = s.experiment.scriptToGoal(s.plant.script, 1);
  const ScriptConfig s3 = s.experiment.scriptToGoal(s.plant.script, 3);  // (3 - 1) mod 2 = goal 0 again
  EXPECT_DOUBLE_EQ(s1.carry_dx, 0.7);
  EXPECT_DOUBLE_EQ(s1.place_dz, 0.05);
  EXPECT_DOUBLE_EQ(s3.carry_dy, -1.15);
  EXPECT_DOUBLE_EQ(s.experiment.scriptToGoal(s.plant.script, 2).place_dz, -0.05);
  // The dump keeps them (a --reuse-demos run compares dumps).
  EXPECT_EQ(dumpScenario(parseScenario(dumpScenario(s), "dump")), dumpScenario(s));
  // The lowering ends at place_dz (exactly: minimum jerk reaches 1), from the carry height lift_height.
  const CarryScript script(s1, ScriptVariation());
  EXPECT_NEAR(script.at(1000).offset.z(), 0.05, 1e-12);
  EXPECT_NEAR(script.at(script.stageStart(kStageLower)).offset.z(), s1.lift_height, 1e-12);
  // No goals: the script as it is.
  const Scenario none = parseScenario("script: {carry_dx: 0.5}\n", "none");
  EXPECT_DOUBLE_EQ(none.experiment.scriptToGoal(none.plant.script, 4).carry_dx, 0.5);
  EXPECT_NE(errorOf("experiment: {demonstration_goals: [[0.7, -1.15]]}\n").find("demonstration_goals[0]"),
            std::string::npos);
  EXPECT_NE(errorOf("experiment: {demonstration_goals: [[0.7, -1.15, 0.2]]}\n").find("within +-0.1 m"),
            std::string::npos);
  EXPECT_NE(errorOf("experiment: {demonstration_goals: [[0.7, .nan, 0]]}\n").find("demonstration_goals"),
            std::string::npos);
  EXPECT_NE(errorOf("script: {place_dz: 0.12}\n").find("script.place_dz"), std::string::npos);
  EXPECT_NE(errorOf("script: {lift_height: 0.05, place_dz: 0.06}\n").find("below script.lift_height"),
            std::string::npos);
}
