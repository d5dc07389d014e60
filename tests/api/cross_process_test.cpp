// Two processes over the loopback configuration: the only test here whose
// samples cross a socket (participants of one process share Cyclone's
// in-process path). The parent (a base station) subscribes, then starts this
// binary again as an agent that publishes frontiers, removes one and waits
// for a command; the parent sees the frontiers and the removal, sends the
// command, and once the agent has exited sees its instances without writers.

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "dds_test_support.h"
#include "examples.h"
#include "sightline/api/publication.h"
#include "sightline/api/subscription.h"

extern char** environ;

namespace sightline::api {
namespace {

using testing::must;

constexpr const char* kChildVariable = "SIGHTLINE_API_TEST_CHILD";

// Runs only as the child the test below starts: domain and partition come in
// the environment.
TEST(CrossProcessChild, PublishesFrontiersWhenStartedByTheParent) {
  const char* scope_text = std::getenv(kChildVariable);
  if (scope_text == nullptr) GTEST_SKIP() << "started by CrossProcess.* only";
  const std::string text(scope_text);
  const std::size_t space = text.find(' ');
  ASSERT_NE(space, std::string::npos);
  ParticipantOptions scope;
  scope.domain_id = static_cast<std::uint32_t>(std::stoul(text.substr(0, space)));
  scope.partition = text.substr(space + 1);

  Participant agent = must(Participant::create(scope));
  auto commands = must(Subscription<msg::Command>::create(agent));
  auto pub = must(Publication<msg::FrontierSummary>::create(agent));
  for (std::uint64_t uid = 1; uid <= 3; ++uid) {
    SIGHTLINE_EXPECT_OK(pub.publish(testing::example_frontier(7, uid)));
  }
  SIGHTLINE_EXPECT_OK(pub.dispose(core::FrontierKey{7, 2}));
  // Stay until the base station says it has everything. (Waiting for acks
  // is not enough: Cyclone does not wait for a reader that has not yet
  // answered a heartbeat.)
  auto got = testing::take_at_least(agent, commands, 1);
  ASSERT_EQ(got.size(), 1u);
  ASSERT_TRUE(got[0].value.has_value());
  EXPECT_EQ(got[0].value->kind, CommandKind::kStop);
}

TEST(CrossProcess, AgentProcessPublishesOverLoopback) {
  const ParticipantOptions scope = testing::unique_scope();
  Participant base = must(Participant::create(scope));
  auto sub = must(Subscription<msg::FrontierSummary>::create(base));

  const std::string self = "/proc/self/exe";
  const std::string filter =
      "--gtest_filter=CrossProcessChild.PublishesFrontiersWhenStartedByTheParent";
  std::vector<char*> argv = {const_cast<char*>(self.c_str()), const_cast<char*>(filter.c_str()),
                             nullptr};
  const std::string child_scope =
      std::string(kChildVariable) + "=" + std::to_string(scope.domain_id) + " " + scope.partition;
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e) envp.push_back(*e);  // CYCLONEDDS_URI included
  envp.push_back(const_cast<char*>(child_scope.c_str()));
  envp.push_back(nullptr);
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, self.c_str(), nullptr, nullptr, argv.data(), envp.data()), 0);

  // Alive 1 and 3, 2 disposed (possibly never seen alive); then, after the
  // command, all without writers once the child exits.
  std::map<std::uint64_t, InstanceState> state;
  std::map<std::uint64_t, bool> seen_alive;
  auto ws = must(WaitSet::create(base));
  SIGHTLINE_EXPECT_OK(ws.attach(sub.reader(), 0));
  const Deadline deadline = deadline_in(testing::kWaitLimit);
  const auto wait_until = [&](auto done) {
    while (!done()) {
      for (const auto& u : must(sub.take())) {
        state[u.key.uid] = u.state;
        if (u.value) seen_alive[u.key.uid] = true;
        EXPECT_EQ(u.key.owner, 7u);
      }
      if (done() || must(ws.wait_until(deadline)).empty()) break;
    }
  };
  wait_until(
      [&] { return seen_alive[1] && seen_alive[3] && state[2] == InstanceState::kDisposed; });
  auto stop = must(Publication<msg::Command>::create(base));
  Command command = testing::example_command(7, 1);
  command.kind = CommandKind::kStop;
  SIGHTLINE_EXPECT_OK(stop.publish(command));
  wait_until([&] {
    return state[1] == InstanceState::kNoWriters && state[3] == InstanceState::kNoWriters;
  });

  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child's test failed";

  EXPECT_TRUE(seen_alive[1]);
  EXPECT_TRUE(seen_alive[3]);
  EXPECT_EQ(state[1], InstanceState::kNoWriters);
  EXPECT_EQ(state[3], InstanceState::kNoWriters);
  EXPECT_EQ(state[2], InstanceState::kDisposed) << "the removal arrived";
  EXPECT_EQ(sub.stats().rejected, 0u);
}

}  // namespace
}  // namespace sightline::api
