#include "cocarry/tools/pipeline/process_runner.hpp"

#include <unistd.h>

#include <stdexcept>

namespace cocarry::pipeline {

launch::ExitStatus runToEnd(const std::string& name, const std::vector<std::string>& argv,
                            const std::function<bool()>& interrupted) {
  launch::ProcessGroup g;  // its destructor stops the child if we leave early
  g.start(g.add(name, argv));
  for (;;) {
    const std::vector<launch::ExitEvent> ended = g.poll();
    if (!ended.empty()) return ended.back().status;
    if (interrupted()) throw std::runtime_error("interrupted");
    usleep(20000);
  }
}

std::string describeArgv(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

}  // namespace cocarry::pipeline
