// cocarry-viewer's library without a bus or a transport: the generated schemas and JSON encoders, the Foxglove
// protocol pieces, the drop-oldest queue, the hub's fan-out (a blocked client stalls nobody), the URDF frames
// against the model's FK, the scene.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include "cocarry/generated/lcm_json.hpp"
#include "cocarry/processes/viewer/client_queue.hpp"
#include "cocarry/processes/viewer/foxglove.hpp"
#include "cocarry/processes/viewer/hub.hpp"
#include "cocarry/processes/viewer/robot_frames.hpp"
#include "cocarry/processes/viewer/scene.hpp"
#include "cocarry/processes/viewer/viewer_core.hpp"

using namespace cocarry;
using namespace cocarry::viewer;
using nlohmann::json;

namespace {
const RobotModel& model() {
  static const RobotModel m = RobotModel::load(defaultUrdfPath());
  return m;
}
}  // namespace

TEST(ViewerSchemas, EveryLcmTypeHasASchemaWithEveryField) {
  ASSERT_GE(gen::types().size(), 11u);
  for (const auto& t : gen::types()) {
    const json s = json::parse(t.schema);
    EXPECT_EQ(s["type"], "object") << t.name;
    EXPECT_EQ(s["title"], std::string("cocarry.") + t.name);
    EXPECT_TRUE(s["properties"].contains("utime")) << t.name;
    EXPECT_EQ(s["required"].size(), s["properties"].size()) << t.name;
  }
  const json st = json::parse(gen::types()[0].schema);  // any: parsed above; robot_state_t in detail:
  for (const auto& t : gen::types()) {
    if (std::string(t.name) != "robot_state_t") continue;
    const json s = json::parse(t.schema);
    EXPECT_EQ(s["properties"]["q"]["type"], "array");
    EXPECT_EQ(s["properties"]["q"]["minItems"], 11);
    EXPECT_EQ(s["properties"]["q"]["items"]["type"], "number");
    EXPECT_EQ(s["properties"]["saturated"]["items"]["type"], "boolean");
    EXPECT_EQ(s["properties"]["plant_mode"]["type"], "integer");
    EXPECT_NE(s["properties"]["q"]["description"].get<std::string>().find("[rad]"), std::string::npos);
  }
  (void)st;
}

TEST(ViewerSchemas, ToJsonIsExactAndMatchesTheSchema) {
  cocarry::robot_state_t m{};
  m.utime = 123456789;
  m.seq = 42;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3, 3);
  for (double& v : m.q) v = u(rng);
  m.saturated[2] = 1;
  m.plant_mode = 2;
  const json j = json::parse(gen::toJson(m).dump());  // through text, as a client gets it
  EXPECT_EQ(j["utime"], 123456789);
  for (int i = 0; i < 11; ++i) EXPECT_EQ(j["q"][i].get<double>(), m.q[i]) << "round trip must be exact";
  EXPECT_EQ(j["saturated"][2], true);
  EXPECT_EQ(j["saturated"][1], false);
  EXPECT_EQ(j["plant_mode"], 2);
  // Variable-size and 2-D arrays (gmm_model_t): sizes follow the count fields.
  cocarry::gmm_model_t g{};
  g.dim = 2;
  g.num_components = 3;
  g.cov_size = 4;
  g.dim_names = {"x", "y"};
  g.dim_units = {"m", "m"};
  g.priors = {0.2, 0.3, 0.5};
  g.means.assign(3, std::vector<double>{1.0, 2.0});
  g.covariances.assign(3, std::vector<double>{1, 0, 0, 1});
  g.norm_offset = {0, 0};
  g.norm_scale = {1, 1};
  const json gj = gen::toJson(g);
  EXPECT_EQ(gj["means"].size(), 3u);
  EXPECT_EQ(gj["means"][2].size(), 2u);
  EXPECT_EQ(gj["covariances"][1][3], 1.0);
  EXPECT_EQ(gj["dim_names"][1], "y");
}

TEST(ViewerChannels, AvailableChannelsAreThoseWithATypeAndGoalFollowsItsLcmFile) {
  const auto av = availableChannelSpecs();
  std::vector<std::string> names;
  for (const auto& c : av) names.push_back(c.name);
  for (const char* want :
       {"STATE", "GROUND_TRUTH", "WRENCH_ESTIMATE", "FT_SENSOR", "TASK_STATUS", "FAULT", "HEALTH", "GMM_MODEL"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
#ifdef COCARRY_VIEWER_HAVE_GOAL_T
  EXPECT_NE(std::find(names.begin(), names.end(), "GOAL"), names.end());
#else
  EXPECT_EQ(std::find(names.begin(), names.end(), "GOAL"), names.end());
#endif
}

TEST(Foxglove, MessageDataFrameLayoutIsLittleEndian) {
  const std::string f = messageDataFrame(0x01020304u, 0x1122334455667788ULL, "{}");
  ASSERT_EQ(f.size(), 15u);
  EXPECT_EQ(static_cast<uint8_t>(f[0]), 0x01);
  EXPECT_EQ(static_cast<uint8_t>(f[1]), 0x04);
  EXPECT_EQ(static_cast<uint8_t>(f[4]), 0x01);
  EXPECT_EQ(static_cast<uint8_t>(f[5]), 0x88);
  EXPECT_EQ(static_cast<uint8_t>(f[12]), 0x11);
  EXPECT_EQ(f.substr(13), "{}");
}

TEST(Foxglove, ClientMessagesAreParsedOrRefusedWithAReason) {
  auto r = parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":3}]})");
  ASSERT_EQ(r.kind, ClientRequest::Subscribe);
  EXPECT_EQ(r.subscribe[0], std::make_pair(7u, 3u));
  r = parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[7]})");
  ASSERT_EQ(r.kind, ClientRequest::Unsubscribe);
  for (const char* bad : {"", "not json", "[1,2]", "{}", R"({"op":5})", R"({"op":"advertise","channels":[]})",
                          R"({"op":"subscribe"})", R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
                          R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})",
                          R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})",
                          R"({"op":"unsubscribe","subscriptionIds":["a"]})", "{\"op\":\"subscribe\",\xff}"}) {
    const auto e = parseClientMessage(bad);
    EXPECT_EQ(e.kind, ClientRequest::Error) << bad;
    EXPECT_FALSE(e.error.empty()) << bad;
  }
}

TEST(Foxglove, SubscriptionsRefuseUnknownChannelsAndDuplicates) {
  std::map<uint32_t, ChannelInfo> ch = {{1, ChannelInfo{1, "A", "", ""}}, {2, ChannelInfo{2, "B", "", ""}}};
  Subscriptions s;
  EXPECT_TRUE(
      s.apply(parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})"), ch).empty());
  EXPECT_EQ(s.subscriptionFor(1), 1);
  EXPECT_EQ(s.apply(parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2}]})"), ch).size(),
            1u);
  EXPECT_EQ(s.apply(parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":2,"channelId":1}]})"), ch).size(),
            1u);
  EXPECT_EQ(s.apply(parseClientMessage(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":99}]})"), ch).size(),
            1u);
  EXPECT_TRUE(s.apply(parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[1]})"), ch).empty());
  EXPECT_EQ(s.subscriptionFor(1), -1);
  EXPECT_EQ(s.apply(parseClientMessage(R"({"op":"unsubscribe","subscriptionIds":[1]})"), ch).size(), 1u);
}

TEST(DropOldestQueue, KeepsTheNewestAndCountsDrops) {
  DropOldestQueue<int> q(3);
  EXPECT_TRUE(q.push(1));
  q.push(2);
  q.push(3);
  EXPECT_FALSE(q.push(4));  // 1 dropped
  EXPECT_FALSE(q.push(5));  // 2 dropped
  EXPECT_EQ(q.dropped(), 2);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(*q.pop(std::chrono::milliseconds(0)), 3);
  EXPECT_EQ(*q.pop(std::chrono::milliseconds(0)), 4);
  EXPECT_EQ(*q.pop(std::chrono::milliseconds(0)), 5);
  EXPECT_FALSE(q.pop(std::chrono::milliseconds(0)).has_value());
  q.close();
  EXPECT_FALSE(q.push(6));
}

namespace {
/// A client transport that records frames; optionally blocks every write until released (a client that never reads).
struct FakeClient {
  std::mutex m;
  std::vector<Frame> frames;
  std::atomic<bool> block{false}, fail{false};
  Hub::Writer writer() {
    return [this](const Frame& f) {
      while (block.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (fail.load()) return false;
      std::lock_guard<std::mutex> lk(m);
      frames.push_back(f);
      return true;
    };
  }
  size_t binaryCount() {
    std::lock_guard<std::mutex> lk(m);
    return std::count_if(frames.begin(), frames.end(), [](const Frame& f) { return f.binary; });
  }
  std::vector<json> texts() {
    std::lock_guard<std::mutex> lk(m);
    std::vector<json> v;
    for (const auto& f : frames)
      if (!f.binary) v.push_back(json::parse(f.data));
    return v;
  }
};
bool waitFor(const std::function<bool()>& p, int ms = 3000) {
  for (int i = 0; i < ms; ++i) {
    if (p()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return p();
}
}  // namespace

TEST(Hub, GreetsSubscribesAndAnswersBadRequestsWithStatus) {
  Hub hub;
  const uint32_t a = hub.addChannel("STATE", "cocarry.robot_state_t", "{}");
  FakeClient c;
  const int64_t id = hub.connect(c.writer());
  ASSERT_GE(id, 0);
  ASSERT_TRUE(waitFor([&] { return c.texts().size() >= 2; }));
  EXPECT_EQ(c.texts()[0]["op"], "serverInfo");
  EXPECT_EQ(c.texts()[1]["op"], "advertise");
  EXPECT_EQ(c.texts()[1]["channels"][0]["topic"], "STATE");
  EXPECT_FALSE(hub.wanted(a));
  hub.publish(a, 1, "{}");  // nobody subscribes: nothing sent
  hub.onText(id, R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":)" + std::to_string(a) + "}]}");
  EXPECT_TRUE(hub.wanted(a));
  hub.publish(a, 2, R"({"x":1})");
  ASSERT_TRUE(waitFor([&] { return c.binaryCount() == 1; }));
  hub.onText(id, "garbage");
  hub.onText(id, R"({"op":"getParameters","parameterNames":[]})");
  hub.onBinary(id, 10);
  ASSERT_TRUE(waitFor([&] { return c.texts().size() == 5; }));
  for (size_t i = 2; i < 5; ++i) EXPECT_EQ(c.texts()[i]["op"], "status");
  EXPECT_EQ(hub.stats().bad_requests, 3);
  hub.disconnect(id);
  EXPECT_FALSE(hub.wanted(a));
}

TEST(Hub, ABlockedClientStallsNeitherThePublisherNorOthersAndLosesItsOldest) {
  HubOptions o;
  o.queue_frames = 16;
  Hub hub(o);
  const uint32_t a = hub.addChannel("STATE", "s", "{}");
  FakeClient slow, fast;
  const int64_t s = hub.connect(slow.writer());
  const int64_t f = hub.connect(fast.writer());
  const std::string sub = R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" + std::to_string(a) + "}]}";
  hub.onText(s, sub);
  hub.onText(f, sub);
  ASSERT_TRUE(waitFor([&] { return slow.texts().size() >= 2; }));
  slow.block = true;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    hub.publish(a, static_cast<uint64_t>(i), "{}");
    if (i % 100 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // let the fast sender keep up
  }
  // The publisher came back (it never blocks on a client); the fast client got the newest frame while the slow
  // one was still stuck in its first write.
  auto lastStamp = [](FakeClient& fc) {
    std::lock_guard<std::mutex> lk(fc.m);
    uint64_t t = 0;
    for (auto it = fc.frames.rbegin(); it != fc.frames.rend(); ++it)
      if (it->binary) {
        for (int i = 0; i < 8; ++i) t |= static_cast<uint64_t>(static_cast<uint8_t>(it->data[5 + i])) << (8 * i);
        return t;
      }
    return t;
  };
  ASSERT_TRUE(waitFor([&] { return fast.binaryCount() > 0 && lastStamp(fast) == static_cast<uint64_t>(n - 1); }));
  EXPECT_EQ(slow.binaryCount(), 0u);
  slow.block = false;
  ASSERT_TRUE(waitFor([&] { return slow.binaryCount() > 0; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The slow one: at most its queue plus the frame in its writer, and the newest one among them.
  EXPECT_LE(slow.binaryCount(), o.queue_frames + 1);
  EXPECT_EQ(lastStamp(slow), static_cast<uint64_t>(n - 1));
  // The slow client lost all but its queue's worth (and the one in its writer).
  EXPECT_GE(hub.stats().frames_dropped, n - static_cast<int64_t>(o.queue_frames) - 1);
}

TEST(Hub, AFailedWriterDropsTheClientAndTooManyClientsAreRefused) {
  HubOptions o;
  o.max_clients = 2;
  Hub hub(o);
  const uint32_t a = hub.addChannel("X", "s", "{}");
  FakeClient bad, ok, third;
  const int64_t b = hub.connect(bad.writer());
  hub.connect(ok.writer());
  bool closed = false;
  EXPECT_EQ(hub.connect(third.writer(), [&] { closed = true; }), -1);
  EXPECT_TRUE(closed);
  ASSERT_FALSE(third.texts().empty());
  EXPECT_EQ(third.texts()[0]["op"], "status");
  EXPECT_EQ(hub.stats().refused_clients, 1);
  bad.fail = true;
  hub.onText(b, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" + std::to_string(a) + "}]}");
  hub.publish(a, 1, "{}");
  EXPECT_TRUE(waitFor([&] { return hub.stats().dropped_clients == 1; }));
}

TEST(RobotFrames, ComposedLinkPosesEqualTheModelsFk) {
  const RobotFrames rf(defaultUrdfPath(), model());
  const WmmKinematics k(model());
  EXPECT_EQ(rf.root(), "platform_link");
  EXPECT_EQ(rf.links().size(), 17u);  // every <link> of the URDF
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    Vector11d q;
    for (int i = 0; i < 11; ++i) q[i] = u(rng);
    const PlatformPose p{u(rng), u(rng), u(rng)};
    const auto w = rf.worldPoses(p, q);
    const Eigen::Isometry3d f = k.flangeWorld(p, q.tail<7>());
    const Eigen::Isometry3d g = w.at(model().frames.flange_link);
    // Two double-precision evaluations of the same chain: round-off only (1e-9 m, 1e-9 rad).
    EXPECT_LT((g.translation() - f.translation()).norm(), 1e-9);
    EXPECT_LT(Eigen::AngleAxisd(g.rotation().transpose() * f.rotation()).angle(), 1e-9);
    EXPECT_LT((w.at("platform_link").translation() - Eigen::Vector3d(p.x, p.y, 0)).norm(), 1e-12);
  }
  // A wheel turns about its axis: its frame rotates, its origin stays.
  Vector11d q = Vector11d::Zero();
  q[0] = 1.0;
  const auto w0 = rf.worldPoses(PlatformPose{}, Vector11d::Zero());
  const auto w1 = rf.worldPoses(PlatformPose{}, q);
  EXPECT_LT((w0.at("wheel_fl_link").translation() - w1.at("wheel_fl_link").translation()).norm(), 1e-12);
  EXPECT_NEAR(
      Eigen::AngleAxisd(w0.at("wheel_fl_link").rotation().transpose() * w1.at("wheel_fl_link").rotation()).angle(), 1.0,
      1e-12);
}

TEST(RobotFrames, FrameTransformJsonCarriesParentChildAndUnitQuaternion) {
  const RobotFrames rf(defaultUrdfPath(), model());
  const auto ts = rf.transforms(PlatformPose{1, 2, 0.5}, Vector11d::Zero());
  ASSERT_EQ(ts.size(), rf.links().size());
  const json j = frameTransformJson(ts[0], 2500000);
  EXPECT_EQ(j["parent_frame_id"], "world");
  EXPECT_EQ(j["child_frame_id"], "platform_link");
  EXPECT_EQ(j["timestamp"]["sec"], 2);
  EXPECT_EQ(j["timestamp"]["nsec"], 500000000);
  EXPECT_DOUBLE_EQ(j["translation"]["x"].get<double>(), 1.0);
  const double n = std::hypot(std::hypot(j["rotation"]["x"].get<double>(), j["rotation"]["y"].get<double>()),
                              std::hypot(j["rotation"]["z"].get<double>(), j["rotation"]["w"].get<double>()));
  EXPECT_NEAR(n, 1.0, 1e-12);
  EXPECT_NEAR(j["rotation"]["z"].get<double>(), std::sin(0.25), 1e-12);
}

TEST(Scene, ArrowsPointAlongTheForceWithLengthByScale) {
  const Eigen::Vector3d d(0.3, -0.4, 1.2);
  EXPECT_LT((xTo(d) * Eigen::Vector3d::UnitX() - d.normalized()).norm(), 1e-12);
  EXPECT_LT((xTo(-Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitX()).norm(), 1e-12);
  SceneOptions o;
  SceneBuilder b(o);
  SceneInputs in;
  in.state = json{{"ee_pose_task", {0.64, -0.025, 0.33, 1, 0, 0, 0}}};
  in.wrench = json{{"force", {0, 0, -10.0}}};
  in.task_status = json{{"support_force", 12.0}, {"stage", 1}, {"stage_target", {0.64, -0.025, 0.49}}};
  const json s = b.sceneUpdate(in, 1000);
  const json* forces = nullptr;
  const json* goal = nullptr;
  for (const auto& e : s["entities"]) {
    if (e["id"] == "forces") forces = &e;
    if (e["id"] == "goal") goal = &e;
  }
  ASSERT_TRUE(forces && goal);
  ASSERT_EQ((*forces)["arrows"].size(), 2u);
  const json& a = (*forces)["arrows"][0];
  EXPECT_NEAR(a["shaft_length"].get<double>() + a["head_length"].get<double>(), 10.0 * o.force_scale_m_per_n, 1e-12);
  EXPECT_NEAR(a["pose"]["position"]["z"].get<double>(), 0.33, 1e-12);
  ASSERT_EQ((*goal)["spheres"].size(), 1u);
  EXPECT_NEAR((*goal)["spheres"][0]["pose"]["position"]["z"].get<double>(), 0.49, 1e-12);
}

TEST(Scene, ObjectPartnerAndCarryEllipses) {
  SceneOptions o;
  SceneBuilder b(o);
  SceneInputs in;
  in.ground_truth = json{{"object_pose", {1.0, 0.0, 0.3, 1, 0, 0, 0}}, {"user_force", {0, 0, 5.0}}};
  // A carry model with one component of standard deviations 0.2 (x) and 0.1 (y).
  in.models.push_back(json{{"stage", 2},
                           {"dim", 4},
                           {"dim_names", {"x", "y", "dx", "dy"}},
                           {"means", {{0.5, -0.5, 0, 0}}},
                           {"covariances", {{0.04, 0, 0, 0, 0, 0.01, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}}},
                           {"target", {0.9, -1.35, 0.3}}});
  const json s = b.sceneUpdate(in, 0);
  std::map<std::string, json> e;
  for (const auto& x : s["entities"]) e[x["id"]] = x;
  ASSERT_EQ(e["object"]["cubes"].size(), 1u);
  EXPECT_EQ(e["object"]["cubes"][0]["size"]["x"], o.object_size.x());
  // The partner's hand is at the far end: +length/2 along the object's x.
  const json& line = e["partner"]["lines"][0]["points"][1];
  EXPECT_NEAR(line["x"].get<double>(), 1.0 + 0.5 * o.object_size.x(), 1e-12);
  ASSERT_EQ(e["gmm"]["lines"].size(), 1u);
  double max_dx = 0, max_dy = 0;
  for (const auto& p : e["gmm"]["lines"][0]["points"]) {
    max_dx = std::max(max_dx, std::abs(p["x"].get<double>() - 0.5));
    max_dy = std::max(max_dy, std::abs(p["y"].get<double>() + 0.5));
    EXPECT_NEAR(p["z"].get<double>(), o.floor_z + 0.002, 1e-12);
  }
  EXPECT_NEAR(max_dx, o.ellipse_sigma * 0.2, 1e-9);  // the ellipse reaches sigma * std on its axes (n = 48: exact)
  EXPECT_NEAR(max_dy, o.ellipse_sigma * 0.1, 1e-3);  // sampled every 7.5 deg: cos(7.5 deg) off the minor axis at most
}

TEST(Scene, PathsStartAgainWhenThePlantRestarts) {
  SceneOptions o;
  o.path_min_step_m = 0.01;
  SceneBuilder b(o);
  for (int i = 0; i < 100; ++i) b.addPathPoint(i, Eigen::Vector3d(0.001 * i, 0, 0));  // 0.1 m in 1 mm steps
  ASSERT_EQ(b.paths().size(), 1u);
  EXPECT_EQ(b.paths()[0].size(), 10u);  // one point per 10 mm
  b.addPathPoint(0, Eigen::Vector3d(5, 5, 0));
  EXPECT_EQ(b.paths().size(), 2u);
}

TEST(ViewerCore, ForwardsOnlyWhatIsSubscribedAtTheCappedRateAndDerivesFrames) {
  const RobotFrames rf(defaultUrdfPath(), model());
  Hub hub;
  ViewerOptions vo;
  vo.stream_max_rate_hz = 100;  // 10 ms
  vo.derived_rate_hz = 50;
  ViewerCore core(hub, rf, vo);
  FakeClient c;
  const int64_t id = hub.connect(c.writer());
  const int state = core.specOf("STATE");
  ASSERT_GE(state, 0);
  const int64_t ch = hub.channelId("STATE");
  const uint32_t tf = core.frameChannel("end_effector_link");
  hub.onText(id, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" + std::to_string(ch) +
                     R"(},{"id":2,"channelId":)" + std::to_string(tf) + "}]}");
  cocarry::robot_state_t s{};
  for (int i = 0; i < 100; ++i) {  // 100 states at 1 kHz: 0.1 s
    s.seq = i;
    s.utime = 1000 * i;
    core.onMessage(static_cast<size_t>(state), s, 1000000 + 1000 * i, 0);
    core.tick(1000000 + 1000 * i, 0);
  }
  // 100 Hz of STATE over 0.1 s = 10; 50 Hz of the flange frame = 5.
  ASSERT_TRUE(waitFor([&] { return c.binaryCount() >= 15; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(c.binaryCount(), 15u);
}
