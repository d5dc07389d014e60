// sightline-sim run as a child process: the simulated team on DDS, each
// agent with its own participant, ingested by an in-process IngestServer.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../api/dds_test_support.h"
#include "child_process.h"
#include "sightline/server/ingest_server.h"

namespace sightline::server {
namespace {

using api::testing::kWaitLimit;
using api::testing::must;
namespace fs = std::filesystem;

TEST(SimRun, EveryAgentOfTheTeamAndTheGroundTruthReachTheServer) {
  const fs::path dir = fs::temp_directory_path() / ("sightline_simrun_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const api::ParticipantOptions scope = api::testing::unique_scope();
  IngestOptions o;
  o.db_path = dir / "mission.db";
  o.domain_id = scope.domain_id;
  o.partition = scope.partition;
  auto server = must(IngestServer::start(o));

  test::ChildProcess sim(SIGHTLINE_SIM_BIN,
                         {"run", "--world", "office", "--agents", "ugv:2", "--duration", "4",
                          "--realtime", "0", "--no-progress", "--domain",
                          std::to_string(scope.domain_id), "--partition", scope.partition},
                         (dir / "sim.log").string());
  ASSERT_TRUE(sim.started());
  // The summary line comes after the run and the nodes' flush.
  const auto line = sim.wait_for_line("office:", api::deadline_in(12 * kWaitLimit));
  std::ifstream log(dir / "sim.log");
  const std::string text((std::istreambuf_iterator<char>(log)), {});
  ASSERT_TRUE(line.has_value()) << text;
  EXPECT_EQ(sim.wait_exit(), 0) << text;
  EXPECT_TRUE(server->wait_for(
      [](const MissionState& s) {
        for (core::AgentId id : {1u, 2u}) {
          const auto it = s.agents.find(id);
          if (it == s.agents.end() || !it->second.status) return false;
        }
        // The simulator's ground truth: at the start and at the end.
        return s.coverage.size() >= 2;
      },
      api::deadline_in(kWaitLimit)));
  const auto snap = server->snapshot();
  for (const auto& [key, f] : snap->frontiers) EXPECT_TRUE(key.owner == 1 || key.owner == 2);
  ASSERT_GE(snap->coverage.size(), 2u);
  std::uint32_t expected_index = 0;
  for (const auto& [index, c] : snap->coverage) {
    EXPECT_EQ(index, expected_index++);
    EXPECT_GT(c.reachable_m3, 0.0);
    EXPECT_LE(c.explored_m3, c.reachable_m3);
  }
  const api::CoverageSample& first = snap->coverage.begin()->second;
  const api::CoverageSample& last = snap->coverage.rbegin()->second;
  EXPECT_EQ(first.stamp_s, 0.0);
  EXPECT_GT(last.stamp_s, 3.0);
  EXPECT_GT(last.explored_m3, 0.0);  // two LiDARs for four seconds see the office
  EXPECT_GE(last.explored_m3, first.explored_m3);
  EXPECT_EQ(last.reachable_m3, first.reachable_m3);
  EXPECT_TRUE(server->stop().ok());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sightline::server
