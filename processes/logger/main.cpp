// cocarry-logger: record LCM channels to a log file (lcm-logger's format) and export a channel to CSV through
// the guarded decode path. Exit codes: 0 ok, 1 internal/bus error, 2 bad input (options, files, channel).
#include <CLI/CLI.hpp>
#include <csignal>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/logger/csv_export.hpp"
#include "cocarry/processes/logger/multicast_source.hpp"
#include "cocarry/processes/logger/record_node.hpp"
#include "cocarry/processes/logger/recorder.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/parse.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::logger;

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) {
  g_stop = 1;
}

struct RecordArgs {
  std::string out, url, prefix;
  RecorderOptions rec;
  RecordTiming timing;
  int64_t recv_buf_bytes = kRecvBufBytes;  // Debian's default net.core.rmem_max; more needs that sysctl raised
  MulticastSourceOptions source;
  bool lcm_receive = false;  // udpm/mpudpm through liblcm's receive thread instead of the sockets read directly
  bool force = false, allow_network = false;
};

int runRecord(const RecordArgs& a) {
  const std::string path = resolveOutPath(a.out, a.force);
  bus::BusOptions bo;
  bo.url = bus::withRecvBuffer(bus::resolveUrl(bus::BusOptions{a.url, a.allow_network, a.prefix}, nullptr),
                               a.recv_buf_bytes);
  bo.allow_network = a.allow_network;
  bo.channel_prefix = a.prefix;
  bus::Bus bus(bo);
  bus::ProcessMonitor monitor(bus, "cocarry-logger");
  // udpm/mpudpm: the multicast sockets read directly, in batches (opened first: they queue from now on); other
  // providers (tcpq, memq) through LCM.
  const std::optional<MulticastEndpoint> ep = a.lcm_receive ? std::nullopt : multicastEndpoint(bus.url());
  std::unique_ptr<MulticastSource> source;
  if (ep) source = std::make_unique<MulticastSource>(*ep, a.source);
  Recorder rec(bus, monitor, path, a.rec, ep ? Recorder::Source::kExternal : Recorder::Source::kSubscription);

  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::cout << path << std::endl;  // the log's path, for scripts
  std::cerr << "cocarry-logger: recording channels /" << a.rec.channels << "/ on " << bus.url() << " to " << path
            << std::endl;
  if (source)
    std::cerr << "cocarry-logger: reading " << source->sockets() << " socket(s) of " << ep->group << ":" << ep->port
              << " directly, batches of " << a.timing.batch_s * 1e3 << " ms, kernel receive buffer "
              << source->kernelRecvBufBytes() << " bytes per socket" << std::endl;
  RecordNode node(monitor, rec, a.timing);
  if (source) {
    runBatched(
        node, rec, *source, bus.clock(), [] { return g_stop != 0; }, a.timing);
  } else {
    bus::RunLoop loop(bus, node);
    while (!node.finished()) {
      if (g_stop) node.requestStop();
      loop.iterate();
    }
  }
  const double secs = node.elapsedUs() * 1e-6;
  const int64_t udp_drops = ownUdpDrops();
  std::cerr << "cocarry-logger: " << rec.totalEvents() << " events, " << rec.totalBytes() << " bytes in " << std::fixed
            << std::setprecision(2) << secs << " s to " << path << std::endl;
  for (const auto& [ch, c] : rec.counts())
    std::cerr << "  " << std::left << std::setw(24) << ch << " " << c.events << " events, " << c.bytes << " bytes"
              << std::endl;
  if (source && (source->counts().bad > 0 || source->counts().incomplete_dropped > 0))
    std::cerr << "  datagrams not LCM's: " << source->counts().bad
              << ", fragmented messages never completed: " << source->counts().incomplete_dropped << std::endl;
  if (source)
    std::cerr << "  fullest socket receive buffer at a drain: " << std::setprecision(1) << 100 * source->peakFill()
              << " % of " << source->kernelRecvBufBytes() << " bytes" << std::endl;
  if (udp_drops >= 0)
    std::cerr << "  datagrams dropped by the kernel on this logger's sockets (receive buffer full): " << udp_drops
              << std::endl;
  if (rec.writeErrors() > 0) {
    std::cerr << "cocarry-logger: " << rec.writeErrors() << " events could not be written (disk full?)" << std::endl;
    return 1;
  }
  return 0;
}

int runExport(const ExportOptions& o) {
  const ExportResult r = exportCsv(o);
  std::string to = o.csv_path;
  if (!o.npy_path.empty()) to += (to.empty() ? "" : " and ") + o.npy_path;
  std::cerr << "cocarry-logger: " << o.channel << " (" << r.type << "): " << r.rows << " rows to " << to << ", "
            << r.rejected << " events rejected";
  if (r.corrupt_records) std::cerr << ", " << r.corrupt_records << " corrupt log records skipped";
  std::cerr << std::endl;
  for (const auto& [why, n] : r.reasons) std::cerr << "  rejected " << n << "x: " << why << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-logger: record LCM channels to a log (lcm-logger format) / export a channel to CSV"};
  app.require_subcommand(1);

  RecordArgs ra;
  auto* rec = app.add_subcommand("record", "Record channels to a new LCM log file");
  rec->add_option("--out", ra.out, "Directory (a new timestamped file per run) or file path")->required();
  rec->add_option("--channels", ra.rec.channels, "POSIX regex of channels to record (whole name)")
      ->capture_default_str();
  rec->add_option("--duration", ra.timing.duration_s, "Stop after this many seconds (0: until SIGINT/SIGTERM)")
      ->capture_default_str();
  rec->add_option(
         "--queue", ra.rec.queue_capacity,
         "LCM subscription queue capacity, when receiving through liblcm (tcpq, memq, --lcm-receive) [messages]")
      ->capture_default_str();
  rec->add_option("--recv-buf", ra.recv_buf_bytes, "UDP receive buffer [bytes] (added to a udpm:// URL)")
      ->capture_default_str();
  rec->add_option("--flush-period", ra.timing.flush_s, "Flush the file at this period [s]")->capture_default_str();
  rec->add_option("--drain", ra.timing.drain_s, "On stop, keep recording until this long without a message [s]")
      ->capture_default_str();
  rec->add_option("--max-drain", ra.timing.max_drain_s, "On stop, drain for at most this long [s]")
      ->capture_default_str();
  rec->add_option("--batch", ra.timing.batch_s,
                  "udpm/mpudpm: once a datagram is queued, wait this long and take all queued at once [s]")
      ->capture_default_str();
  rec->add_option("--max-fill", ra.timing.max_fill,
                  "Halve the batch interval when a drain finds a receive buffer fuller than this [0..1]")
      ->capture_default_str();
  rec->add_option("--reorder", ra.source.reorder_us,
                  "udpm/mpudpm: write a message once this long past its receive stamp, so sockets and CPUs merge in "
                  "stamp order [us]")
      ->capture_default_str();
  rec->add_option("--batch-datagrams", ra.source.batch_datagrams, "Datagrams per recvmmsg call")->capture_default_str();
  rec->add_option("--max-partial", ra.source.max_partial_messages,
                  "Fragmented messages reassembled at once (the oldest is dropped beyond)")
      ->capture_default_str();
  rec->add_option("--max-partial-bytes", ra.source.max_partial_bytes,
                  "Bytes all fragmented messages being reassembled may hold (the oldest are dropped for a new one; a "
                  "message declaring more is refused) [bytes]")
      ->capture_default_str();
  rec->add_option("--max-block", ra.timing.max_block_s,
                  "udpm/mpudpm: longest wait for a datagram, so a stop request is seen within it [s]")
      ->capture_default_str();
  rec->add_option("--write-buffer", ra.rec.write_buffer_bytes, "The log file's write buffer [bytes] (0: stdio's)")
      ->capture_default_str();
  rec->add_flag("--lcm-receive", ra.lcm_receive,
                "udpm/mpudpm: receive through LCM's receive thread (a message at a time) instead of the sockets");
  rec->add_option("--url", ra.url, "LCM URL (default $LCM_DEFAULT_URL, else udpm ttl=0)");
  rec->add_option("--prefix", ra.prefix, "Channel prefix (for this process's HEALTH)");
  rec->add_flag("--allow-network", ra.allow_network, "Allow an LCM URL with ttl > 0");
  rec->add_flag("--force", ra.force, "Overwrite --out if it is an existing file");

  ExportOptions eo;
  auto* exp = app.add_subcommand("export", "Decode one channel of a log to CSV (guarded decode; bad events counted)");
  exp->add_option("--log", eo.log_path, "LCM log file")->required();
  exp->add_option("--channel", eo.channel, "Channel to export")->required();
  exp->add_option("--csv", eo.csv_path, "Output CSV");
  exp->add_option("--npy", eo.npy_path,
                  "Output .npy: a structured array, one float64 field per CSV column under its name (at least one of "
                  "--csv and --npy)");
  exp->add_option("--type", eo.type, "Message type (default: from the channel suffix, else the type hash)");
  exp->add_option("--max-event-bytes", eo.limits.max_event_bytes, "Larger log records are treated as corrupt")
      ->capture_default_str();

  CLI11_PARSE(app, argc, argv);
  try {
    if (rec->parsed()) return runRecord(ra);
    return runExport(eo);
  } catch (const std::exception& e) {
    std::cerr << "cocarry-logger: " << e.what() << std::endl;
    return exitCodeFor(e);
  }
}
