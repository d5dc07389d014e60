// sightline-server: the base station's ingest. Parses arguments, wires the
// IngestServer, waits for SIGINT or SIGTERM, then stops cleanly (flushes
// the mission database).

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <string>

#include "sightline/api/dds_config.h"
#include "sightline/server/ingest_server.h"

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

  if (progress) {
    options.on_commit = [](const sightline::storage::StoreStats& s) {
      std::printf("committed %llu\n", static_cast<unsigned long long>(s.committed_ops));
      std::fflush(stdout);
    };
  }
  auto server = sightline::server::IngestServer::start(options);
  if (!server) {
    spdlog::error("{}", server.error().message);
    return 1;
  }
  spdlog::info("ingesting domain {} partition '{}' into {}", options.domain_id, options.partition,
               db);
  if (progress) {
    std::printf("ready\n");
    std::fflush(stdout);
  }
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("signal {}: stopping", sig);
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
