// The shared limits and defaults (util/limits.hpp): every struct that has its own copy of the control period or
// gravity starts from the one constant, so a plant, observer and controller built with defaults agree.
#include <gtest/gtest.h>

#include <cocarry/sim_control_t.hpp>

#include "cocarry/control/admittance.hpp"
#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/model/force_capability.hpp"
#include "cocarry/observer/wrench_observer.hpp"
#include "cocarry/sim/plant.hpp"
#include "cocarry/util/limits.hpp"

namespace cocarry {
namespace {

TEST(Limits, ControlPeriodDefaultsAgree) {
  EXPECT_EQ(sim::PlantConfig{}.dt, kControlDt);
  EXPECT_EQ(ObserverParams{}.dt, kControlDt);
  EXPECT_EQ(ControllerParams{}.dt, kControlDt);
  EXPECT_EQ(ControllerParams{}.admittance.dt, kControlDt);
  EXPECT_EQ(AdmittanceParams{}.dt, kControlDt);
}

TEST(Limits, GravityDefaultsAgree) {
  EXPECT_EQ(sim::PlantConfig{}.gravity, kGravity);
  EXPECT_EQ(ObserverParams{}.g, kGravity);
  EXPECT_EQ(GravityOptions{}.g, kGravity);
  EXPECT_EQ(CapabilityParams{}.gravity.g, kGravity);
}

TEST(Limits, ObjectMassLimit) {
  EXPECT_EQ(sim::kMaxObjectMass, kMaxObjectMass);
  EXPECT_GT(kMaxObjectMass, 0);
}

TEST(Limits, PeopleModeMapping) {
  EXPECT_EQ(sim::peopleFromOption("none"), sim::People::None);
  EXPECT_EQ(sim::peopleFromOption("user"), sim::People::User);
  EXPECT_EQ(sim::peopleFromOption("follow"), sim::People::UserFollowing);
  EXPECT_EQ(sim::peopleFromOption("demo"), sim::People::UserAndDemonstrator);
  EXPECT_THROW(sim::peopleFromOption("crowd"), InputError);
  EXPECT_EQ(sim::peopleOptionNames(), (std::vector<std::string>{"none", "user", "follow", "demo"}));
  EXPECT_EQ(sim::peopleFromMessage(sim_control_t::PEOPLE_NONE), sim::People::None);
  EXPECT_EQ(sim::peopleFromMessage(sim_control_t::PEOPLE_USER), sim::People::User);
  EXPECT_EQ(sim::peopleFromMessage(sim_control_t::PEOPLE_USER_AND_DEMONSTRATOR), sim::People::UserAndDemonstrator);
  EXPECT_EQ(sim::peopleFromMessage(99), sim::People::None);
}

TEST(Limits, ReceiveBuffers) {
  EXPECT_EQ(kRecvBufBytes, 4 << 20);
  EXPECT_EQ(kLargeRecvBufBytes, 8 << 20);
}

}  // namespace
}  // namespace cocarry
