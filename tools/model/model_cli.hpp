#pragma once
// cocarry-model's subcommands as functions returning JSON (unit-tested without the CLI).
#include <nlohmann/json.hpp>
#include <string>

#include "cocarry/model/robot_model.hpp"

namespace cocarry::tools {

/// Parses "--q" text: 11 comma-separated values (wheel angles FL FR RL RR, arm q1..q7), radians or degrees.
/// Throws InputError naming the problem (count, non-number).
Vector11d parseQ(const std::string& text, bool degrees);

nlohmann::json fk(const RobotModel& m, const Vector11d& q);
nlohmann::json jacobian(const RobotModel& m, const Vector11d& q);
nlohmann::json gravity(const RobotModel& m, const Vector11d& q, double payload_kg);
nlohmann::json capability(const RobotModel& m, const Vector11d& q, double payload_kg);

}  // namespace cocarry::tools
