// REST read throughput (issue 6): the server's RestApi over HttpServer with
// a mission of 10,000 alive frontiers, loaded by wrk (run as a child
// process: `apt-get install wrk`) on GET /api/v1/frontiers?limit=100.
//
//   sightline-bench-rest [--frontiers N] [--seconds S] [--connections C]
//                        [--threads T] [--wrk-threads W] [--path P] [--no-cache]
//
// Without wrk on PATH it serves for --seconds and prints the wrk command.
#include <spawn.h>
#include <sys/wait.h>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "sightline/server/http_server.h"
#include "sightline/server/rest_api.h"

extern char** environ;

namespace {

using namespace sightline;

std::shared_ptr<const server::MissionState> mission(int frontiers) {
  auto s = std::make_shared<server::MissionState>();
  for (core::AgentId a = 1; a <= 4; ++a) {
    server::AgentState st;
    st.id = a;
    st.kind = storage::AgentKind::kUgv;
    st.reachable = true;
    s->agents[a] = st;
  }
  for (int i = 0; i < frontiers; ++i) {
    core::FrontierSummary f;
    f.owner = static_cast<core::AgentId>(i % 4 + 1);
    f.uid = static_cast<std::uint64_t>(i / 4 + 1);
    f.version = 3;
    f.gaussian.mean = core::Vec3(0.37 * i, 0.11 * i, 1.0);
    f.gaussian.covariance = core::Mat3::Identity() * 0.2;
    f.area_m2 = 1.25;
    f.reward = 0.5 + (i % 17);
    f.observer = f.gaussian.mean - core::Vec3(1.0, 0.0, 0.0);
    f.anchor = static_cast<core::PoseId>(i);
    f.updated_s = 0.5 * i;
    s->frontiers[core::key_of(f)] = f;
  }
  s->revision = 1;
  return s;
}

bool on_path(const std::string& exe) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::string p(path);
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t colon = std::min(p.find(':', start), p.size());
    const std::string candidate = p.substr(start, colon - start) + "/" + exe;
    if (::access(candidate.c_str(), X_OK) == 0) return true;
    start = colon + 1;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  int frontiers = 10000;
  int seconds = 20;
  int connections = 32;
  int threads = 2;
  int wrk_threads = 2;
  std::string path = "/api/v1/frontiers?limit=100";
  bool no_cache = false;
  CLI::App app{"REST read throughput under wrk (issue 6)"};
  app.add_option("--frontiers", frontiers, "alive frontiers in the state")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--seconds", seconds, "wrk duration")->check(CLI::Range(1, 3600));
  app.add_option("--connections", connections, "wrk connections")->check(CLI::Range(1, 10000));
  app.add_option("--threads", threads, "server threads")->check(CLI::Range(1, 64));
  app.add_option("--wrk-threads", wrk_threads, "wrk threads")->check(CLI::Range(1, 64));
  app.add_option("--path", path, "request target");
  app.add_flag("--no-cache", no_cache, "compute every response (no per-revision cache)");
  CLI11_PARSE(app, argc, argv);

  const std::string token = "bench-token";
  const auto state = mission(frontiers);
  server::RestOptions ro;
  ro.token = token;
  if (no_cache) ro.response_cache_entries = 0;
  server::RestBackend backend;
  backend.snapshot = [&state] { return state; };
  server::RestApi api(ro, std::move(backend));
  // As the server runs it: the planner (pruned marks) on its own thread;
  // measured once it is built.
  api.start_planner();
  const auto built_by = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (;;) {
    if (std::chrono::steady_clock::now() > built_by) {
      std::fprintf(stderr, "the planner was not built within 60 s\n");
      return 1;
    }
    server::HttpRequest m;
    m.method = "GET";
    m.target = "/metrics";
    m.authorization = "Bearer " + token;
    if (api.handle(m).body.find("sightline_route_planner_builds_total 0\n") == std::string::npos) {
      break;
    }
    std::this_thread::yield();
  }
  server::HttpServerOptions ho;
  ho.port = 0;
  ho.threads = threads;
  ho.max_connections = static_cast<std::size_t>(connections) + 16;
  ho.max_requests_per_s = 0;  // the benchmark measures the server, not its rate limit
  auto http =
      server::HttpServer::start(ho, [&api](const server::HttpRequest& r) { return api.handle(r); });
  if (!http) {
    std::fprintf(stderr, "%s\n", http.error().message.c_str());
    return 1;
  }
  const std::string url = "http://127.0.0.1:" + std::to_string((*http)->port()) + path;
  const std::vector<std::string> args = {"wrk",
                                         "-t" + std::to_string(wrk_threads),
                                         "-c" + std::to_string(connections),
                                         "-d" + std::to_string(seconds) + "s",
                                         "--latency",
                                         "-H",
                                         "Authorization: Bearer " + token,
                                         url};
  std::printf("state: %d frontiers; server threads: %d; response cache: %s; ", frontiers, threads,
              no_cache ? "off" : "on");
  sightline::server::HttpRequest probe_request;
  probe_request.method = "GET";
  probe_request.target = path;
  probe_request.authorization = "Bearer " + token;
  const auto probe = api.handle(probe_request);
  std::printf("response: %d, %zu bytes\n", probe.status, probe.body.size());
  std::string command;
  for (const auto& a : args) command += (command.empty() ? "" : " ") + ("'" + a + "'");
  std::printf("command: %s\n", command.c_str());
  std::fflush(stdout);
  if (!on_path("wrk")) {
    std::printf("wrk is not installed (apt-get install wrk): serving for %d s\n", seconds);
    std::this_thread::sleep_for(std::chrono::seconds(seconds));  // a harness, not a test
    return 0;
  }
  std::vector<char*> argv_c;
  for (const auto& a : args) argv_c.push_back(const_cast<char*>(a.c_str()));
  argv_c.push_back(nullptr);
  pid_t child = 0;
  if (::posix_spawnp(&child, "wrk", nullptr, nullptr, argv_c.data(), environ) != 0) {
    std::fprintf(stderr, "cannot start wrk\n");
    return 1;
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  const auto st = (*http)->stats();
  std::printf("server: %llu requests, %llu 4xx, %llu 5xx, %llu connections refused\n",
              static_cast<unsigned long long>(st.requests),
              static_cast<unsigned long long>(st.responses_4xx),
              static_cast<unsigned long long>(st.responses_5xx),
              static_cast<unsigned long long>(st.connections_refused));
  (*http)->stop();
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 && st.responses_4xx == 0 &&
                 st.responses_5xx == 0
             ? 0
             : 1;
}
