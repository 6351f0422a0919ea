// The learner's log loader on LCM logs written here from synthetic demonstrations: intact, truncated in the middle
// of an event, with a corrupted sync word, of another robot, empty, not a log; and the learner end to end.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "cocarry/bus/bus.hpp"
#include "cocarry/learning/model_io.hpp"
#include "cocarry/lfd/segmentation.hpp"
#include "cocarry/processes/learner/learner.hpp"
#include "cocarry/processes/learner/log_loader.hpp"
#include "cocarry/processes/logger/csv_export.hpp"
#include "synthetic.hpp"

using namespace cocarry;
using namespace cocarry::lfd;

namespace {

std::string tmpPath(const std::string& name) {
  return std::string(COCARRY_TEST_TMPDIR) + "/" + name;
}

struct Written {
  std::string path;
  std::vector<long> event_end;  // file offset after each event
  test::SynthDemo synth;
};

// Writes a demonstration log: STATE (q = the paper's q0, qd = pinv(J(q0)) [v; 0] so J qd reproduces the synthetic
// flange velocity exactly, ee_pose_task = the synthetic position), DEMO_HANDLE_FT, WRENCH_ESTIMATE and one channel
// the learner does not know. `duration_s` > 0 cuts the demonstration short.
Written writeLog(const std::string& name, std::uint64_t seed, const std::string& prefix = "", double duration_s = 0,
                 bool with_demo = true) {
  Written w;
  w.path = tmpPath(name);
  test::SynthOptions so;
  so.seed = seed;
  w.synth = test::makeDemo(so);
  const RobotModel model = RobotModel::load(defaultUrdfPath());
  WmmKinematics kin(model);
  Vector11d q = Vector11d::Zero();
  const double deg = M_PI / 180.0;
  q.tail<7>() << 0, 44 * deg, 0, 101 * deg, 0, -55 * deg, 0;
  WmmState ws;
  kin.compute(PlatformPose{}, q.tail<7>(), ws);
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(ws.jacobian);
  lcm::LogFile log(w.path, "w");
  EXPECT_TRUE(log.good());
  const auto put = [&](const std::string& channel, const auto& msg, int64_t ts) {
    std::vector<uint8_t> buf = bus::encode(msg);  // LogEvent::data is void*
    lcm::LogEvent e;
    e.eventnum = 0;
    e.timestamp = ts;
    e.channel = channel;
    e.datalen = static_cast<int32_t>(buf.size());
    e.data = buf.data();
    log.writeEvent(&e);
    w.event_end.push_back(ftell(log.getFilePtr()));
  };
  int64_t seq = 0;
  for (const DemoSample& s : w.synth.demo.samples) {
    if (duration_s > 0 && s.t > duration_s) break;
    const int64_t ut = 1000000 + static_cast<int64_t>(std::llround(s.t * 1e6));
    robot_state_t m{};
    m.utime = ut;
    m.seq = seq;
    m.last_command_seq = -1;
    Vector6d v6 = Vector6d::Zero();
    v6.head<3>() = s.xdot;
    const Eigen::VectorXd qd = cod.solve(v6);
    for (int i = 0; i < 11; ++i) {
      m.q[i] = q[i];
      m.qd[i] = qd[i];
    }
    for (int i = 0; i < 7; ++i) m.tau_limit[i] = 40;
    m.plant_mode = robot_state_t::PLANT_LOCKSTEP;
    m.ee_pose_task[0] = s.x.x();
    m.ee_pose_task[1] = s.x.y();
    m.ee_pose_task[2] = s.x.z();
    m.ee_pose_task[3] = 1;
    put(prefix + "STATE", m, ut);
    if (with_demo) {
      ft_sensor_t f{};
      f.utime = ut;
      f.seq = seq;
      f.sensor_id = ft_sensor_t::SENSOR_DEMO_HANDLE;
      for (int i = 0; i < 3; ++i) f.force[i] = s.f_demo[i];
      f.force_noise_std = 0.05;
      put(prefix + "DEMO_HANDLE_FT", f, ut + 10);
    }
    if (seq % 10 == 0) {
      wrench_estimate_t we{};
      we.utime = ut;
      we.state_seq = seq;
      for (int i = 0; i < 3; ++i) we.force[i] = s.f_ext[i];
      we.valid = true;
      put(prefix + "WRENCH_ESTIMATE", we, ut + 20);
      ft_sensor_t other{};
      other.utime = ut;
      put(prefix + "SOMETHING_ELSE", other, ut + 30);
    }
    ++seq;
  }
  return w;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

learner::LogLoader makeLoader(VelocitySource v = VelocitySource::Jacobian, const std::string& prefix = "") {
  learner::LoadOptions o;
  o.assemble.velocity = v;
  o.channel_prefix = prefix;
  return learner::LogLoader(RobotModel::load(defaultUrdfPath()), o);
}

// A shared full-length log (writing it takes a moment).
const Written& fullLog() {
  static const Written w = writeLog("demo_full.lcmlog", 11);
  return w;
}

}  // namespace

TEST(LogLoader, ReadsTheWholeLogAndTheJacobianVelocity) {
  const Written& w = fullLog();
  auto loader = makeLoader();
  const learner::LogLoadResult r = loader.load(w.path);
  EXPECT_EQ(r.events, static_cast<int64_t>(w.event_end.size()));
  EXPECT_TRUE(r.damage.empty());
  EXPECT_EQ(r.rejected, 0);
  ASSERT_EQ(r.demo.samples.size(), w.synth.demo.samples.size());
  EXPECT_EQ(r.other_channels.at("SOMETHING_ELSE"), static_cast<int64_t>(w.synth.demo.samples.size() + 9) / 10);
  EXPECT_TRUE(r.demo.has_f_ext);
  double max_dv = 0, max_df = 0;
  for (size_t i = 0; i < r.demo.samples.size(); ++i) {
    max_dv = std::max(max_dv, (r.demo.samples[i].xdot - w.synth.demo.samples[i].xdot).cwiseAbs().maxCoeff());
    max_df = std::max(max_df, (r.demo.samples[i].f_demo - w.synth.demo.samples[i].f_demo).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_dv, 1e-9);
  EXPECT_EQ(max_df, 0.0);
  EXPECT_DOUBLE_EQ(r.demo.samples.front().t, 0.0);
  const Segments s = segmentDemonstration(r.demo);
  EXPECT_NEAR(s.carry[0], w.synth.carry[0], 0.3);
  EXPECT_NEAR(s.lower[1], w.synth.lower[1], 0.3);
  std::printf("[ log loader ] %lld events, %.1f MB read and decoded in %.2f s\n", static_cast<long long>(r.events),
              static_cast<double>(r.file_size) / 1e6, r.read_time_s);
}

TEST(LogLoader, FiniteDifferenceVelocityOption) {
  auto loader = makeLoader(VelocitySource::FiniteDifference);
  const learner::LogLoadResult r = loader.load(fullLog().path);
  double err = 0;
  for (size_t i = 0; i < r.demo.samples.size(); ++i)
    err += (r.demo.samples[i].xdot - fullLog().synth.demo.samples[i].xdot).norm();
  err /= static_cast<double>(r.demo.samples.size());
  // Position noise 0.1 mm over a 10 ms baseline: ~14 mm/s per axis; synthetic velocity noise 2 mm/s.
  EXPECT_LT(err, 0.03);
  validateSegments(segmentDemonstration(r.demo), "fd");
}

TEST(LogLoader, TruncatedInTheMiddleOfAnEvent) {
  const Written w = writeLog("demo_trunc.lcmlog", 12, "", 3.0);
  const size_t keep = w.event_end.size() / 2;
  std::filesystem::resize_file(w.path, static_cast<uintmax_t>(w.event_end[keep - 1] + 17));  // inside event `keep`
  auto loader = makeLoader();
  const learner::LogLoadResult r = loader.load(w.path);
  EXPECT_EQ(r.events, static_cast<int64_t>(keep));
  ASSERT_EQ(r.damage.size(), 1u);
  EXPECT_NE(r.damage[0].find(w.path + ": truncated after " + std::to_string(keep) + " events (byte offset " +
                             std::to_string(w.event_end[keep - 1])),
            std::string::npos)
      << r.damage[0];
  EXPECT_NE(r.damage[0].find("using the " + std::to_string(keep) + " intact events"), std::string::npos);
  EXPECT_GT(r.demo.samples.size(), 0u);
}

TEST(LogLoader, TruncatedInsideAHeader) {
  const Written w = writeLog("demo_trunc_header.lcmlog", 13, "", 1.0);
  std::filesystem::resize_file(w.path, static_cast<uintmax_t>(w.event_end[99] + 2));
  auto loader = makeLoader();
  const learner::LogLoadResult r = loader.load(w.path);
  EXPECT_EQ(r.events, 100);
  ASSERT_EQ(r.damage.size(), 1u);
  EXPECT_NE(r.damage[0].find("truncated after 100 events"), std::string::npos) << r.damage[0];
}

TEST(LogLoader, CorruptedSyncWordInTheMiddle) {
  const Written w = writeLog("demo_corrupt.lcmlog", 14, "", 3.0);
  const size_t bad = w.event_end.size() / 2;  // event index whose sync word is overwritten
  {
    std::fstream f(w.path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(w.event_end[bad - 1]);
    f.write("\0\0\0\0", 4);
  }
  auto loader = makeLoader();
  const learner::LogLoadResult r = loader.load(w.path);
  ASSERT_EQ(r.damage.size(), 1u);
  EXPECT_NE(r.damage[0].find(w.path + ": corrupted after"), std::string::npos) << r.damage[0];
  EXPECT_NE(r.damage[0].find("byte offset " + std::to_string(w.event_end[bad - 1])), std::string::npos) << r.damage[0];
  EXPECT_NE(r.damage[0].find("resynchronised at byte " + std::to_string(w.event_end[bad])), std::string::npos)
      << r.damage[0];
  // The corrupted event alone is lost (LCM's own reader would also drop the intact event before it).
  EXPECT_EQ(r.events, static_cast<int64_t>(w.event_end.size()) - 1);
  std::printf("[ log loader ] %s\n", r.damage[0].c_str());
}

TEST(LogLoader, LogOfAnotherRobotIsNoDemonstration) {
  const Written w = writeLog("other_robot.lcmlog", 15, "WMM2_", 0.5);
  auto loader = makeLoader();
  const std::string e = errorOf([&] { loader.load(w.path); });
  EXPECT_NE(e.find(w.path + ": no demonstration in it"), std::string::npos) << e;
  EXPECT_NE(e.find("WMM2_STATE"), std::string::npos) << e;
  // With its prefix it loads.
  auto loader2 = makeLoader(VelocitySource::Jacobian, "WMM2_");
  EXPECT_GT(loader2.load(w.path).demo.samples.size(), 400u);
}

TEST(LogLoader, StatesWithoutDemonstratorIsNoDemonstration) {
  const Written w = writeLog("no_demo.lcmlog", 16, "", 0.5, false);
  auto loader = makeLoader();
  const std::string e = errorOf([&] { loader.load(w.path); });
  EXPECT_NE(e.find("no demonstration in it: no DEMO_HANDLE_FT"), std::string::npos) << e;
}

TEST(LogLoader, EmptyFileAndNotALogAndMissingFile) {
  const std::string empty = tmpPath("empty.lcmlog");
  { std::ofstream(empty).flush(); }
  auto loader = makeLoader();
  EXPECT_NE(errorOf([&] { loader.load(empty); }).find(empty + ": empty file"), std::string::npos);
  const std::string junk = tmpPath("junk.lcmlog");
  {
    std::ofstream f(junk);
    for (int i = 0; i < 1000; ++i) f << "not an lcm log ";
  }
  EXPECT_NE(errorOf([&] { loader.load(junk); }).find(junk + ": not an LCM log"), std::string::npos);
  EXPECT_NE(errorOf([&] { loader.load(tmpPath("missing.lcmlog")); }).find("cannot open"), std::string::npos);
}

TEST(LogLoader, ExpandsFoldersSorted) {
  const std::string dir = tmpPath("expand_dir");
  std::filesystem::create_directories(dir);
  for (const char* n : {"b.lcmlog", "a.lcmlog", "c.txt"}) std::ofstream(dir + "/" + n) << "x";
  const auto p = learner::expandLogPaths({dir});
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(std::filesystem::path(p[0]).filename(), "a.lcmlog");
  EXPECT_NE(errorOf([&] { learner::expandLogPaths({tmpPath("nope")}); }).find("no such file"), std::string::npos);
}

TEST(Learner, EndToEndOnLogsWithSkipBadAndManualSegments) {
  const std::string dir = tmpPath("e2e_logs");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::vector<Written> logs;
  for (int i = 0; i < 3; ++i) logs.push_back(writeLog("e2e_logs/demo_" + std::to_string(i) + ".lcmlog", 20 + i));
  { std::ofstream(dir + "/zz_empty.lcmlog").flush(); }
  learner::LearnerOptions o;
  o.logs = {dir};
  o.urdf = defaultUrdfPath();
  o.out_dir = tmpPath("e2e_out");
  o.train.version = 1234;
  o.train.sample_rate_hz = 50;
  o.train.k_lift = o.train.k_lower = 5;
  o.train.k_carry = 6;
  std::ostringstream log;
  // Without --skip-bad the empty file is fatal, naming it.
  EXPECT_NE(errorOf([&] { learner::runLearner(o, log); }).find("zz_empty.lcmlog: empty file"), std::string::npos);
  o.skip_bad = true;
  EXPECT_EQ(learner::runLearner(o, log), 0);
  EXPECT_NE(log.str().find("warning: skipping"), std::string::npos);
  const learner::StageModelSet m = learner::loadModelSet(o.out_dir);
  EXPECT_EQ(m.carry.version, 1234);
  EXPECT_EQ(m.lift.num_demonstrations, 3);
  // The written segments.csv feeds back as manual segments; edit one entry and check it is used.
  auto segs = loadManualSegments(o.out_dir + "/segments.csv");
  ASSERT_EQ(segs.size(), 3u);
  segs.at("demo_1.lcmlog").carry[1] -= 1.0;
  std::vector<std::pair<std::string, Segments>> rows(segs.begin(), segs.end());
  const std::string manual = tmpPath("e2e_manual.csv");
  writeSegmentsCsv(manual, rows);
  o.segments_file = manual;
  o.out_dir = tmpPath("e2e_out2");
  std::ostringstream log2;
  EXPECT_EQ(learner::runLearner(o, log2), 0);
  EXPECT_NE(log2.str().find("manual ("), std::string::npos) << log2.str();
  // A bad model file is a clear error naming it.
  std::ofstream(o.out_dir + "/carry.json") << "{\"format\": \"cocarry-gmm\"}";
  const std::string e = errorOf([&] { learner::loadModelSet(o.out_dir); });
  EXPECT_NE(e.find("carry.json"), std::string::npos) << e;
}

// Not a test: writes 12 full-length demonstration logs (seeds 100..111) into $COCARRY_LFD_BENCH_DIR for timing the
// learner end to end: test_processes --gtest_also_run_disabled_tests --gtest_filter='*WriteBenchLogs'.
TEST(LogLoader, DISABLED_WriteBenchLogs) {
  const char* dir = std::getenv("COCARRY_LFD_BENCH_DIR");
  if (!dir) GTEST_SKIP() << "set COCARRY_LFD_BENCH_DIR";
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 12; ++i) {
    const Written w = writeLog("bench_tmp.lcmlog", 100 + static_cast<std::uint64_t>(i));
    char name[64];
    std::snprintf(name, sizeof name, "/demo_%02d.lcmlog", i);
    std::filesystem::rename(w.path, std::string(dir) + name);
  }
}

// cocarry-run's export of a log's channels (logger::exportCsvs): one pass gives the same CSV files as one export per
// channel, and the .npy beside each holds exactly the CSV's values (what tools/plots/csvload.py then loads instead).
namespace {
std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST(ExportCsvs, OnePassMatchesOneExportPerChannelAndTheNpyHoldsTheCsvValues) {
  static const Written w = writeLog("demo_export.lcmlog", 21);
  const bus::Channels ch;
  std::vector<logger::ExportOptions> opts;
  for (const std::string& c : {ch.state, ch.demo_handle_ft, ch.wrench_estimate}) {
    logger::ExportOptions o;
    o.log_path = w.path;
    o.channel = c;
    o.csv_path = tmpPath("export_" + c + ".csv");
    o.npy_path = tmpPath("export_" + c + ".npy");
    opts.push_back(o);
  }
  const auto results = logger::exportCsvs(opts);
  ASSERT_EQ(results.size(), opts.size());
  for (size_t i = 0; i < opts.size(); ++i) {
    SCOPED_TRACE(opts[i].channel);
    logger::ExportOptions single = opts[i];
    single.csv_path = tmpPath("single_" + opts[i].channel + ".csv");
    single.npy_path.clear();
    const auto r1 = logger::exportCsv(single);
    EXPECT_EQ(r1.rows, results[i].rows);
    EXPECT_GT(r1.rows, 100);
    EXPECT_EQ(readAll(single.csv_path), readAll(opts[i].csv_path)) << "one pass wrote another CSV";
    // The CSV parsed (strtod, as numpy does) against the .npy, bit for bit.
    std::ifstream csv(opts[i].csv_path);
    std::string line;
    std::getline(csv, line);
    const size_t cols = static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1;
    // The .npy names the CSV's columns, and holds its rows.
    const logger::NpyTable t = logger::readNpyTable(opts[i].npy_path);
    std::string names = t.columns.front();
    for (size_t c = 1; c < t.columns.size(); ++c) names += "," + t.columns[c];
    EXPECT_EQ(names, line);
    ASSERT_EQ(t.columns.size(), cols);
    ASSERT_EQ(t.rows, r1.rows);
    const std::string npy = readAll(opts[i].npy_path);
    EXPECT_EQ(npy.substr(0, 6), "\x93NUMPY");
    const size_t header = 10 + (static_cast<unsigned char>(npy[8]) | static_cast<unsigned char>(npy[9]) << 8);
    EXPECT_EQ(header % 64, 0u) << "NumPy aligns the data to 64 bytes";
    ASSERT_EQ(npy.size(), header + static_cast<size_t>(r1.rows) * cols * 8);
    const double* v = t.values.data();
    size_t k = 0;
    while (std::getline(csv, line)) {
      const char* p = line.c_str();
      for (size_t c = 0; c < cols; ++c) {
        char* end = nullptr;
        const double x = std::strtod(p, &end);
        ASSERT_EQ(std::memcmp(&x, &v[k], sizeof x), 0) << "row " << k / cols << " column " << c;
        ++k;
        p = *end == ',' ? end + 1 : end;
      }
    }
    EXPECT_EQ(k, static_cast<size_t>(r1.rows) * cols);
  }
}

// Without a CSV path the export writes the .npy alone, the same table as with one; with neither it refuses, and a
// file that is not an export's .npy is an error naming it.
TEST(ExportCsvs, TheNpyAloneIsTheSameTableAndBadNpyFilesAreErrors) {
  static const Written w = writeLog("demo_export_npy.lcmlog", 22);
  logger::ExportOptions both, alone;
  both.log_path = alone.log_path = w.path;
  both.channel = alone.channel = bus::Channels().state;
  both.csv_path = tmpPath("both_STATE.csv");
  both.npy_path = tmpPath("both_STATE.npy");
  alone.npy_path = tmpPath("alone_STATE.npy");
  const auto rb = logger::exportCsv(both);
  const auto ra = logger::exportCsv(alone);
  EXPECT_EQ(ra.rows, rb.rows);
  EXPECT_EQ(readAll(alone.npy_path), readAll(both.npy_path));
  const logger::NpyTable t = logger::readNpyTable(alone.npy_path);
  std::ifstream csv(both.csv_path);
  std::string line;
  std::getline(csv, line);
  std::getline(csv, line);
  EXPECT_EQ(t.values[t.column("log_utime_us")], std::stod(line.substr(0, line.find(','))));
  EXPECT_THROW(t.column("no_such_column"), InputError);

  logger::ExportOptions none = alone;
  none.npy_path.clear();
  EXPECT_THROW(logger::exportCsv(none), InputError);
  EXPECT_THROW(logger::readNpyTable(tmpPath("missing.npy")), InputError);
  std::string bytes = readAll(alone.npy_path);
  std::ofstream(tmpPath("short.npy"), std::ios::binary) << bytes.substr(0, bytes.size() - 8);
  EXPECT_THROW(logger::readNpyTable(tmpPath("short.npy")), InputError) << "a truncated body";
  std::ofstream(tmpPath("text.npy"), std::ios::binary) << "log_utime_us,seq\n1,2\n";
  EXPECT_THROW(logger::readNpyTable(tmpPath("text.npy")), InputError) << "not a .npy";
}
