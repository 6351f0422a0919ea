#pragma once
// cocarry-viewer on the bus: one guarded Inbox per served channel (the generated type list decides which exist),
// each message handed to the ViewerCore; the derived channels and HEALTH at their deadlines.
#include <memory>
#include <vector>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/processes/viewer/viewer_core.hpp"

namespace cocarry::viewer {

class ViewerNode : public bus::Node {
 public:
  ViewerNode(bus::Bus& bus, bus::ProcessMonitor& monitor, ViewerCore& core);
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;

 private:
  struct Holder {
    virtual ~Holder() = default;
  };
  template <class T>
  struct TypedHolder : Holder {
    std::unique_ptr<bus::Inbox<T>> inbox;
  };
  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  ViewerCore& core_;
  std::vector<std::unique_ptr<Holder>> inboxes_;
};

}  // namespace cocarry::viewer
