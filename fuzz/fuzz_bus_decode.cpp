// Fuzz target: the guarded decode path (bus::guardedDecode = wire check -> decode in try -> validation) of every
// message type, on the same bytes. Invariants: no crash, no exception escapes, no large allocation (libFuzzer's
// -malloc_limit_mb), and a message the guard accepts re-encodes to exactly the input bytes and validates again.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/inbox.hpp"
#include "fault_messages.hpp"
#include "fuzz_common.hpp"

using namespace cocarry;

namespace {
template <class T>
void one(const uint8_t* data, size_t size) {
  T m;
  std::string why;
  bool decode_error = false;
  const bool ok = bus::guardedDecode<T>(data, size, m, why, decode_error);
  if (!ok) {
    COCARRY_FUZZ_CHECK(!why.empty(), "a rejection without a reason");
    return;
  }
  COCARRY_FUZZ_CHECK(!decode_error, "accepted with decode_error set");
  const std::vector<uint8_t> again = faults::encode(m);
  COCARRY_FUZZ_CHECK(again.size() == size && std::equal(again.begin(), again.end(), data),
                     "an accepted message does not re-encode to its bytes");
  std::string why2;
  COCARRY_FUZZ_CHECK(bus::validate<T>(m, why2), "an accepted message fails validation the second time");
  if constexpr (std::is_same_v<T, robot_state_t>) {
    const RobotStateData s = bus::fromMessage(m);
    COCARRY_FUZZ_CHECK(s.q.allFinite() && s.qd.allFinite() && s.tau_limit.minCoeff() > 0, "state conversion");
  }
  if constexpr (std::is_same_v<T, wrench_estimate_t>) {
    COCARRY_FUZZ_CHECK(bus::wrenchFromMessage(m).allFinite(), "wrench conversion");
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  one<robot_state_t>(data, size);
  one<robot_command_t>(data, size);
  one<wrench_estimate_t>(data, size);
  one<ft_sensor_t>(data, size);
  one<ground_truth_t>(data, size);
  one<gmm_model_t>(data, size);
  one<task_status_t>(data, size);
  one<fault_t>(data, size);
  one<health_t>(data, size);
  one<controller_mode_t>(data, size);
  one<sim_control_t>(data, size);
  return 0;
}
