#pragma once

// Shared by the storage tests: a unique temporary directory per test, record
// makers with distinct values in every field, and exact comparisons (doubles
// round-trip through SQLite's REAL unchanged, so equality is exact).

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>

#include "../common/frontier_compare.h"
#include "sightline/storage/mission_store.h"

namespace sightline::storage {
/// Lets GoogleTest print error codes by name.
inline void PrintTo(ErrorCode code, std::ostream* os) { *os << to_string(code); }
}  // namespace sightline::storage

namespace sightline::storage::testing {

/// A fresh directory under the system's temp dir, removed after the test.
class StorageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (std::filesystem::temp_directory_path() / "sightline-storage-XXXXXX");
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::permissions(dir_, std::filesystem::perms::owner_all,
                                 std::filesystem::perm_options::add, ec);
    std::filesystem::remove_all(dir_, ec);
  }
  std::filesystem::path db_path(const std::string& name = "mission.db") const {
    return dir_ / name;
  }
  std::unique_ptr<MissionStore> open_store(const StoreOptions& options = {}) {
    auto store = open_mission_store(db_path(), options);
    EXPECT_TRUE(store.ok()) << (store.ok() ? "" : store.error().message);
    return store.ok() ? std::move(*store) : nullptr;
  }

  std::filesystem::path dir_;
};

inline core::FrontierSummary make_frontier(core::AgentId owner, std::uint64_t uid,
                                           std::uint32_t version, bool with_observer = true) {
  core::FrontierSummary f;
  f.owner = owner;
  f.uid = uid;
  f.version = version;
  const double k = static_cast<double>(uid) + 0.001 * version;
  f.gaussian.mean = core::Vec3(1.5 + k, -2.25 * k, 0.125 + owner);
  f.gaussian.covariance << 0.5, 0.01, 0.02, 0.01, 0.25, 0.03, 0.02, 0.03, 0.1 + k * 1e-3;
  f.area_m2 = 2.5 + 0.1 * version;
  f.reward = 17.0 / (1.0 + uid);
  if (with_observer) f.observer = core::Vec3(3.0, 4.0 + k, 0.5);
  f.anchor = 100 + uid;
  f.updated_s = 10.0 + version;
  return f;
}

inline PoseRecord make_pose(core::AgentId agent, core::PoseId id) {
  PoseRecord p;
  p.agent = agent;
  p.id = id;
  p.stamp_s = 0.1 * static_cast<double>(id) + 1.0 / 3.0;
  p.position = core::Vec3(0.3 * static_cast<double>(id), -1.0 / 7.0, 0.25 * agent);
  p.orientation = Eigen::Quaterniond(
      Eigen::AngleAxisd(0.01 * static_cast<double>(id), core::Vec3(0.2, 0.3, 0.9).normalized()));
  p.corrected = id % 3 == 0;
  return p;
}

inline ViewpointRecord make_viewpoint(core::AgentId agent, ViewpointId id, std::size_t vertices) {
  ViewpointRecord v;
  v.agent = agent;
  v.id = id;
  v.anchor = 7 * id;
  v.stamp_s = 2.0 * static_cast<double>(id);
  v.position = core::Vec3(1.0, 2.0, 1.0 / 3.0);
  for (std::size_t i = 0; i < vertices; ++i) {
    const float f = static_cast<float>(i);
    v.vertices.push_back({f * 0.1f, -f, 1.0f / (1.0f + f)});
  }
  for (std::uint32_t i = 0; i + 2 < vertices; ++i) v.triangles.push_back({i, i + 1, i + 2});
  return v;
}

inline AgentRecord make_agent(core::AgentId id, AgentKind kind) {
  AgentRecord a;
  a.id = id;
  a.kind = kind;
  a.name = "robot-" + std::to_string(id) + " \xc3\xa9";  // UTF-8 é
  a.status_json = R"({"mode":"explore","link":"up","goal":[1.5,2.0,0.0]})";
  a.last_heard_s = 42.5 + id;
  return a;
}

inline EventRecord make_event(int i, Severity severity = Severity::kInfo) {
  EventRecord e;
  e.stamp_s = 0.5 * i;
  e.severity = severity;
  e.source = "server";
  e.message = "event " + std::to_string(i);
  if (i % 2 == 0) e.detail_json = R"({"i":)" + std::to_string(i) + "}";
  return e;
}

// -- exact comparisons ------------------------------------------------------------

inline void expect_same(const core::FrontierSummary& a, const core::FrontierSummary& b) {
  sightline::testing::expect_same_frontier(a, b);
}

inline void expect_same(const FrontierRecord& a, const FrontierRecord& b) {
  expect_same(a.summary, b.summary);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.removed_s, b.removed_s);
}

inline void expect_same(const AgentRecord& a, const AgentRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.status_json, b.status_json);
  EXPECT_EQ(a.last_heard_s, b.last_heard_s);
}

inline void expect_same(const PoseRecord& a, const PoseRecord& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_TRUE(a.position == b.position);
  EXPECT_TRUE(a.orientation.coeffs() == b.orientation.coeffs());
  EXPECT_EQ(a.corrected, b.corrected);
}

inline void expect_same(const ViewpointRecord& a, const ViewpointRecord& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.anchor, b.anchor);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_TRUE(a.position == b.position);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
}

inline void expect_same(const TopoNodeRecord& a, const TopoNodeRecord& b) {
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_TRUE(a.position == b.position);
  EXPECT_EQ(a.frontier, b.frontier);
}

inline void expect_same(const TopoEdgeRecord& a, const TopoEdgeRecord& b) {
  EXPECT_EQ(a.key.agent, b.key.agent);
  EXPECT_EQ(a.key.from, b.key.from);
  EXPECT_EQ(a.key.to_agent, b.key.to_agent);
  EXPECT_EQ(a.key.to, b.key.to);
  EXPECT_EQ(a.kind, b.kind);
}

inline void expect_same(const CommandRecord& a, const CommandRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.params_json, b.params_json);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_EQ(a.created_s, b.created_s);
  EXPECT_EQ(a.sent_s, b.sent_s);
  EXPECT_EQ(a.accepted_s, b.accepted_s);
  EXPECT_EQ(a.rejected_s, b.rejected_s);
  EXPECT_EQ(a.completed_s, b.completed_s);
  EXPECT_EQ(a.failed_s, b.failed_s);
  EXPECT_EQ(a.updated_s, b.updated_s);
}

inline void expect_same(const EventRecord& a, const EventRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.stamp_s, b.stamp_s);
  EXPECT_EQ(a.severity, b.severity);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.detail_json, b.detail_json);
}

template <typename T>
void expect_same_lists(const std::vector<T>& a, const std::vector<T>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("item " + std::to_string(i));
    expect_same(a[i], b[i]);
  }
}

inline void expect_same(const MissionSnapshot& a, const MissionSnapshot& b) {
  EXPECT_EQ(a.meta.mission_id, b.meta.mission_id);
  EXPECT_EQ(a.meta.mission_name, b.meta.mission_name);
  EXPECT_EQ(a.meta.created_unix_s, b.meta.created_unix_s);
  EXPECT_EQ(a.meta.schema_version, b.meta.schema_version);
  EXPECT_EQ(a.meta.server_token_hash, b.meta.server_token_hash);
  expect_same_lists(a.agents, b.agents);
  expect_same_lists(a.poses, b.poses);
  expect_same_lists(a.viewpoints, b.viewpoints);
  expect_same_lists(a.topo_nodes, b.topo_nodes);
  expect_same_lists(a.topo_edges, b.topo_edges);
  expect_same_lists(a.frontiers, b.frontiers);
  expect_same_lists(a.commands, b.commands);
  EXPECT_EQ(a.last_event_id, b.last_event_id);
}

#define SL_ASSERT_OK(expr)                                                        \
  do {                                                                            \
    const auto& _r = (expr);                                                      \
    ASSERT_TRUE(_r.ok()) << #expr << ": " << (_r.ok() ? "" : _r.error().message); \
  } while (false)

}  // namespace sightline::storage::testing
