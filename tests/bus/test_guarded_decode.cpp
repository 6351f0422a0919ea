// The guarded decode path (bus::guardedDecode) on every message type: valid messages round-trip; random bytes,
// truncated buffers, absurd or negative counts and string lengths behind a valid hash, NaN/inf and wrong sizes are
// all rejected with a reason, without a crash and without a large allocation.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>

#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/wire_check.hpp"
#include "rlimit.hpp"
#include "samples.hpp"

namespace cocarry::test {
namespace {

using bus::guardedDecode;

template <class T>
struct Rejection {
  bool ok;
  bool decode_error;
  std::string why;
};

template <class T>
Rejection<T> decode(const std::vector<uint8_t>& b) {
  T out{};
  Rejection<T> r{};
  r.ok = guardedDecode<T>(b.data(), b.size(), out, r.why, r.decode_error);
  return r;
}

void putI32(std::vector<uint8_t>& b, size_t off, uint32_t v) {
  ASSERT_LE(off + 4, b.size());
  for (int i = 0; i < 4; ++i) b[off + i] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

template <class T>
class GuardedDecodeAll : public ::testing::Test {};
using AllTypes =
    ::testing::Types<robot_state_t, robot_command_t, wrench_estimate_t, ft_sensor_t, ground_truth_t, task_status_t,
                     controller_mode_t, sim_control_t, fault_t, health_t, gmm_model_t, goal_t>;
TYPED_TEST_SUITE(GuardedDecodeAll, AllTypes);

TYPED_TEST(GuardedDecodeAll, ValidMessageRoundTrips) {
  const TypeParam m = sample<TypeParam>();
  const auto bytes = encode(m);
  TypeParam out{};
  std::string why;
  bool decode_error = true;
  ASSERT_TRUE(guardedDecode<TypeParam>(bytes.data(), bytes.size(), out, why, decode_error)) << why;
  EXPECT_FALSE(decode_error);
  EXPECT_EQ(encode(out), bytes);  // every field survived
}

TYPED_TEST(GuardedDecodeAll, EveryTruncationIsRejected) {
  const auto bytes = encode(sample<TypeParam>());
  for (size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<long>(n));
    const auto r = decode<TypeParam>(cut);
    ASSERT_FALSE(r.ok) << "accepted a buffer truncated to " << n << " of " << bytes.size();
    EXPECT_TRUE(r.decode_error);
    EXPECT_FALSE(r.why.empty());
  }
}

TYPED_TEST(GuardedDecodeAll, TrailingBytesAreRejected) {
  auto bytes = encode(sample<TypeParam>());
  bytes.push_back(0);
  const auto r = decode<TypeParam>(bytes);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.why.empty());
}

TYPED_TEST(GuardedDecodeAll, NullAndEmptyBuffersAreRejected) {
  TypeParam out{};
  std::string why;
  bool de = false;
  EXPECT_FALSE(guardedDecode<TypeParam>(nullptr, 0, out, why, de));
  EXPECT_TRUE(de);
  EXPECT_FALSE(why.empty());
}

TYPED_TEST(GuardedDecodeAll, RandomBytesNeverCrash) {
  std::mt19937 rng(20240611);
  const auto good = encode(sample<TypeParam>());
  constexpr int kTrials = 2000;
  constexpr size_t kMaxLen = 2048;
  int accepted_with_bad_hash = 0;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<uint8_t> b(rng() % kMaxLen);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    const bool with_hash = (t % 2 == 0) && b.size() >= 8;
    if (with_hash) std::memcpy(b.data(), good.data(), 8);             // valid hash, random body
    if (t % 7 == 0 && b.size() > good.size()) b.resize(good.size());  // right size, random body, sometimes
    const auto r = decode<TypeParam>(b);
    if (!with_hash && r.ok) ++accepted_with_bad_hash;
    if (!r.ok) {
      EXPECT_FALSE(r.why.empty());
    }
  }
  EXPECT_EQ(accepted_with_bad_hash, 0);
}

TYPED_TEST(GuardedDecodeAll, WrongTypeIsRejectedByHash) {
  // A robot_command_t where a TypeParam is expected (and a fault_t for the command itself).
  const auto other =
      std::is_same_v<TypeParam, robot_command_t> ? encode(sample<fault_t>()) : encode(sample<robot_command_t>());
  const auto r = decode<TypeParam>(other);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.decode_error);
  EXPECT_NE(r.why.find("hash"), std::string::npos) << r.why;
}

// --- Absurd and negative counts / string lengths behind a valid hash --------------------------------------------

struct GmmOffsets {
  size_t dim, num_components, first_name_len, cov_size, num_stiffness, num_inputs, num_outputs;
};

GmmOffsets gmmOffsets(const std::vector<uint8_t>& b, const gmm_model_t& g) {
  bus::WireWalker w(b.data(), b.size());
  GmmOffsets o{};
  w.i64();  // hash
  w.i64();
  w.i64();
  w.i8();
  o.dim = w.pos();
  w.i32();
  o.num_components = w.pos();
  w.i32();
  o.first_name_len = w.pos();
  w.strings(g.dim);
  w.strings(g.dim);
  w.doubles(g.num_components);
  w.doubles(int64_t(g.num_components) * g.dim);
  o.cov_size = w.pos();
  w.i32();
  w.doubles(int64_t(g.num_components) * g.cov_size);
  o.num_stiffness = w.pos();
  w.i32();
  w.doubles(g.num_stiffness);
  o.num_inputs = w.pos();
  w.i32();
  w.i32s(g.num_inputs);
  o.num_outputs = w.pos();
  return o;
}

class AbsurdCounts : public ::testing::TestWithParam<uint32_t> {};

TEST_P(AbsurdCounts, GmmModelCountsAndStringLengthsRejectedBeforeDecode) {
  const gmm_model_t g = sample<gmm_model_t>();
  const auto good = encode(g);
  const GmmOffsets o = gmmOffsets(good, g);
  // Sanity: the offsets point at the fields they name.
  ASSERT_EQ(good[o.dim + 3], 2);
  ASSERT_EQ(good[o.cov_size + 3], 4);
  ASSERT_EQ(good[o.first_name_len + 3], 2);  // "z" + NUL
  const std::pair<const char*, size_t> fields[] = {
      {"dim", o.dim},
      {"num_components", o.num_components},
      {"dim_names[0] length", o.first_name_len},
      {"cov_size", o.cov_size},
      {"num_stiffness", o.num_stiffness},
      {"num_inputs", o.num_inputs},
      {"num_outputs", o.num_outputs},
  };
  for (const auto& [name, off] : fields) {
    auto b = good;
    putI32(b, off, GetParam());
    const auto r = decode<gmm_model_t>(b);
    EXPECT_FALSE(r.ok) << name << " = " << static_cast<int32_t>(GetParam()) << " accepted";
    EXPECT_TRUE(r.decode_error) << name;
    // The wire check must catch it: a decode() that threw means LCM's decoder already tried to allocate.
    EXPECT_EQ(r.why.find("threw"), std::string::npos) << name << ": " << r.why;
    EXPECT_FALSE(r.why.empty()) << name;
  }
}

TEST_P(AbsurdCounts, HealthChannelCountRejected) {
  auto b = encode(sample<health_t>());
  // hash(8) utime(8) process(4 + len) pid(4) uptime(8) -> num_channels
  const size_t off = 8 + 8 + 4 + sample<health_t>().process.size() + 1 + 4 + 8;
  ASSERT_EQ(b[off + 3], 2);
  putI32(b, off, GetParam());
  const auto r = decode<health_t>(b);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.why.find("threw"), std::string::npos) << r.why;
}

TEST_P(AbsurdCounts, FaultStringLengthsRejected) {
  const fault_t f = sample<fault_t>();
  const auto good = encode(f);
  const size_t source_len = 8 + 8;
  const size_t reason_len = source_len + 4 + f.source.size() + 1 + 4;
  const size_t detail_len = reason_len + 4 + f.reason.size() + 1;
  for (size_t off : {source_len, reason_len, detail_len}) {
    auto b = good;
    putI32(b, off, GetParam());
    const auto r = decode<fault_t>(b);
    EXPECT_FALSE(r.ok) << "string length at " << off;
    EXPECT_EQ(r.why.find("threw"), std::string::npos) << r.why;
  }
}

INSTANTIATE_TEST_SUITE_P(Counts, AbsurdCounts,
                         ::testing::Values(0x7fffffffu, 0xffffffffu /* -1 */, 0x80000000u /* INT_MIN */, 0x10000000u,
                                           1000u));

TEST(GuardedDecode, ZeroLengthStringRejected) {
  // LCM strings carry their NUL: a length of 0 is malformed.
  auto b = encode(sample<fault_t>());
  putI32(b, 16, 0);
  EXPECT_FALSE(decode<fault_t>(b).ok);
}

TEST(GuardedDecode, StringWithoutNulRejected) {
  auto b = encode(sample<fault_t>());
  const size_t source_end = 16 + 4 + sample<fault_t>().source.size();  // the NUL of source
  ASSERT_EQ(b[source_end], 0);
  b[source_end] = 'x';
  EXPECT_FALSE(decode<fault_t>(b).ok);
}

// --- Semantic validation: NaN / inf / ranges ---------------------------------------------------------------------

template <class T, class Mutate>
std::string rejectReason(Mutate mutate) {
  T m = sample<T>();
  mutate(m);
  const auto r = decode<T>(encode(m));
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.decode_error) << "should decode, then fail validation: " << r.why;
  return r.why;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Validate, NonFiniteFieldsRejectedWithTheirName) {
  EXPECT_EQ(rejectReason<robot_state_t>([](auto& m) { m.q[3] = kNaN; }), "non-finite q[3]");
  EXPECT_EQ(rejectReason<robot_state_t>([](auto& m) { m.qd[0] = kInf; }), "non-finite qd[0]");
  EXPECT_EQ(rejectReason<robot_state_t>([](auto& m) { m.ee_pose_task[6] = -kInf; }), "non-finite ee_pose_task[6]");
  EXPECT_EQ(rejectReason<robot_command_t>([](auto& m) { m.v_ref[10] = kNaN; }), "non-finite v_ref[10]");
  EXPECT_EQ(rejectReason<wrench_estimate_t>([](auto& m) { m.force[1] = kInf; }), "non-finite force[1]");
  EXPECT_EQ(rejectReason<wrench_estimate_t>([](auto& m) { m.residual_norm = kNaN; }), "non-finite residual_norm");
  EXPECT_EQ(rejectReason<ft_sensor_t>([](auto& m) { m.torque[2] = kNaN; }), "non-finite torque[2]");
  EXPECT_EQ(rejectReason<ground_truth_t>([](auto& m) { m.ext_force[0] = kNaN; }), "non-finite ext_force[0]");
  EXPECT_EQ(rejectReason<task_status_t>([](auto& m) { m.ee_velocity[2] = kInf; }), "non-finite ee_velocity[2]");
  EXPECT_EQ(rejectReason<controller_mode_t>([](auto& m) { m.max_speed = kNaN; }), "non-finite max_speed");
  EXPECT_EQ(rejectReason<sim_control_t>([](auto& m) { m.payload_kg = kInf; }), "non-finite payload_kg");
  EXPECT_EQ(rejectReason<health_t>([](auto& m) { m.uptime_s = kNaN; }), "non-finite uptime_s");
  EXPECT_EQ(rejectReason<gmm_model_t>([](auto& m) { m.means[1][0] = kNaN; }), "non-finite mean");
  EXPECT_EQ(rejectReason<gmm_model_t>([](auto& m) { m.covariances[0][3] = kInf; }), "non-finite covariance");
}

TEST(Validate, RangesAndStructureRejected) {
  EXPECT_FALSE(rejectReason<robot_state_t>([](auto& m) { m.tau_limit[2] = 0; }).empty());
  EXPECT_FALSE(rejectReason<robot_state_t>([](auto& m) { m.utime = -1; }).empty());
  EXPECT_FALSE(rejectReason<robot_command_t>([](auto& m) { m.mode = 99; }).empty());
  EXPECT_FALSE(rejectReason<sim_control_t>([](auto& m) { m.payload_kg = 9; }).empty());
  EXPECT_NE(rejectReason<gmm_model_t>([](auto& m) { m.priors = {0.5, 0.6}; }).find("priors sum"), std::string::npos);
  EXPECT_NE(rejectReason<gmm_model_t>([](auto& m) {
              m.covariances[1] = {1, 0, 0, -1};
            }).find("positive definite"),
            std::string::npos);
  EXPECT_NE(rejectReason<gmm_model_t>([](auto& m) {
              m.covariances[0] = {1, 0.5, 0.1, 1};
            }).find("symmetric"),
            std::string::npos);
  EXPECT_FALSE(rejectReason<gmm_model_t>([](auto& m) { m.outputs = {5}; }).empty());
}

TEST(Validate, GoalRejectsNonFiniteAndBadCovariance) {
  EXPECT_TRUE(decode<goal_t>(encode(sample<goal_t>())).ok);
  EXPECT_NE(rejectReason<goal_t>([](auto& m) { m.position[1] = kNaN; }).find("position[1]"), std::string::npos);
  EXPECT_NE(rejectReason<goal_t>([](auto& m) { m.covariance[1] = 1e-3; }).find("symmetric"), std::string::npos);
  EXPECT_NE(rejectReason<goal_t>([](auto& m) { m.covariance[0] = -1e-4; }).find("semi-definite"), std::string::npos);
  EXPECT_NE(rejectReason<goal_t>([](auto& m) { m.seq = -1; }).find("seq"), std::string::npos);
  // A move-goal control needs a finite position; other actions do not read it.
  EXPECT_NE(rejectReason<sim_control_t>([](auto& m) {
              m.action = sim_control_t::ACTION_MOVE_GOAL;
              m.goal_position[0] = kInf;
            }).find("goal_position"),
            std::string::npos);
  sim_control_t move = sample<sim_control_t>();
  move.action = sim_control_t::ACTION_MOVE_GOAL;
  EXPECT_TRUE(decode<sim_control_t>(encode(move)).ok);
}

// --- The limits of this test run themselves ----------------------------------------------------------------------

TEST(Limits, AddressSpaceLimitIsActive) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "no RLIMIT_AS under AddressSanitizer";
#else
  rlimit lim{};
  ASSERT_EQ(getrlimit(RLIMIT_AS, &lim), 0);
  EXPECT_LE(lim.rlim_cur, kAddressSpaceLimit);
  void* volatile p = std::malloc(size_t(2) << 30);  // 2 GB: must fail, or the limit proves nothing
  EXPECT_EQ(p, nullptr);
  std::free(p);
#endif
}

}  // namespace
}  // namespace cocarry::test
