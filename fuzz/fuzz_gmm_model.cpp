// Fuzz target: GMM model ingestion as the controller does it (processes/controller onModel): guarded decode of a
// gmm_model_t, bus::fromMessage (-> learning::GmmModel::validate), then a ReproductionPolicy built with it in its
// stage next to two valid models of the other stages, started and stepped along the stage's path.
// Invariants: only learning::ModelError (or InputError) is thrown, and a policy that was built returns finite
// outputs for finite, in-range inputs (a model that passed every check must never make the controller output NaN).
#include <cmath>
#include <cstdint>

#include "cocarry/bus/gmm_convert.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/control/reproduction.hpp"
#include "fault_messages.hpp"
#include "fuzz_common.hpp"

using namespace cocarry;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  gmm_model_t msg;
  std::string why;
  bool decode_error = false;
  if (!bus::guardedDecode<gmm_model_t>(data, size, msg, why, decode_error)) return 0;
  learning::GmmModel model;
  try {
    model = bus::fromMessage(msg);
  } catch (const learning::ModelError&) {
    return 0;
  }
  StageModels stages;
  try {
    stages.lift = bus::fromMessage(faults::stageModel(gmm_model_t::STAGE_LIFT, 1));
    stages.carry = bus::fromMessage(faults::stageModel(gmm_model_t::STAGE_CARRY, 1));
    stages.lower = bus::fromMessage(faults::stageModel(gmm_model_t::STAGE_LOWER, 1));
  } catch (const learning::ModelError& e) {
    COCARRY_FUZZ_CHECK(false, e.what());  // the reference models must be valid
  }
  const int idx = msg.stage - 1;
  (idx == 0 ? stages.lift : idx == 1 ? stages.carry : stages.lower) = model;
  ReproductionParams params;
  std::unique_ptr<ReproductionPolicy> policy;
  try {
    policy = std::make_unique<ReproductionPolicy>(stages, params);
  } catch (const InputError&) {  // learning::ModelError is an InputError
    return 0;
  }
  // Walk the policy through the stages along a path from the model's start to its target and around its means.
  PolicyInput in;
  in.x = Eigen::Vector3d(model.start.x(), model.start.y(), model.start.z());
  if (!in.x.allFinite() || in.x.norm() > 100) in.x = Eigen::Vector3d(0.64, -0.02, 0.33);
  policy->start(in);
  Eigen::Vector3d target = model.target;
  if (!target.allFinite() || target.norm() > 100) target = Eigen::Vector3d(1.5, -1.4, 0.5);
  for (int i = 0; i < 64; ++i) {
    in.t = i * 0.25;
    const double a = i / 63.0;
    in.x = (1 - a) * in.x + a * target;
    in.xdot = Eigen::Vector3d(0.01, -0.01, 0.0);
    in.force = Eigen::Vector3d(0, 0, -5);
    const PolicyOutput out = policy->update(in);
    COCARRY_FUZZ_CHECK(out.xdot_ff.allFinite() && out.force_offset.allFinite(),
                       "a validated model made the reproduction policy output a non-finite value");
  }
  return 0;
}
