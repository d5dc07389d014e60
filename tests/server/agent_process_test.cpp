// The built sightline-agent as a child process on a replay of scans written
// here with io::save_scan_pcd (a walled corridor, the sensor moving along
// it), ingested by an in-process IngestServer; commands sent over DDS, and
// over REST through the server, are executed and acknowledged.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "../api/dds_test_support.h"
#include "../api/expect_ok.h"
#include "child_process.h"
#include "http_client.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"
#include "sightline/io/point_cloud_io.h"
#include "sightline/server/assigner.h"
#include "sightline/server/http_server.h"
#include "sightline/server/ingest_server.h"
#include "sightline/server/rest_api.h"
#include "test_dir.h"

namespace sightline::server {
namespace {

using api::testing::kWaitLimit;
using api::testing::must;
namespace fs = std::filesystem;

// A corridor 2 m wide and 2.5 m high along +x, open at x = 12 (what the
// sensor at `at` sees within 9 m), sampled every 0.1 m.
void corridor_scan(const core::Vec3& at, std::vector<core::Vec3f>& points) {
  points.clear();
  auto add = [&](double x, double y, double z) {
    if ((core::Vec3(x, y, z) - at).norm() <= 9.0) {
      points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  };
  for (double x = -1.0; x <= 12.0; x += 0.1) {
    for (double t = -1.0; t <= 1.0; t += 0.1) {
      add(x, t, 0.0);  // floor
      add(x, t, 2.5);  // ceiling
    }
    for (double z = 0.0; z <= 2.5; z += 0.1) {
      add(x, -1.0, z);
      add(x, 1.0, z);
    }
  }
  for (double t = -1.0; t <= 1.0; t += 0.1) {
    for (double z = 0.0; z <= 2.5; z += 0.1) add(-1.0, t, z);  // back wall
  }
}

class AgentProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sightline::test::fresh_test_dir("sightline_agentproc_");
    fs::create_directories(dir_ / "scans");
    scope_ = api::testing::unique_scope();
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string log() const {
    std::ifstream in(dir_ / "agent.log");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  IngestOptions ingest_options() const {
    IngestOptions o;
    o.db_path = dir_ / "mission.db";
    o.domain_id = scope_.domain_id;
    o.partition = scope_.partition;
    return o;
  }
  // sightline-agent replaying dir_/scans as fast as it can, logging to agent.log.
  test::ChildProcess start_agent(int id) const {
    return test::ChildProcess(
        SIGHTLINE_AGENT_BIN,
        {"--scans", (dir_ / "scans").string(), "--state-dir", (dir_ / "state").string(), "--id",
         std::to_string(id), "--domain", std::to_string(scope_.domain_id), "--partition",
         scope_.partition, "--rate", "0", "--progress"},
        (dir_ / "agent.log").string());
  }
  // `n` scans 0.5 m apart along the corridor, sensor 0.7 m up.
  void write_scans(int n) {
    std::vector<core::Vec3f> points;
    for (int i = 0; i < n; ++i) {
      const core::Vec3 at(0.5 * i, 0.0, 0.7);
      corridor_scan(at, points);
      const std::vector<core::Vec3f> origins(points.size(), at.cast<float>());
      char name[32];
      std::snprintf(name, sizeof(name), "scan_%06d.pcd", i);
      SIGHTLINE_EXPECT_OK(io::save_scan_pcd(dir_ / "scans" / name, points, origins, at, 0.0));
    }
  }
  fs::path dir_;
  api::ParticipantOptions scope_;
};

TEST_F(AgentProcess, ReplaysScansPublishesStateAndAcknowledgesCommands) {
  write_scans(12);
  auto server = must(IngestServer::start(ingest_options()));
  api::Participant base = must(api::Participant::create(scope_));
  auto commands = must(api::Publication<api::msg::Command>::create(base));
  auto acks = must(api::Subscription<api::msg::CommandAck>::create(base));

  test::ChildProcess agent = start_agent(9);
  ASSERT_TRUE(agent.started());
  // The replay runs the full pipeline per scan: allow it more than one wait.
  ASSERT_TRUE(agent.wait_for_line("done", api::deadline_in(6 * kWaitLimit)).has_value()) << log();

  ASSERT_TRUE(server->wait_for(
      [](const MissionState& s) {
        const auto it = s.agents.find(9);
        if (it == s.agents.end() || !it->second.status || !it->second.latest_pose) return false;
        std::size_t nodes = 0;
        for (const auto& [key, n] : s.topo_nodes) nodes += key.agent == 9 ? 1 : 0;
        return it->second.status->stamp_s >= 1.1 && nodes >= 1 && !s.viewpoints.empty();
      },
      api::deadline_in(kWaitLimit)))
      << log();
  const auto snap = server->snapshot();
  EXPECT_EQ(snap->agents.at(9).kind, storage::AgentKind::kUgv);
  EXPECT_TRUE(snap->agents.at(9).reachable);
  for (const auto& [key, f] : snap->frontiers) EXPECT_EQ(key.owner, 9u);
  // The viewpoints it kept: meshes in the world frame around the replayed
  // path (x 0 .. 5.5 m along the corridor, sensor 0.7 m up).
  for (const auto& [key, v] : snap->viewpoints) {
    EXPECT_EQ(key.agent, 9u);
    EXPECT_GE(v->position.x(), -0.01);
    EXPECT_LE(v->position.x(), 5.51);
    EXPECT_NEAR(v->position.y(), 0.0, 1e-6);
    EXPECT_NEAR(v->position.z(), 0.7, 1e-6);
    ASSERT_GT(v->mesh.triangles.size(), 100u);
    for (const auto& t : v->mesh.triangles) {
      for (const std::int32_t i : t) {
        ASSERT_GE(i, 0);
        ASSERT_LT(static_cast<std::size_t>(i), v->mesh.vertices.size());
      }
    }
    // Inside the corridor: its walls stand at y = -1 and 1.
    for (const auto& p : v->mesh.vertices) {
      EXPECT_LE(std::abs(p.y()), 1.05) << p.transpose();
    }
  }
  // And in the mission database.
  SIGHTLINE_EXPECT_OK(server->store().flush());
  auto stored = server->store().load_mission();
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->viewpoints.size(), snap->viewpoints.size());

  // stop: accepted, then completed.
  api::Command stop;
  stop.command_id = 77;
  stop.target = 9;
  stop.kind = api::CommandKind::kStop;
  SIGHTLINE_EXPECT_OK(commands.publish(stop));
  // Accepted, then completed at once: keep-last-1 per command may leave the
  // completion alone, so wait for it rather than for two samples.
  bool completed = false;
  const auto stop_deadline = api::deadline_in(kWaitLimit);
  while (!completed && std::chrono::steady_clock::now() < stop_deadline) {
    for (const auto& u : api::testing::take_at_least(base, acks, 1)) {
      if (u.value && u.value->command_id == 77 && u.value->state == api::AckState::kCompleted) {
        completed = true;
      }
    }
  }
  EXPECT_TRUE(completed) << log();

  // A frontier it does not have: rejected with a reason.
  api::Command go;
  go.command_id = 78;
  go.target = 9;
  go.kind = api::CommandKind::kGotoFrontier;
  go.frontier = core::FrontierKey{9, 123456};
  SIGHTLINE_EXPECT_OK(commands.publish(go));
  auto got = api::testing::take_at_least(base, acks, 1);
  ASSERT_FALSE(got.empty()) << log();
  ASSERT_TRUE(got.back().value.has_value());
  EXPECT_EQ(got.back().value->command_id, 78u);
  EXPECT_EQ(got.back().value->state, api::AckState::kRejected);
  EXPECT_EQ(got.back().value->reason, "unknown frontier");
  // The server saw the acknowledgements too.
  EXPECT_TRUE(server->wait_for(
      [](const MissionState& s) {
        return s.command_acks.count({9, 78}) == 1;
      },
      api::deadline_in(kWaitLimit)));

  ASSERT_TRUE(agent.signal(SIGTERM));
  EXPECT_EQ(agent.wait_exit(), 0) << log();
}

// Issue 5, agent restart identity: the process counts its boots in its state
// directory, and a restarted one numbers every id from its new boot, so
// nothing it sends overwrites what the first boot sent. The base station
// retires the first boot's frontiers (no one will update or dispose them)
// and keeps its viewpoints, poses and topometric nodes.
TEST_F(AgentProcess, ARestartedAgentNeverReusesAnIdAndRetiresItsOldFrontiers) {
  write_scans(6);
  auto server = must(IngestServer::start(ingest_options()));
  auto frontiers_of_boot = [](const MissionState& s, core::Boot boot) {
    std::vector<core::FrontierKey> keys;
    for (const auto& [key, f] : s.frontiers) {
      if (key.owner == 9 && core::boot_of_id(key.uid) == boot) keys.push_back(key);
    }
    return keys;
  };
  auto nodes_of_boot = [](const MissionState& s, core::Boot boot) {
    std::size_t n = 0;
    for (const auto& [key, node] : s.topo_nodes) {
      n += key.agent == 9 && core::boot_of_id32(key.node_id) == boot ? 1 : 0;
    }
    return n;
  };
  auto run_once = [&](core::Boot boot) {
    test::ChildProcess agent = start_agent(9);
    ASSERT_TRUE(agent.started());
    ASSERT_TRUE(agent.wait_for_line("done", api::deadline_in(6 * kWaitLimit)).has_value()) << log();
    ASSERT_TRUE(server->wait_for(
        [&](const MissionState& s) {
          const auto it = s.agents.find(9);
          return it != s.agents.end() && it->second.status && it->second.status->boot == boot &&
                 it->second.status->stamp_s >= 0.5 && !frontiers_of_boot(s, boot).empty() &&
                 nodes_of_boot(s, boot) >= 1;
        },
        api::deadline_in(kWaitLimit)))
        << log();
    ASSERT_TRUE(agent.signal(SIGTERM));
    EXPECT_EQ(agent.wait_exit(), 0) << log();
  };
  run_once(0);
  const std::vector<core::FrontierKey> first = frontiers_of_boot(*server->snapshot(), 0);
  const std::size_t first_nodes = nodes_of_boot(*server->snapshot(), 0);
  run_once(1);
  EXPECT_NE(log().find("agent 9 boot 1"), std::string::npos) << log();

  const auto snap = server->snapshot();
  EXPECT_TRUE(frontiers_of_boot(*snap, 0).empty()) << "the first boot's frontiers are retired";
  EXPECT_EQ(nodes_of_boot(*snap, 0), first_nodes) << "its map stays";
  std::size_t viewpoints_of_boot0 = 0;
  for (const auto& [key, v] : snap->viewpoints) {
    viewpoints_of_boot0 += core::boot_of_id(key.viewpoint_id) == 0 ? 1 : 0;
  }
  EXPECT_GT(viewpoints_of_boot0, 0u);
  SIGHTLINE_EXPECT_OK(server->store().flush());
  auto stored = server->store().load_mission();
  ASSERT_TRUE(stored.ok()) << stored.error().message;
  std::size_t poses[2] = {0, 0};
  for (const auto& p : stored->poses) {
    ASSERT_LE(core::boot_of_id(p.id), 1u);
    ++poses[core::boot_of_id(p.id)];
  }
  EXPECT_GT(poses[0], 0u);
  EXPECT_GT(poses[1], 0u);
  // The first boot's frontiers are history, removed, not lost.
  for (const core::FrontierKey& key : first) {
    auto history = server->store().frontier_history(key.owner, key.uid);
    ASSERT_TRUE(history.ok()) << history.error().message;
    ASSERT_FALSE(history->empty());
    EXPECT_EQ(history->back().state, storage::FrontierState::kRemoved);
  }
  auto events = server->store().list_events();
  ASSERT_TRUE(events.ok());
  bool restarted = false;
  for (const auto& e : events->events) {
    restarted = restarted || e.message.rfind("agent restarted: boot 0 -> 1", 0) == 0;
  }
  EXPECT_TRUE(restarted);
  std::ifstream counter(dir_ / "state" / "agent-9.boot");
  std::string next;
  counter >> next;
  EXPECT_EQ(next, "2");
}

// Issue 5, pose corrections: a recording's loop closure (corrections.csv)
// reaches the base station as pose corrections, and what is anchored to the
// corrected poses is sent again where it now lies. Agent 10 replays the
// scans agent 9 replays, with a closure after the last one that moves every
// pose by d: at the server, agent 10's poses are corrected, and its frontiers,
// viewpoints and nodes are agent 9's moved by d (the pipeline is
// deterministic, so the uids match).
TEST_F(AgentProcess, ALoopClosureReachesTheServerAndMovesWhatIsAnchored) {
  write_scans(6);
  fs::create_directories(dir_ / "closed");
  for (const auto& e : fs::directory_iterator(dir_ / "scans")) {
    fs::copy_file(e.path(), dir_ / "closed" / e.path().filename());
  }
  const core::Vec3 d(0.0, 0.5, 0.0);
  {
    std::ofstream csv(dir_ / "closed" / "corrections.csv");
    csv << "after_scan,scan,x,y,z,yaw_rad\n";
    for (int i = 0; i < 6; ++i) csv << "5," << i << "," << 0.5 * i << ",0.5,0.7,0\n";
  }
  auto server = must(IngestServer::start(ingest_options()));
  auto replay = [&](const char* scans, int id) {
    test::ChildProcess agent(
        SIGHTLINE_AGENT_BIN,
        {"--scans", (dir_ / scans).string(), "--state-dir", (dir_ / "state").string(), "--id",
         std::to_string(id), "--domain", std::to_string(scope_.domain_id), "--partition",
         scope_.partition, "--rate", "0", "--exit-when-done"},
        (dir_ / "agent.log").string());
    EXPECT_EQ(agent.wait_exit(), 0) << log();
  };
  replay("scans", 9);
  replay("closed", 10);
  EXPECT_NE(log().find("loop closure after scan 5: 6 poses corrected"), std::string::npos) << log();
  ASSERT_TRUE(server->wait_for(
      [&](const MissionState& s) {
        // Everything of agent 10's in its corrected place: its nodes, its
        // latest pose, each frontier and viewpoint against agent 9's twin.
        std::size_t nodes = 0;
        for (const auto& [key, n] : s.topo_nodes) {
          if (key.agent != 10) continue;
          if (std::abs(n.position.y() - 0.5) > 1e-6) return false;
          ++nodes;
        }
        const auto ten = s.agents.find(10);
        if (nodes == 0 || ten == s.agents.end() || !ten->second.latest_pose ||
            std::abs(ten->second.latest_pose->pose.translation().y() - 0.5) > 1e-9) {
          return false;
        }
        std::size_t nine = 0, moved = 0, views = 0;
        for (const auto& [key, f] : s.frontiers) {
          if (key.owner == 9) ++nine;
          if (key.owner != 10) continue;
          const auto twin = s.frontiers.find({9, key.uid});
          if (twin == s.frontiers.end() ||
              (f.gaussian.mean - twin->second.gaussian.mean - d).norm() > 1e-3) {
            return false;
          }
          ++moved;
        }
        for (const auto& [key, v] : s.viewpoints) {
          if (key.agent != 10) continue;
          const auto twin = s.viewpoints.find({9, key.viewpoint_id});
          if (twin == s.viewpoints.end() ||
              (v->position - twin->second->position - d).norm() > 1e-6)
            return false;
          ++views;
        }
        return nine > 0 && moved == nine && views > 0;
      },
      api::deadline_in(kWaitLimit)))
      << log();
  const auto snap = server->snapshot();
  for (const auto& [key, f] : snap->frontiers) {
    if (key.owner != 10) continue;
    const auto twin = snap->frontiers.find({9, key.uid});
    ASSERT_NE(twin, snap->frontiers.end()) << key.uid;
    EXPECT_LT((f.gaussian.mean - twin->second.gaussian.mean - d).norm(), 1e-3)
        << f.gaussian.mean.transpose() << " against " << twin->second.gaussian.mean.transpose();
    EXPECT_GT(f.version, twin->second.version) << "sent again after the closure";
  }
  std::size_t moved_views = 0;
  for (const auto& [key, v] : snap->viewpoints) {
    if (key.agent != 10) continue;
    const auto twin = snap->viewpoints.find({9, key.viewpoint_id});
    ASSERT_NE(twin, snap->viewpoints.end());
    EXPECT_LT((v->position - twin->second->position - d).norm(), 1e-6);
    ASSERT_EQ(v->mesh.vertices.size(), twin->second->mesh.vertices.size());
    EXPECT_LT((v->mesh.vertices.front() - twin->second->mesh.vertices.front() - d).norm(), 1e-3);
    ++moved_views;
  }
  EXPECT_GT(moved_views, 0u);
  for (const auto& [key, n] : snap->topo_nodes) {
    if (key.agent == 10) {
      EXPECT_NEAR(n.position.y(), 0.5, 1e-6) << key.node_id;
    }
  }
  SIGHTLINE_EXPECT_OK(server->store().flush());
  auto stored = server->store().load_mission();
  ASSERT_TRUE(stored.ok());
  std::size_t corrected = 0;
  for (const auto& p : stored->poses) {
    if (p.agent != 10) continue;
    EXPECT_TRUE(p.corrected) << p.id;
    EXPECT_NEAR(p.position.y(), 0.5, 1e-9) << p.id;
    ++corrected;
  }
  EXPECT_EQ(corrected, 6u);

  // A broken corrections.csv stops the agent at start with the file and line named.
  for (const std::string bad :
       {"5,6,0,0,0,0", "9,0,0,0,0,0", "x,0,0,0,0,0", "5,0,0,nan,0,0", "5,0,0,0,0"}) {
    std::ofstream(dir_ / "closed" / "corrections.csv") << "after_scan,scan,x,y,z,yaw_rad\n"
                                                       << bad << "\n";
    test::ChildProcess agent(
        SIGHTLINE_AGENT_BIN,
        {"--scans", (dir_ / "closed").string(), "--state-dir", (dir_ / "state").string(),
         "--domain", std::to_string(scope_.domain_id), "--partition", scope_.partition,
         "--exit-when-done"},
        (dir_ / "agent.log").string());
    EXPECT_EQ(agent.wait_exit(), 1) << bad;
    EXPECT_NE(log().find("corrections.csv:2"), std::string::npos) << bad << "\n" << log();
  }
}

// The recording's sensor.json sets the range sphere's band; a broken one stops
// the agent at start with the file named, before any DDS traffic.
TEST_F(AgentProcess, TheRecordingsSensorBandSetsTheRangeSphere) {
  write_scans(1);
  auto run_with = [&](const std::string& sensor_json) {
    std::ofstream(dir_ / "scans" / "sensor.json") << sensor_json;
    test::ChildProcess agent(
        SIGHTLINE_AGENT_BIN,
        {"--scans", (dir_ / "scans").string(), "--state-dir", (dir_ / "state").string(), "--domain",
         std::to_string(scope_.domain_id), "--partition", scope_.partition, "--rate", "0",
         "--exit-when-done"},
        (dir_ / "agent.log").string());
    return agent.wait_exit();
  };
  EXPECT_EQ(run_with(R"({"lidar": "vlp16", "min_elevation_deg": -15, "max_elevation_deg": 15})"), 0)
      << log();
  EXPECT_NE(log().find("range sphere over elevations [-15, 15] degrees"), std::string::npos)
      << log();
  for (const std::string bad :
       {R"({"min_elevation_deg": 20, "max_elevation_deg": 15})", R"({"min_elevation_deg": -15})",
        "not json", R"({"min_elevation_deg": -95, "max_elevation_deg": 15})"}) {
    EXPECT_EQ(run_with(bad), 1) << bad;
    EXPECT_NE(log().find("sensor.json"), std::string::npos) << bad << "\n" << log();
  }
  // A geofence with a corner the wrong way round is refused at start.
  std::filesystem::remove(dir_ / "scans" / "sensor.json");
  test::ChildProcess fenced(
      SIGHTLINE_AGENT_BIN,
      {"--scans", (dir_ / "scans").string(), "--state-dir", (dir_ / "state").string(), "--domain",
       std::to_string(scope_.domain_id), "--partition", scope_.partition, "--rate", "0",
       "--exit-when-done", "--mission-area", "0", "0", "0", "10", "-1", "3"},
      (dir_ / "agent.log").string());
  EXPECT_EQ(fenced.wait_exit(), 1) << log();
  EXPECT_NE(log().find("mission_area"), std::string::npos) << log();
}

}  // namespace
}  // namespace sightline::server

namespace sightline::server {
namespace {

// Issue 6's round trip: a command created over REST is stored, sent over
// DDS, executed and acknowledged by the agent process, and REST shows it
// completed with its whole lifecycle.
TEST_F(AgentProcess, CommandRoundTripFromRestToTheAgentAndBack) {
  write_scans(6);
  auto server = must(IngestServer::start(ingest_options()));
  RestOptions ro;
  ro.token = test::kTestToken;
  RestBackend backend;
  backend.snapshot = [&server] { return server->snapshot(); };
  backend.send_command = [&server](const api::Command& c, const std::string& p) {
    return server->send_command(c, p);
  };
  backend.store = &server->store();
  RestApi rest(ro, std::move(backend));
  HttpServerOptions ho;
  ho.port = 0;
  auto http = must(HttpServer::start(ho, [&rest](const HttpRequest& r) { return rest.handle(r); }));

  test::ChildProcess agent = start_agent(4);
  ASSERT_TRUE(agent.started());
  ASSERT_TRUE(agent.wait_for_line("done", api::deadline_in(6 * kWaitLimit)).has_value()) << log();
  ASSERT_TRUE(server->wait_for(
      [](const MissionState& s) {
        const auto it = s.agents.find(4);
        return it != s.agents.end() && it->second.reachable;
      },
      api::deadline_in(kWaitLimit)));
  // A reader of the command topic, as a restarted agent would be.
  api::Participant watcher = must(api::Participant::create(scope_));
  auto orders = must(api::Subscription<api::msg::Command>::create(watcher));

  const test::Reply created =
      test::request(http->port(), test::Method::kPost, "/api/v1/agents/4/commands",
                    test::kTestToken, R"({"kind": "stop"})");
  ASSERT_EQ(created.status, 201) << created.body;
  const auto id = created.doc().at("id").get<std::uint64_t>();
  const std::string one = "/api/v1/commands/" + std::to_string(id);
  test::Reply shown;
  const auto deadline = api::deadline_in(kWaitLimit);
  do {  // the acknowledgements arrive over DDS
    shown = test::get(http->port(), one);
  } while (shown.status == 200 && shown.doc().at("state") != "completed" &&
           std::chrono::steady_clock::now() < deadline);
  ASSERT_EQ(shown.status, 200);
  const auto doc = shown.doc();
  EXPECT_EQ(doc.at("state"), "completed") << shown.body << log();
  std::vector<std::string> states;
  for (const auto& t : doc.at("transitions")) states.push_back(t.at("to"));
  // Acknowledgements are keep-last-1 per command: a stop is accepted and
  // completed at once, and the server may see only the completion.
  if (states.size() == 4) {
    EXPECT_EQ(states, (std::vector<std::string>{"created", "sent", "accepted", "completed"}));
  } else {
    EXPECT_EQ(states, (std::vector<std::string>{"created", "sent", "completed"}));
  }
  EXPECT_FALSE(doc.at("completed_s").is_null());
  // The event timeline says who sent it and how it ended (written behind
  // the command's transitions).
  const std::string name = "command " + std::to_string(id) + " (stop) ";
  bool sent_event = false;
  bool completed_event = false;
  const auto events_deadline = api::deadline_in(kWaitLimit);
  while (!(sent_event && completed_event) && std::chrono::steady_clock::now() < events_deadline) {
    auto page = server->store().list_events();
    ASSERT_TRUE(page.ok()) << page.error().message;
    for (const storage::EventRecord& e : page->events) {
      sent_event |= e.source == "operator" && e.message == name + "sent to agent 4";
      completed_event |= e.source == "agent/4" && e.message == name + "completed";
    }
    std::this_thread::yield();
  }
  EXPECT_TRUE(sent_event);
  EXPECT_TRUE(completed_event);
  // Finished, the command leaves the wire: the agent's instance is disposed,
  // so a restarted agent process does not stop (or go somewhere) again.
  bool delivered = false;
  bool disposed = false;
  const auto dispose_deadline = api::deadline_in(kWaitLimit);
  while (!disposed && std::chrono::steady_clock::now() < dispose_deadline) {
    for (const auto& u : api::testing::take_at_least(watcher, orders, 1)) {
      delivered |= u.value && u.value->command_id == id;
      disposed |= u.key.agent == 4 && u.state == api::InstanceState::kDisposed;
    }
  }
  EXPECT_TRUE(delivered);
  EXPECT_TRUE(disposed);

  // One the agent refuses: a goto to a point is accepted, a frontier it does
  // not have is refused by the server before anything is sent.
  EXPECT_EQ(test::request(http->port(), test::Method::kPost, "/api/v1/agents/4/commands",
                          test::kTestToken,
                          R"({"kind": "goto", "frontier": {"owner": 4, "uid": 123456}})")
                .status,
            404);

  ASSERT_TRUE(agent.signal(SIGTERM));
  EXPECT_EQ(agent.wait_exit(), 0) << log();
}

// Issue 6's assignment cycle over the real wire: the replaying agent's
// frontiers reach the server, the operator puts it in autonomous mode, a
// cycle sends it a goto to one of its own frontiers and the agent process
// acknowledges it.
TEST_F(AgentProcess, AnAutonomousAgentGetsItsAssignmentOverDds) {
  write_scans(6);
  auto server = must(IngestServer::start(ingest_options()));
  AssignerOptions ao;
  ao.contact_timeout_s = 3600.0;  // the replay ends; the agent stays connected
  AssignerBackend ab;
  ab.snapshot = [&server] { return server->snapshot(); };
  ab.send_command = [&server](const api::Command& c, const std::string& p) {
    return server->send_command(c, p);
  };
  auto assigner = must(Assigner::create(ao, std::move(ab)));

  test::ChildProcess agent = start_agent(4);
  ASSERT_TRUE(agent.started());
  ASSERT_TRUE(agent.wait_for_line("done", api::deadline_in(6 * kWaitLimit)).has_value()) << log();
  ASSERT_TRUE(server->wait_for(
      [](const MissionState& s) {
        const auto it = s.agents.find(4);
        if (it == s.agents.end() || !it->second.reachable || !it->second.status) return false;
        return std::any_of(s.frontiers.begin(), s.frontiers.end(), [](const auto& kv) {
          return kv.first.owner == 4 && kv.second.observer.has_value();
        });
      },
      api::deadline_in(kWaitLimit)))
      << log();

  EXPECT_TRUE(assigner->cycle().commands.empty()) << "not autonomous yet";
  assigner->set_autonomous(4, true);
  const AssignmentCycle c = assigner->cycle();
  ASSERT_EQ(c.tasks.size(), 1u) << c.error;
  ASSERT_EQ(c.commands.size(), 1u) << assigner->stats().last_error;
  EXPECT_EQ(c.tasks[0].frontier.owner, 4u);
  const std::uint64_t id = c.commands[0];
  // The agent knows its own frontier by uid: accepted, not refused.
  ASSERT_TRUE(server->wait_for(
      [id](const MissionState& s) {
        const auto it = s.command_acks.find({4, id});
        return it != s.command_acks.end();
      },
      api::deadline_in(kWaitLimit)))
      << log();
  const api::CommandAck ack = server->snapshot()->command_acks.at({4, id});
  EXPECT_NE(ack.state, api::AckState::kRejected) << ack.reason;
  auto stored = server->store().get_command(static_cast<storage::CommandId>(id));
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->kind, "goto_frontier");
  EXPECT_NE(stored->params_json.find("assignment"), std::string::npos);
  // The same plan again sends nothing new (no goal thrashing).
  EXPECT_TRUE(assigner->cycle().commands.empty());

  ASSERT_TRUE(agent.signal(SIGTERM));
  EXPECT_EQ(agent.wait_exit(), 0) << log();
}

}  // namespace
}  // namespace sightline::server
