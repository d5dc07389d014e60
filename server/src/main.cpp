// sightline-server: the base station. Parses arguments, wires the
// IngestServer and the REST API over HTTP, waits for SIGINT or SIGTERM, then
// stops cleanly (flushes the mission database).

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <sstream>
#include <string>

#include "sightline/api/dds_config.h"
#include "sightline/server/assigner.h"
#include "sightline/server/http_server.h"
#include "sightline/server/ingest_server.h"
#include "sightline/server/rest_api.h"
#include "sightline/server/static_files.h"
#include "sightline/server/stream_hub.h"
#include "sightline/server/token.h"

namespace {

// The newest `n` commands, oldest first (the stream's snapshot).
std::vector<sightline::storage::CommandRecord> recent_commands(
    sightline::storage::MissionStore& store, std::size_t n) {
  sightline::storage::CommandQuery q;
  q.newest_first = true;
  q.limit = std::clamp<std::size_t>(n, 1, 10000);
  auto list = store.list_commands(q);
  if (!list) return {};
  std::reverse(list->begin(), list->end());
  return std::move(*list);
}

std::string ingest_metrics(const sightline::server::IngestServer& ingest,
                           const sightline::server::HttpServer* http,
                           const sightline::server::StreamHub* hub) {
  const auto st = ingest.stats();
  std::ostringstream m;
  m << "# HELP sightline_samples_total DDS samples by topic and outcome.\n"
    << "# TYPE sightline_samples_total counter\n";
  for (const auto& t : st.topics) {
    m << "sightline_samples_total{topic=\"" << t.topic << "\",outcome=\"accepted\"} " << t.accepted
      << "\n"
      << "sightline_samples_total{topic=\"" << t.topic << "\",outcome=\"rejected\"} " << t.rejected
      << "\n";
  }
  m << "# TYPE sightline_store_committed_ops_total counter\n"
    << "sightline_store_committed_ops_total " << st.store.committed_ops << "\n"
    << "# TYPE sightline_store_queue_ops gauge\nsightline_store_queue_ops " << st.store.queue_ops
    << "\n"
    << "# TYPE sightline_store_lost_ops_total counter\nsightline_store_lost_ops_total "
    << st.store.lost_ops << "\n";
  if (http) {
    const auto h = http->stats();
    m << "# TYPE sightline_http_requests_total counter\nsightline_http_requests_total "
      << h.requests << "\n"
      << "# TYPE sightline_http_connections_open gauge\nsightline_http_connections_open "
      << h.connections_open << "\n"
      << "# TYPE sightline_http_connections_refused_total counter\n"
      << "sightline_http_connections_refused_total " << h.connections_refused << "\n"
      << "# TYPE sightline_http_rate_limited_total counter\nsightline_http_rate_limited_total "
      << h.rate_limited << "\n";
  }
  if (hub) {
    const auto s = hub->stats();
    m << "# TYPE sightline_stream_clients gauge\nsightline_stream_clients " << s.clients << "\n"
      << "# TYPE sightline_stream_dropped_slow_total counter\n"
      << "sightline_stream_dropped_slow_total " << s.dropped_slow << "\n"
      << "# TYPE sightline_stream_messages_total counter\nsightline_stream_messages_total "
      << s.messages << "\n"
      << "# TYPE sightline_stream_coalesced_total counter\nsightline_stream_coalesced_total "
      << s.coalesced << "\n";
  }
  return m.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sightline-server: ingests every Sightline DDS topic into the mission database"};
  sightline::server::IngestOptions options;
  std::string db;
  std::string log_level = "info";
  bool progress = false;
  app.add_option("--db", db, "Mission database file (SQLite; created when missing)")->required();
  app.add_option("--domain", options.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 230))
      ->capture_default_str();
  app.add_option("--partition", options.partition,
                 "DDS partition (default: the default partition, as ROS 2 uses)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  app.add_flag("--progress", progress,
               "Print 'ready' and 'committed <ops>' lines on stdout (for scripts and tests)");
  sightline::server::HttpServerOptions http_options;
  bool no_http = false;
  bool open_reads = false;
  std::string token;
  app.add_option("--http-address", http_options.address,
                 "Address the REST API listens on (anything but loopback exposes the mission)")
      ->capture_default_str();
  app.add_option("--http-port", http_options.port, "REST API port (0: any free port)")
      ->capture_default_str();
  app.add_flag("--no-http", no_http, "Do not serve the REST API");
  app.add_flag("--open-reads", open_reads, "Allow GET requests without the token");
  std::string web_root;
  bool no_web = false;
  app.add_option("--web-root", web_root,
                 "The dashboard's directory (default: web/ of the source tree)");
  app.add_flag("--no-web", no_web, "Do not serve the dashboard");
  app.add_option("--token", token,
                 "Bearer token, from now on the mission's (default: $SIGHTLINE_TOKEN, else the "
                 "mission's, else a new random one, printed once and kept as its hash)");
  CLI11_PARSE(app, argc, argv);
  options.db_path = db;

  spdlog::set_default_logger(spdlog::stderr_color_mt("sightline-server"));
  spdlog::set_level(spdlog::level::from_str(log_level));

  // Before any thread exists: setenv is not thread safe.
  if (auto uri = sightline::api::ensure_dds_config(); !uri) {
    spdlog::error("{}", uri.error().message);
    return 1;
  } else {
    spdlog::info("DDS configuration {}", *uri);
  }
  // SIGINT and SIGTERM are taken by sigwait() below; every thread started
  // from here on inherits the mask, so none of them is interrupted.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // The dashboard's files: a bad --web-root fails before anything starts.
  std::optional<sightline::server::StaticFiles> files;
  if (!no_http && !no_web) {
    const bool given_root = !web_root.empty();
    auto opened = sightline::server::StaticFiles::open(
        {.root = given_root ? web_root : std::string(SIGHTLINE_DEFAULT_WEB_ROOT)});
    if (opened) {
      files = std::move(*opened);
      if (!files->has_three()) {
        spdlog::warn("dashboard: {}/node_modules/three is missing (run npm ci in it)",
                     files->root().string());
      }
    } else if (given_root) {
      spdlog::error("--web-root: {}", opened.error().message);
      return 1;
    } else {
      spdlog::warn("no dashboard: {}", opened.error().message);
    }
  } else if (!web_root.empty()) {
    spdlog::warn("--web-root ignored: {}", no_http ? "--no-http" : "--no-web");
  }

  if (progress) {
    options.on_commit = [](const sightline::storage::StoreStats& s) {
      std::printf("committed %llu\n", static_cast<unsigned long long>(s.committed_ops));
      std::fflush(stdout);
    };
  }
  // The stream hub exists once the server does; commands reach it from then.
  std::atomic<sightline::server::StreamHub*> hub_ptr{nullptr};
  options.on_command = [&hub_ptr](const sightline::storage::CommandRecord& c) {
    if (auto* hub = hub_ptr.load()) hub->on_command(c);
  };
  auto server = sightline::server::IngestServer::start(options);
  if (!server) {
    spdlog::error("{}", server.error().message);
    return 1;
  }
  spdlog::info("ingesting domain {} partition '{}' into {}", options.domain_id, options.partition,
               db);
  std::unique_ptr<sightline::server::HttpServer> http;
  std::atomic<sightline::server::HttpServer*> http_ptr{nullptr};  // for /metrics
  std::unique_ptr<sightline::server::RestApi> rest;
  std::unique_ptr<sightline::server::StreamHub> hub;
  // On every return from here on, first the ingest thread stops (it calls
  // into the hub through hub_ptr), then the hub and the rest go.
  struct IngestFirst {
    std::atomic<sightline::server::StreamHub*>& hub;
    sightline::server::IngestServer& ingest;
    ~IngestFirst() {
      (void)ingest.stop();
      hub = nullptr;
    }
  } ingest_first{hub_ptr, **server};
  std::unique_ptr<sightline::server::Assigner> assigner;
  if (!no_http) {
    std::optional<std::string> given;
    if (!token.empty()) {
      given = token;
    } else if (const char* env = std::getenv("SIGHTLINE_TOKEN"); env != nullptr && *env != 0) {
      given = std::string(env);
    }
    auto chosen = sightline::server::choose_token((*server)->store(), given);
    if (!chosen) {
      spdlog::error("token: {}", chosen.error().message);
      return 1;
    }
    if (chosen->generated) {
      // Printed this once; the mission keeps only its hash.
      std::printf("token %s\n", chosen->token.c_str());
      std::fflush(stdout);
    } else if (!given) {
      spdlog::info("token: the mission's (set at its first start; only its hash is stored)");
    }
    sightline::server::RestOptions ro;
    ro.token_hash = chosen->hash;
    ro.open_reads = open_reads;
    sightline::server::IngestServer* ingest = server->get();
    auto made = sightline::server::Assigner::create(
        {}, {[ingest] { return ingest->snapshot(); },
             [ingest](const sightline::api::Command& c, const std::string& params) {
               return ingest->send_command(c, params);
             },
             {}});
    if (!made) {
      spdlog::error("{}", made.error().message);
      return 1;
    }
    assigner = std::move(*made);
    assigner->start();
    sightline::server::Assigner* team = assigner.get();
    rest = std::make_unique<sightline::server::RestApi>(
        ro, sightline::server::RestBackend{
                [ingest] { return ingest->snapshot(); },
                [ingest, &http_ptr, &hub_ptr] {
                  return ingest_metrics(*ingest, http_ptr.load(), hub_ptr.load());
                },
                [ingest](const sightline::api::Command& c, const std::string& params) {
                  return ingest->send_command(c, params);
                },
                &ingest->store(),
                [team](sightline::core::AgentId a, bool on) { team->set_autonomous(a, on); },
                [team](sightline::core::AgentId a) { return team->autonomous(a); },
                [team](sightline::core::AgentId a) { team->on_operator_command(a); }});
    // Routes and pruned marks: the planner is built off the HTTP threads.
    rest->start_planner();
    sightline::server::StreamBackend sb;
    sb.snapshot = [ingest] { return ingest->snapshot(); };
    sb.events = [ingest](const sightline::storage::EventQuery& q) {
      return ingest->store().list_events(q);
    };
    sb.recent_commands = [ingest](std::size_t n) { return recent_commands(ingest->store(), n); };
    sb.authorize = [&api = *rest](const std::string& a) { return api.token_ok(a); };
    sb.is_autonomous = [team](sightline::core::AgentId a) { return team->autonomous(a); };
    auto created = sightline::server::StreamHub::create({}, std::move(sb));
    if (!created) {
      spdlog::error("{}", created.error().message);
      return 1;
    }
    hub = std::move(*created);
    hub_ptr = hub.get();
    hub->start();
    auto h = sightline::server::HttpServer::start(
        http_options,
        [&api = *rest, &files](const sightline::server::HttpRequest& r) {
          if (files && sightline::server::StaticFiles::serves(r.target)) return files->handle(r);
          return api.handle(r);
        },
        [&stream = *hub](const sightline::server::HttpRequest& r, std::function<void()> wake) {
          return stream.accept(r, std::move(wake));
        });
    if (!h) {
      spdlog::error("{}", h.error().message);
      return 1;
    }
    http = std::move(*h);
    http_ptr = http.get();
    spdlog::info("REST API on http://{}:{}/api/v1 (token required{})", http_options.address,
                 http->port(), open_reads ? " for commands; reads open" : "");
    if (files) {
      spdlog::info("dashboard on http://{}:{}/ (from {})", http_options.address, http->port(),
                   files->root().string());
    }
    if (progress) {
      std::printf("http %u\n", static_cast<unsigned>(http->port()));
      std::fflush(stdout);
    }
  }
  if (progress) {
    std::printf("ready\n");
    std::fflush(stdout);
  }
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("signal {}: stopping", sig);
  if (http) http->stop();
  hub_ptr = nullptr;
  if (hub) hub->stop();
  if (assigner) assigner->stop();
  const auto stats = (*server)->stats();
  auto closed = (*server)->stop();
  for (const auto& t : stats.topics) {
    spdlog::info("{}: {} accepted, {} rejected, {} disposed", t.topic, t.accepted, t.rejected,
                 t.disposed);
  }
  if (!closed) return 1;
  spdlog::info("mission database closed");
  return 0;
}
