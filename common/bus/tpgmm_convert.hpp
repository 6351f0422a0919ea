#pragma once
// TpGmmModel (learning library) <-> tpgmm_model_t (LCM): the task-parameterised carry, [x, y, dx, dy] in two frames
// (start, goal), at most tpgmm_model_t::MAX_COMPONENTS components. Exact both ways for every field the message
// carries (dim_names / dim_units are implied: x, y, dx, dy in m, m, m/s, m/s).
#include <cocarry/tpgmm_model_t.hpp>

#include "cocarry/learning/tpgmm.hpp"

namespace cocarry::bus {

/// Throws ModelError if the model is not a planar carry the message can carry (dims, frames, K, stage) or invalid.
tpgmm_model_t toMessage(const learning::TpGmmModel& m, int64_t utime);
/// Throws ModelError naming the field if the message does not describe a valid model (also validated by the Inbox).
learning::TpGmmModel fromMessage(const tpgmm_model_t& msg);

}  // namespace cocarry::bus
