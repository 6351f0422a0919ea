#pragma once
// A partner suite (cocarry-run --partner SUITE): the partner behaviours to reproduce against, each a named case
// with the scenario partner: block it runs with (sim/src/people.hpp PartnerBehaviour), and the payloads to run
// them at. config/partner_suite.yaml is the default suite and documents the format:
//   payloads_kg: [1]
//   cases:
//     - name: stop_carry
//       partner: [{kind: stop, stage: carry, at_s: 15, duration_s: 3}]
// A case's partner may be one behaviour (a map) or a list. Unknown keys, bad values and duplicate names throw
// InputError naming the file and the key.
#include <string>
#include <vector>

#include "cocarry/sim/people.hpp"

namespace cocarry::pipeline {

struct PartnerCase {
  std::string name;  // [A-Za-z0-9_-]+: names its log, CSV and figure files
  std::vector<sim::PartnerBehaviour> behaviours;
};

struct PartnerSuite {
  std::string source;               // the file
  std::vector<double> payloads_kg;  // empty: the run's first payload
  std::vector<PartnerCase> cases;
};

/// config/partner_suite.yaml of this source tree.
std::string defaultPartnerSuitePath();
/// "default" is defaultPartnerSuitePath().
PartnerSuite loadPartnerSuite(const std::string& path);
PartnerSuite parsePartnerSuite(const std::string& yaml_text, const std::string& source);

}  // namespace cocarry::pipeline
