// The error hierarchy (util/error.hpp): every domain error is a cocarry::Error, and exitCodeFor maps it to the
// documented exit status (2 bad input, 1 everything else).
#include <gtest/gtest.h>

#include <stdexcept>

#include "cocarry/util/error.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry {
namespace {

template <class E>
bool caughtAsError() {
  try {
    throw E("x");
  } catch (const Error& e) {
    return std::string(e.what()) == "x";
  } catch (...) {
    return false;
  }
}

TEST(Error, EveryDomainErrorIsACocarryError) {
  EXPECT_TRUE(caughtAsError<InputError>());
  EXPECT_TRUE(caughtAsError<ModelError>());
  EXPECT_TRUE(caughtAsError<BusError>());
  EXPECT_TRUE(caughtAsError<LaunchError>());
  EXPECT_TRUE(caughtAsError<SessionError>());
  EXPECT_FALSE(caughtAsError<std::runtime_error>());
}

TEST(Error, AModelErrorIsAnInputError) {
  EXPECT_THROW(throw ModelError("bad urdf"), InputError);
  bool caught = false;
  try {
    throw BusError("no route");
  } catch (const InputError&) {
  } catch (const Error&) {
    caught = true;
  }
  EXPECT_TRUE(caught) << "a BusError is not an InputError";
}

TEST(Error, ParseThrowsInputError) {
  EXPECT_THROW(parseDouble("x", "--dt"), InputError);
  EXPECT_THROW(parseDouble("x", "--dt"), Error);
}

TEST(Error, ExitCodesAreAsDocumented) {
  EXPECT_EQ(kExitOk, 0);
  EXPECT_EQ(kExitFailure, 1);
  EXPECT_EQ(kExitBadInput, 2);
  EXPECT_EQ(kExitTargetMissed, 3);
  EXPECT_EQ(exitCodeFor(InputError("x")), kExitBadInput);
  EXPECT_EQ(exitCodeFor(ModelError("x")), kExitBadInput);
  EXPECT_EQ(exitCodeFor(BusError("x")), kExitFailure);
  EXPECT_EQ(exitCodeFor(LaunchError("x")), kExitFailure);
  EXPECT_EQ(exitCodeFor(SessionError("x")), kExitFailure);
  EXPECT_EQ(exitCodeFor(Error("x")), kExitFailure);
  EXPECT_EQ(exitCodeFor(std::runtime_error("x")), kExitFailure);
  EXPECT_EQ(exitCodeFor(std::bad_alloc()), kExitFailure);
}

}  // namespace
}  // namespace cocarry
