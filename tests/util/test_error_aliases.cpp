// Each domain's header names the hierarchy's class in its own namespace (bus::BusError, learning::ModelError,
// launch::LaunchError, session::SessionError): the same types, so one catch clause catches them all.
#include <gtest/gtest.h>

#include <type_traits>

#include "cocarry/bus/bus.hpp"
#include "cocarry/learning/gmm.hpp"
#include "cocarry/model/robot_model.hpp"
#include "cocarry/tools/launch/process_group.hpp"
#include "cocarry/tools/session/session.hpp"

namespace cocarry {
namespace {

static_assert(std::is_same_v<bus::BusError, BusError>);
static_assert(std::is_same_v<learning::ModelError, ModelError>);
static_assert(std::is_same_v<launch::LaunchError, LaunchError>);
static_assert(std::is_same_v<session::SessionError, SessionError>);

TEST(Error, RobotAndMixtureModelErrorsAreOne) {
  // Before: RobotModel's ModelError was a runtime_error, the GMM's an InputError; now one class.
  EXPECT_THROW(RobotModel::load("/nonexistent.urdf"), learning::ModelError);
  EXPECT_THROW(RobotModel::load("/nonexistent.urdf"), InputError);
  try {
    throw session::SessionError("x");
  } catch (const Error& e) {
    EXPECT_EQ(exitCodeFor(e), kExitFailure);
  }
}

}  // namespace
}  // namespace cocarry
