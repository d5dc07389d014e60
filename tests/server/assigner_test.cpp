// The assignment cycle (issue 6): autonomous agents in contact get their
// share of the team assignment as goto commands, without goal thrashing;
// the operator's switch over REST.
#include "sightline/server/assigner.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "planning_scenes.h"
#include "sightline/server/rest_api.h"

namespace sightline::server {
namespace {

using core::Vec3;
using nlohmann::json;

constexpr double kNow = 1000.0;

// One corridor along x: agent 1 drove 30 -> 0 (stamps 0 to 10 s), agent 2
// drove 30 -> 60 (their maps meet at x = 30). Both in contact.
std::shared_ptr<MissionState> corridor() {
  auto s = std::make_shared<MissionState>();
  test::drive(*s, 1, Vec3(30, 0, 0), Vec3(0, 0, 0));
  test::drive(*s, 2, Vec3(30, 0, 0), Vec3(60, 0, 0));
  for (core::AgentId id : {1U, 2U}) {
    AgentState& a = s->agents[id];
    a.kind = storage::AgentKind::kUgv;
    a.reachable = true;
    a.last_heard_s = kNow - 1.0;
    api::AgentStatus& st = a.status.emplace();
    st.agent = id;
    st.position = a.latest_pose->pose.translation();
    st.link = api::LinkState::kUp;
    st.mode = api::AgentMode::kExplore;
  }
  // Both agent 1's: one seen at x = 3 (t = 9 s), one at the junction (t = 0).
  test::frontier(*s, 1, 1, Vec3(4, 0, 0), 1.0, 9.0);
  test::frontier(*s, 1, 2, Vec3(33, 0, 0), 1.0, 0.0);
  s->revision = 1;
  return s;
}

class AssignerTest : public ::testing::Test {
 protected:
  void make(AssignerOptions o = {}) {
    o.planner = test::plain();
    AssignerBackend b;
    b.snapshot = [this] { return state_; };
    b.send_command = [this](const api::Command& c, const std::string& params) {
      sent_.push_back(c);
      params_.push_back(json::parse(params));
      storage::CommandRecord r;
      r.id = static_cast<storage::CommandId>(sent_.size());
      r.agent = c.target;
      return core::Result<storage::CommandRecord>(r);
    };
    b.now_s = [this] { return now_; };
    auto a = Assigner::create(o, std::move(b));
    ASSERT_TRUE(a.ok()) << a.error().message;
    assigner_ = std::move(*a);
  }
  // Time passes; the agents keep reporting.
  void advance(double dt) {
    now_ += dt;
    for (auto& [id, a] : state_->agents) a.last_heard_s = now_ - 1.0;
  }
  const api::Command* last_to(core::AgentId agent) const {
    for (auto it = sent_.rbegin(); it != sent_.rend(); ++it) {
      if (it->target == agent) return &*it;
    }
    return nullptr;
  }

  std::shared_ptr<MissionState> state_ = corridor();
  double now_ = kNow;
  std::vector<api::Command> sent_;
  std::vector<json> params_;
  std::unique_ptr<Assigner> assigner_;
};

TEST_F(AssignerTest, OptionsAndBackendAreChecked) {
  AssignerOptions o;
  o.switch_gain = 0.5;
  EXPECT_FALSE(Assigner::create(o, {[] { return nullptr; }, {}, {}}).ok());
  o = {};
  o.min_cycle_s = 10.0;  // above period_s
  EXPECT_FALSE(Assigner::create(o, {}).ok());
  EXPECT_FALSE(Assigner::create({}, {}).ok()) << "a backend without functions";
}

TEST_F(AssignerTest, AutonomousAgentsInContactGetTheirShareAsGotoCommands) {
  make();
  // Nobody autonomous: nothing is sent, whatever the plan.
  EXPECT_TRUE(assigner_->cycle().participants.empty());
  EXPECT_TRUE(sent_.empty());

  assigner_->set_autonomous(1, true);
  assigner_->set_autonomous(2, true);
  const AssignmentCycle c = assigner_->cycle();
  ASSERT_EQ(c.participants.size(), 2u);
  ASSERT_EQ(c.tasks.size(), 2u);
  ASSERT_EQ(sent_.size(), 2u);
  // Agent 1 takes its own near frontier by id; agent 2 takes agent 1's at
  // the junction, which it does not know: as a point, its observer.
  const api::Command* to1 = last_to(1);
  const api::Command* to2 = last_to(2);
  ASSERT_TRUE(to1 && to2);
  EXPECT_EQ(to1->kind, api::CommandKind::kGotoFrontier);
  EXPECT_EQ(to1->frontier, (core::FrontierKey{1, 1}));
  EXPECT_EQ(to2->kind, api::CommandKind::kGotoPoint);
  EXPECT_TRUE(to2->target_point.isApprox(Vec3(33, 0, 0)));
  EXPECT_EQ(params_[0].at("source"), "assignment");
  std::set<core::FrontierKey> given;
  for (const TeamTask& t : c.tasks) EXPECT_TRUE(given.insert(t.frontier).second);
}

TEST_F(AssignerTest, AgentsOutOfContactKeepTheirOwnSelection) {
  make();
  for (core::AgentId id : {1U, 2U}) assigner_->set_autonomous(id, true);
  state_->agents[1].status->link = api::LinkState::kDown;  // reports its link down
  state_->agents[2].last_heard_s = kNow - 60.0;            // not heard for a minute
  EXPECT_TRUE(assigner_->cycle().participants.empty());
  state_->agents[2].last_heard_s = kNow - 1.0;
  state_->agents[2].reachable = false;  // its DDS writer is gone
  EXPECT_TRUE(assigner_->cycle().participants.empty());
  EXPECT_TRUE(sent_.empty());
  state_->agents[2].reachable = true;
  const AssignmentCycle c = assigner_->cycle();
  ASSERT_EQ(c.participants, std::vector<core::AgentId>{2});
  ASSERT_EQ(sent_.size(), 1u);
  // Alone, agent 2 (at x = 60) takes the nearer frontier, at the junction.
  EXPECT_TRUE(last_to(2)->target_point.isApprox(Vec3(33, 0, 0)));
}

TEST_F(AssignerTest, AStandingTaskIsKeptUntilGoneOrClearlyBeaten) {
  AssignerOptions o;
  o.min_command_interval_s = 5.0;
  o.switch_gain = 1.5;
  make(o);
  state_->agents.erase(2);
  assigner_->set_autonomous(1, true);
  assigner_->cycle();
  ASSERT_EQ(sent_.size(), 1u);
  EXPECT_EQ(sent_[0].frontier, (core::FrontierKey{1, 1}));
  // The same plan again: nothing new.
  advance(10.0);
  assigner_->cycle();
  EXPECT_EQ(sent_.size(), 1u);
  // A new frontier a little better (reward 1.2 at the same distance): kept.
  test::frontier(*state_, 1, 3, Vec3(4, 0, 0), 1.2, 9.0);
  assigner_->cycle();
  EXPECT_EQ(sent_.size(), 1u);
  EXPECT_GE(assigner_->stats().kept, 2u);
  // Much better (reward 3): switched, but not sooner than 5 s after the last.
  test::frontier(*state_, 1, 4, Vec3(4, 0, 0), 3.0, 9.0);
  assigner_->cycle();
  ASSERT_EQ(sent_.size(), 2u);
  EXPECT_EQ(sent_[1].frontier, (core::FrontierKey{1, 4}));
  state_->frontiers.erase({1, 4});  // resolved
  advance(1.0);
  assigner_->cycle();
  EXPECT_EQ(sent_.size(), 2u) << "within min_command_interval_s of the last command";
  advance(5.0);
  assigner_->cycle();
  ASSERT_EQ(sent_.size(), 3u);
  EXPECT_EQ(sent_[2].frontier, (core::FrontierKey{1, 3}));
}

TEST_F(AssignerTest, AnOperatorCommandTakesTheAgentOutOfAutonomy) {
  make();
  assigner_->set_autonomous(1, true);
  EXPECT_TRUE(assigner_->autonomous(1));
  assigner_->on_operator_command(1);
  EXPECT_FALSE(assigner_->autonomous(1));
  assigner_->cycle();
  EXPECT_TRUE(sent_.empty());
}

TEST_F(AssignerTest, TheSwitchOverRest) {
  make();
  RestOptions ro;
  ro.token = "t0ken";
  RestBackend rb;
  rb.snapshot = [this] { return std::shared_ptr<const MissionState>(state_); };
  rb.send_command = [](const api::Command& c, const std::string&) {
    storage::CommandRecord r;
    r.id = 1;
    r.agent = c.target;
    r.kind = "stop";
    r.params_json = "{}";
    return core::Result<storage::CommandRecord>(r);
  };
  rb.set_autonomous = [this](core::AgentId a, bool on) { assigner_->set_autonomous(a, on); };
  rb.is_autonomous = [this](core::AgentId a) { return assigner_->autonomous(a); };
  rb.on_operator_command = [this](core::AgentId a) { assigner_->on_operator_command(a); };
  const RestApi api(ro, std::move(rb));
  auto call = [&](const std::string& method, const std::string& target,
                  const std::string& body = "") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.authorization = "Bearer t0ken";
    r.body = body;
    return api.handle(r);
  };
  const HttpResponse on = call("POST", "/api/v1/agents/1/autonomy", R"({"enabled": true})");
  ASSERT_EQ(on.status, 200) << on.body;
  EXPECT_EQ(json::parse(on.body).at("autonomous"), true);
  EXPECT_TRUE(assigner_->autonomous(1));
  EXPECT_EQ(json::parse(call("GET", "/api/v1/agents/1").body).at("autonomous"), true);
  EXPECT_EQ(json::parse(call("GET", "/api/v1/agents").body).at("items")[1].at("autonomous"), false);
  EXPECT_EQ(call("POST", "/api/v1/agents/1/autonomy", R"({"enabled": 1})").status, 400);
  EXPECT_EQ(call("POST", "/api/v1/agents/1/autonomy", R"({"enabled": true, "x": 1})").status, 400);
  EXPECT_EQ(call("POST", "/api/v1/agents/9/autonomy", R"({"enabled": true})").status, 404);
  EXPECT_EQ(call("GET", "/api/v1/agents/1/autonomy").status, 405);
  // The operator's stop takes it out.
  ASSERT_EQ(call("POST", "/api/v1/agents/1/commands", R"({"kind": "stop"})").status, 201);
  EXPECT_FALSE(assigner_->autonomous(1));
  EXPECT_EQ(json::parse(call("GET", "/api/v1/agents/1").body).at("autonomous"), false);
}

}  // namespace
}  // namespace sightline::server
