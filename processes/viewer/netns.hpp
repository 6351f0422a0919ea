#pragma once
// Reaching the page from the host although the bus lives in a private network namespace: cocarry-viewer opens its
// listening socket first, in the namespace it was started in (the host's), then joins the bus's namespace with
// setns(2) before it opens the bus. A socket stays in the namespace it was created in, so the page is served on the
// host's 127.0.0.1 while LCM's multicast runs in the private namespace. setns changes the calling thread only: the
// web server's threads, all started before, stay on the host; the bus is opened by the calling (main) thread.
#include <string>

namespace cocarry::viewer {

/// Joins the network namespace of `path` (e.g. /proc/PID/ns/net, or a file of `ip netns`). When wait_s > 0, first
/// waits up to wait_s for `path` to name a namespace other than this thread's (a process that is about to unshare
/// its own, like cocarry-netns's exec chain). Throws LaunchError with the reason (no such file, not permitted:
/// needs CAP_SYS_ADMIN, timed out).
void joinNetns(const std::string& path, double wait_s);

}  // namespace cocarry::viewer
