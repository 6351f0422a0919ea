#include "cocarry/processes/viewer/viewer_node.hpp"

#include <algorithm>

namespace cocarry::viewer {

ViewerNode::ViewerNode(bus::Bus& bus, bus::ProcessMonitor& monitor, ViewerCore& core)
    : bus_(bus), monitor_(monitor), core_(core) {
  for (size_t i = 0; i < core_.specs().size(); ++i) {
    const ChannelSpec& s = core_.specs()[i];
    gen::visitType(s.type, [&](auto* tag) {
      using T = std::remove_pointer_t<decltype(tag)>;
      auto h = std::make_unique<TypedHolder<T>>();
      bus::InboxOptions o;
      // Stream channels: the latest only (a viewer wants the newest state, never a backlog); the others (health of
      // every process, faults, models) are rare and each one matters.
      o.queue_capacity = s.stream ? 1 : 256;
      h->inbox = std::make_unique<bus::Inbox<T>>(bus_, monitor_, core_.busChannel(i), o, [this, i](const T& m) {
        core_.onMessage(i, m, bus_.clock().monotonicUs(), static_cast<uint64_t>(bus_.clock().wallUs()) * 1000ULL);
      });
      inboxes_.push_back(std::move(h));
    });
  }
}

void ViewerNode::start(int64_t now_us) {
  onTime(now_us);
}

void ViewerNode::onTime(int64_t now_us) {
  core_.tick(now_us, static_cast<uint64_t>(bus_.clock().wallUs()) * 1000ULL);
  monitor_.tick();
}

int64_t ViewerNode::deadlineUs() const {
  return std::min(core_.nextDueUs(), monitor_.nextHealthUs());
}

}  // namespace cocarry::viewer
