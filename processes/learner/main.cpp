// cocarry-learner: trains the lift / carry / lower models from demonstration logs (or live demonstrations) and
// ships them to the controller on GMM_MODEL. Exit status: 0 ok, 1 any error (kExitFailure).
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/processes/learner/learner.hpp"
#include "cocarry/util/parse.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{
      "cocarry-learner: learns the co-carrying task (lift / carry / lower) from demonstrations.\n"
      "  offline:   cocarry-learner --logs DIR_OR_FILES... --out DIR [--publish]\n"
      "  live:      cocarry-learner --live --live-demos N --out DIR [--publish]\n"
      "  ship only: cocarry-learner --models DIR [--publish-for-s S]"};
  learner::LearnerOptions o;
  o.urdf = defaultUrdfPath();
  o.out_dir = "learner-out";
  std::string velocity = o.load.assemble.velocity == lfd::VelocitySource::FiniteDifference ? "fd" : "jacobian",
              bic_range;
  int64_t version = -1;
  bus::addBusOptions(app, o.bus);
  bus::addConfigOption(app);
  app.add_option("--logs", o.logs, "demonstration logs: *.lcmlog files or folders (every *.lcmlog inside, sorted)");
  app.add_option("--segments", o.segments_file,
                 "manual segments CSV (" + std::string(lfd::kSegmentsHeader) +
                     "; source = log basename); overrides "
                     "the automatic segmentation for the sources it lists")
      ->check(CLI::ExistingFile);
  app.add_option("--out", o.out_dir, "output folder: lift.json carry.json lower.json training_report.json segments.csv")
      ->capture_default_str();
  app.add_option("--k-lift", o.train.k_lift, "GMM components, lift")->capture_default_str();
  app.add_option("--k-carry", o.train.k_carry, "GMM components, carry")->capture_default_str();
  app.add_option("--k-lower", o.train.k_lower, "GMM components, lower")->capture_default_str();
  app.add_flag("--tp-carry", o.tp_carry,
               "also fit the carry as a TP-GMM (frames: start, goal) from demonstrations to several goals: "
               "carry_tp.json, published on TPGMM_MODEL; with --models: also publish the folder's carry_tp.json");
  app.add_option("--k-tp", o.tp.k, "TP-GMM components, carry (--tp-carry)")->capture_default_str();
  app.add_option("--tp-sample-rate-hz", o.tp.sample_rate_hz, "TP carry training data rate [Hz]")->capture_default_str();
  app.add_flag("--bic", o.train.use_bic, "choose K per stage by BIC (see --bic-range)");
  app.add_option("--bic-range", bic_range,
                 "K range for --bic, KMIN:KMAX (default " + std::to_string(o.train.bic_k_min) + ":" +
                     std::to_string(o.train.bic_k_max) + ")");
  app.add_option("--seed", o.train.seed, "GMM fitting seed")->capture_default_str();
  app.add_option("--restarts", o.train.base.restarts, "EM restarts per fit")->capture_default_str();
  app.add_option("--sample-rate-hz", o.train.sample_rate_hz, "training data rate (the 1 kHz stream is downsampled)")
      ->capture_default_str();
  app.add_option("--min-samples-per-component", o.train.min_samples_per_component,
                 "a stage needs at least this many samples per component")
      ->capture_default_str();
  static std::string impedance = o.train.impedance_form == learning::kImpedancePaper ? "paper" : "biased";
  app.add_option("--impedance", impedance,
                 "impedance form of lifting/lowering: biased (components' mean force as feed-forward; default) or "
                 "paper (eq. 9 as printed: cannot hold a one-signed support force)")
      ->check(CLI::IsMember({"biased", "paper"}))
      ->each([&o](const std::string& v) {
        o.train.impedance_form = v == "paper" ? learning::kImpedancePaper : learning::kImpedanceBiased;
      });
  app.add_flag("!--stiffness-unconstrained", o.train.stiffness_non_negative,
               "allow negative stiffnesses (default: non-negative least squares)");
  app.add_flag("!--no-anomaly-calibration", o.calibrate_anomaly, "ship no partner-monitoring thresholds");
  app.add_flag("!--anomaly-in-sample", o.anomaly.leave_one_out, "calibrate thresholds in-sample (no leave-one-out)");
  app.add_option("--anomaly-margin", o.anomaly.margin, "threshold = margin * largest held-out score")
      ->capture_default_str();
  app.add_option("--anomaly-floor", o.anomaly.threshold_floor, "threshold never below [sigma]")->capture_default_str();
  app.add_option("--anomaly-nll-margin", o.anomaly.nll_margin, "NLL threshold margin [nats/dim]")
      ->capture_default_str();
  app.add_option("--anomaly-support-floor", o.anomaly.scorer.support_floor, "support force accuracy [N]")
      ->capture_default_str();
  app.add_option("--version", version, "model set version (default: wall time [us], newer run = newer version)");
  app.add_option("--velocity", velocity,
                 "flange velocity: jacobian (J(q) qd from the URDF) or fd (finite differences of ee_pose_task)")
      ->check(CLI::IsMember({"jacobian", "fd"}))
      ->capture_default_str();
  app.add_option("--urdf", o.urdf, "robot model (for the Jacobian velocity)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  app.add_flag("--skip-bad", o.skip_bad, "skip (with a warning) a log that is not a usable demonstration");
  app.add_flag("--publish", o.publish, "publish the models on GMM_MODEL (re-published every --republish-s)");
  app.add_option("--republish-s", o.republish_s, "re-publication period [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--publish-for-s", o.publish_for_s,
                 "stop publishing after this long [s] (default: until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--models", o.models_dir, "skip training: publish the models saved in this folder")
      ->check(CLI::ExistingDirectory);
  app.add_flag("--live", o.live, "collect demonstrations from the bus (STATE + DEMO_HANDLE_FT) instead of logs");
  app.add_option("--live-demos", o.live_demos, "number of live demonstrations to collect before training");
  app.add_option("--live-gap-s", o.live_gap_s, "a live demonstration ends when DEMO_HANDLE_FT stops for this long [s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--live-timeout-s", o.live_timeout_s, "give up collecting after this long [s] (default: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--live-recv-buf-bytes", o.live_recv_buf_bytes,
                 "live mode: socket receive buffer to ask for (udpm; capped by net.core.rmem_max) [bytes]")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 30));
  CLI11_PARSE(app, argc, argv);
  try {
    const int modes = (!o.logs.empty()) + o.live + (!o.models_dir.empty());
    if (modes != 1) throw InputError("give exactly one of --logs, --live, --models");
    if (!o.models_dir.empty()) o.publish = true;
    if (o.live && o.live_demos < 1) throw InputError("--live needs --live-demos N (N >= 1)");
    if (!bic_range.empty()) {
      const auto f = splitString(bic_range, ':');
      if (f.size() != 2) throw InputError("--bic-range: expected KMIN:KMAX, got '" + bic_range + "'");
      o.train.bic_k_min = static_cast<int>(parseInt(f[0], "--bic-range KMIN"));
      o.train.bic_k_max = static_cast<int>(parseInt(f[1], "--bic-range KMAX"));
      o.train.use_bic = true;
    }
    o.load.channel_prefix = o.bus.channel_prefix;
    o.load.assemble.velocity = velocity == "fd" ? lfd::VelocitySource::FiniteDifference : lfd::VelocitySource::Jacobian;
    o.train.version = version >= 0 ? version : bus::wallTimeUs();
    o.train.validate();
    o.tp.validate();
    o.anomaly.validate();
    o.segment.validate();
    bus::installStopSignals();
    return learner::runLearner(o, std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "cocarry-learner: error: " << e.what() << std::endl;
    return kExitFailure;
  }
}
