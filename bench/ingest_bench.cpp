// Sustained ingest of frontier summaries over DDS loopback into the server,
// with persistence (issue 5). A publisher process (this program, re-executed
// with --publisher) writes frontier updates at a set rate through the same
// Publication the agents use; this process runs the server's IngestServer
// (the code of `sightline-server`) on a real SQLite file and reports, every
// few seconds and at the end, what was offered, received, folded into the
// mission state and committed to the database, with its resident memory.
//
//   sightline-bench-ingest [--duration S] [--rate HZ] [--agents N]
//                          [--frontiers-per-agent N] [--domain D] [--dir DIR]
//
// Compare with ddsperf on the same configuration (docs/benchmarks.md).
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "sightline/api/dds.h"
#include "sightline/api/dds_config.h"
#include "sightline/api/messages.h"
#include "sightline/api/publication.h"
#include "sightline/server/ingest_server.h"

extern char** environ;

namespace {

using namespace sightline;
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct Options {
  double duration_s = 60.0;
  double rate_hz = 60000.0;  // 0: as fast as the writer goes
  int agents = 4;
  int frontiers_per_agent = 2000;
  int domain = -1;        // -1: from the process id (tests run side by side)
  std::string partition;  // the server's pid: runs never see each other
  std::string dir;
  bool publisher = false;
  std::string count_file;  // publisher: where to write how many it wrote
};

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Resident set size of this process, MB (/proc/self/statm, pages).
double rss_mb() {
  std::ifstream statm("/proc/self/statm");
  long size = 0;
  long resident = 0;
  statm >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / 1e6;
}

double cpu_seconds() {
  rusage u{};
  if (::getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  const auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec; };
  return s(u.ru_utime) + s(u.ru_stime);
}

// Frontier update `i`: version i / live + 1 of live frontier i mod live; a
// plausible summary (a 1.5 m^2 opening with an observer).
core::FrontierSummary frontier(std::uint64_t i, std::uint64_t live, int agents) {
  core::FrontierSummary f;
  const std::uint64_t n = i % live;
  f.owner = static_cast<core::AgentId>(n % static_cast<std::uint64_t>(agents));
  f.uid = n / static_cast<std::uint64_t>(agents) + 1;
  f.version = static_cast<std::uint32_t>(i / live + 1);
  const double k = static_cast<double>(n);
  f.gaussian.mean = core::Vec3(0.01 * k, 2.0 + 1e-6 * static_cast<double>(i), 0.5);
  f.gaussian.covariance = core::Mat3::Identity() * 0.2;
  f.area_m2 = 1.5;
  f.reward = 3.0;
  f.observer = core::Vec3(0.01 * k, 1.0, 0.0);
  f.anchor = n + 1;
  f.updated_s = 1e-4 * static_cast<double>(i);
  return f;
}

int run_publisher(const Options& o) {
  auto participant = api::Participant::create({static_cast<std::uint32_t>(o.domain), o.partition});
  if (!participant) {
    std::fprintf(stderr, "publisher: %s\n", participant.error().message.c_str());
    return 1;
  }
  auto pub = api::Publication<api::msg::FrontierSummary>::create(*participant);
  if (!pub) {
    std::fprintf(stderr, "publisher: %s\n", pub.error().message.c_str());
    return 1;
  }
  auto matched = pub->writer().wait_for_readers(1, Clock::now() + std::chrono::seconds(20));
  if (!matched || !*matched) {
    std::fprintf(stderr, "publisher: the server's reader did not match within 20 s\n");
    return 1;
  }
  const std::uint64_t live =
      static_cast<std::uint64_t>(o.agents) * static_cast<std::uint64_t>(o.frontiers_per_agent);
  std::uint64_t written = 0;
  const auto t0 = Clock::now();
  for (;;) {
    const double t = seconds_since(t0);
    if (t >= o.duration_s) break;
    // Paced: catch up to rate * t, in slices of at most 1 ms worth.
    const std::uint64_t due =
        o.rate_hz > 0 ? static_cast<std::uint64_t>(o.rate_hz * t) : written + 256;
    if (written >= due) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    for (; written < due; ++written) {
      if (auto s = pub->publish(frontier(written, live, o.agents)); !s) {
        std::fprintf(stderr, "publisher: write: %s\n", s.error().message.c_str());
        return 1;
      }
    }
  }
  (void)pub->writer().wait_for_acks(Clock::now() + std::chrono::seconds(10));
  std::ofstream(o.count_file) << written << "\n";
  return 0;
}

struct Sample {
  double t = 0;
  std::uint64_t received = 0;
  std::uint64_t folded = 0;
  std::uint64_t committed = 0;
  std::size_t queue = 0;
  double rss = 0;
};

Sample sample(const server::IngestServer& s, Clock::time_point t0) {
  const server::IngestStats st = s.stats();
  Sample out;
  out.t = seconds_since(t0);
  for (const auto& c : st.topics) {
    if (c.topic.find("frontier") != std::string::npos) out.received = c.accepted;
  }
  out.folded = st.fold.changes;
  out.committed = st.store.committed_ops;
  out.queue = st.store.queue_ops;
  out.rss = rss_mb();
  return out;
}

int run_server(const Options& o, const char* self) {
  const fs::path dir = o.dir.empty() ? fs::temp_directory_path() /
                                           ("sightline-bench-ingest-" + std::to_string(::getpid()))
                                     : fs::path(o.dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  const fs::path db = dir / "mission.db";
  fs::remove(db, ec);
  fs::remove(dir / "mission.db-wal", ec);
  fs::remove(dir / "mission.db-shm", ec);
  const fs::path count_file = dir / "published.txt";
  fs::remove(count_file, ec);

  server::IngestOptions io;
  io.db_path = db;
  io.domain_id = static_cast<std::uint32_t>(o.domain);
  io.partition = o.partition;
  auto server = server::IngestServer::start(std::move(io));
  if (!server) {
    std::fprintf(stderr, "server: %s\n", server.error().message.c_str());
    return 1;
  }
  const std::vector<std::string> args = {self,
                                         "--publisher",
                                         "--duration",
                                         std::to_string(o.duration_s),
                                         "--rate",
                                         std::to_string(o.rate_hz),
                                         "--agents",
                                         std::to_string(o.agents),
                                         "--frontiers-per-agent",
                                         std::to_string(o.frontiers_per_agent),
                                         "--domain",
                                         std::to_string(o.domain),
                                         "--partition",
                                         o.partition,
                                         "--count-file",
                                         count_file.string()};
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t child = 0;
  if (::posix_spawn(&child, self, nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "server: cannot start the publisher\n");
    return 1;
  }

  std::printf("| t (s) | received/s | folded/s | committed/s | queue (ops) | RSS (MB) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const auto t0 = Clock::now();
  const double cpu0 = cpu_seconds();
  std::vector<Sample> samples{sample(**server, t0)};
  int status = 0;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::seconds(1));  // a harness, not a test
    samples.push_back(sample(**server, t0));
    const Sample& a = samples[samples.size() - 2];
    const Sample& b = samples.back();
    if (samples.size() % 5 == 1) {
      const double dt = b.t - a.t;
      std::printf("| %.0f | %.0f | %.0f | %.0f | %zu | %.1f |\n", b.t,
                  static_cast<double>(b.received - a.received) / dt,
                  static_cast<double>(b.folded - a.folded) / dt,
                  static_cast<double>(b.committed - a.committed) / dt, b.queue, b.rss);
      std::fflush(stdout);
    }
    const pid_t w = ::waitpid(child, &status, WNOHANG);
    if (w == child) break;
    if (b.t > o.duration_s + 60.0) {
      std::fprintf(stderr, "server: the publisher did not finish\n");
      return 1;
    }
  }
  const Sample before_stop = samples.back();
  const auto stop_t0 = Clock::now();
  const storage::Status closed = (*server)->stop();
  const double drain_s = seconds_since(stop_t0);
  const server::IngestStats st = (*server)->stats();
  const double cpu = cpu_seconds() - cpu0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "server: the publisher failed\n");
    return 1;
  }
  std::uint64_t published = 0;
  std::ifstream(count_file) >> published;

  // Steady state: from 5 s in to the publisher's end.
  const Sample* from = &samples.front();
  for (const Sample& s : samples) {
    if (s.t >= 5.0) {
      from = &s;
      break;
    }
  }
  const double span = before_stop.t - from->t;
  const double total_s = before_stop.t + drain_s;
  std::uint64_t frontier_received = 0;
  for (const auto& c : st.topics) {
    if (c.topic.find("frontier") != std::string::npos) frontier_received = c.accepted;
  }
  std::printf("\n");
  std::printf("published                 %llu (%.0f/s offered)\n",
              static_cast<unsigned long long>(published),
              static_cast<double>(published) / o.duration_s);
  std::printf("received (validated)      %llu\n",
              static_cast<unsigned long long>(frontier_received));
  std::printf("folded into the state     %llu (stale %llu)\n",
              static_cast<unsigned long long>(st.fold.changes),
              static_cast<unsigned long long>(st.fold.stale_frontiers));
  std::printf("committed to SQLite       %llu operations in %llu transactions\n",
              static_cast<unsigned long long>(st.store.committed_ops),
              static_cast<unsigned long long>(st.store.transactions));
  std::printf("steady committed/s        %.0f (from %.0f s to %.0f s)\n",
              static_cast<double>(before_stop.committed - from->committed) / span, from->t,
              before_stop.t);
  std::printf("overall committed/s       %.0f (incl. %.2f s drain at stop)\n",
              static_cast<double>(st.store.committed_ops) / total_s, drain_s);
  std::printf("lost / failed batches     %llu / %llu\n",
              static_cast<unsigned long long>(st.store.lost_ops),
              static_cast<unsigned long long>(st.batches_failed));
  std::printf("max queue                 %zu operations\n", st.store.max_queue_ops_seen);
  std::printf("RSS at 10 s / end         %.1f / %.1f MB\n",
              samples[std::min<std::size_t>(10, samples.size() - 1)].rss, before_stop.rss);
  std::printf("server CPU                %.1f s (%.0f%% of one core)\n", cpu,
              100.0 * cpu / total_s);
  std::printf("database                  %.1f MB\n",
              static_cast<double>(fs::file_size(db, ec)) / 1e6);
  // The end state must hold the latest version of every frontier written
  // (reliable, keep-last-1: intermediate versions may be skipped, the last
  // never): a harness that cannot tell a broken ingest from a fast one is
  // no measurement.
  const std::uint64_t live =
      static_cast<std::uint64_t>(o.agents) * static_cast<std::uint64_t>(o.frontiers_per_agent);
  const auto state = (*server)->snapshot();
  std::uint64_t wrong = 0;
  for (std::uint64_t n = 0; n < std::min(live, published); ++n) {
    const std::uint64_t last = n + (published - 1 - n) / live * live;
    const core::FrontierSummary want = frontier(last, live, o.agents);
    const auto it = state->frontiers.find(core::key_of(want));
    if (it == state->frontiers.end() || it->second.version != want.version) ++wrong;
  }
  std::printf("end state                 %llu of %llu frontiers at their last version\n",
              static_cast<unsigned long long>(std::min(live, published) - wrong),
              static_cast<unsigned long long>(std::min(live, published)));
  if (wrong > 0 || st.store.lost_ops > 0 || st.batches_failed > 0) {
    std::fprintf(stderr, "server: data lost\n");
    return 1;
  }
  if (!closed) {
    std::fprintf(stderr, "server: close: %s\n", closed.error().message.c_str());
    return 1;
  }
  if (o.dir.empty()) fs::remove_all(dir, ec);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Sustained DDS ingest of frontier summaries into the server (issue 5)"};
  app.add_option("--duration", o.duration_s, "seconds of publishing")
      ->check(CLI::Range(1.0, 3600.0));
  app.add_option("--rate", o.rate_hz, "offered frontier updates per second; 0: unpaced")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--agents", o.agents, "owners")->check(CLI::Range(1, 64));
  app.add_option("--frontiers-per-agent", o.frontiers_per_agent, "live frontiers each")
      ->check(CLI::Range(1, 100000));
  app.add_option("--domain", o.domain, "DDS domain id (default: from the process id)")
      ->check(CLI::Range(0, 230));
  app.add_option("--dir", o.dir, "keep the database here (default: a temporary directory)");
  app.add_flag("--publisher", o.publisher)->group("");
  app.add_option("--count-file", o.count_file)->group("");
  app.add_option("--partition", o.partition)->group("");
  CLI11_PARSE(app, argc, argv);
  if (auto cfg = api::ensure_dds_config(); !cfg) {
    std::fprintf(stderr, "%s\n", cfg.error().message.c_str());
    return 1;
  }
  if (o.publisher) return run_publisher(o);
  if (o.domain < 0) o.domain = static_cast<int>(::getpid() % 231);
  if (o.partition.empty()) o.partition = "sightline-bench-ingest-" + std::to_string(::getpid());
  return run_server(o, "/proc/self/exe");
}
