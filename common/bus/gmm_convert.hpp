#pragma once
// GmmModel (learning library) <-> gmm_model_t (LCM). Exact both ways for every field the message carries.
#include <cocarry/gmm_model_t.hpp>

#include "cocarry/learning/gmm.hpp"

namespace cocarry::bus {

gmm_model_t toMessage(const learning::GmmModel& m, int64_t utime);
/// Throws learning::ModelError if the message does not describe a valid model (also validated by the Inbox).
learning::GmmModel fromMessage(const gmm_model_t& msg);

}  // namespace cocarry::bus
