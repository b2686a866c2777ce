// `teleop record`: joins a running deployment on its DDS domain and writes every sample of
// every topic to an MCAP file (docs/recording.md). `teleop record --check FILE` reads a
// recording back with the project's reader.
#include <dirent.h>
#include <sched.h>
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "teleop/mcap/mcap_reader.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/runtime/recorder.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCmd = "teleop record";

struct RecordOptions : JoinOptions {
  std::string out;
  int chunk_ms = 500;
  std::size_t queue = 16384;
  int rt_priority = 0;  // --rt-priority: SCHED_FIFO for every thread; 0 = normal scheduling
  std::string check;    // --check FILE
};

std::atomic<bool> g_stop{false};
extern "C" void on_record_signal(int) { g_stop.store(true); }

int run_check(const std::string& path) {
  const mcap::ReadResult r = mcap::read_mcap_file(path, {});
  for (const auto& [id, c] : r.channels) {
    const auto it = r.counts.find(id);
    std::printf("%8llu  %s\n",
                static_cast<unsigned long long>(it == r.counts.end() ? 0 : it->second),
                c.topic.c_str());
  }
  std::printf("%s: profile %s, %llu messages in %u chunks, %s\n", path.c_str(), r.profile.c_str(),
              static_cast<unsigned long long>(r.messages), r.chunks,
              r.summary ? "summary and CRCs verified" : "no summary");
  if (r.ok()) return kExitOk;
  std::cerr << kCmd << ": " << path << ": " << r.error << "\n";
  // What a crash or a full disk cost: the records after the last complete one.
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (!ec && r.complete_bytes > 0)
    std::cerr << kCmd << ": " << path << ": readable up to offset " << r.complete_bytes << " ("
              << r.messages << " messages in " << r.chunks << " chunks); the "
              << size - std::min<std::uint64_t>(size, r.complete_bytes)
              << " bytes after it are lost\n";
  return kExitUsage;
}

void print_report(const runtime::RecorderReport& r, const std::string& out) {
  std::uint64_t received = 0, dropped = 0, missed = 0;
  std::fprintf(stderr, "%s: %-44s %10s %10s %8s\n", kCmd, "channel", "received", "written",
               "dropped");
  for (const runtime::RecordedChannel& c : r.channels) {
    if (!c.unavailable.empty())
      std::fprintf(stderr, "%s: %s not recorded: %s\n", kCmd, c.topic.c_str(),
                   c.unavailable.c_str());
    if (c.boundary && c.received == 0) continue;  // no device there (or no endpoint)
    std::fprintf(stderr, "%s: %-44s %10llu %10llu %8llu\n", kCmd, c.topic.c_str(),
                 static_cast<unsigned long long>(c.received),
                 static_cast<unsigned long long>(c.written),
                 static_cast<unsigned long long>(c.dropped));
    received += c.received;
    dropped += c.dropped;
    missed += c.missed;
  }
  std::fprintf(stderr,
               "%s: wrote %s: %llu messages in %llu chunks, %llu bytes; %llu of %llu "
               "received samples lost (queue full or file error)\n",
               kCmd, out.c_str(), static_cast<unsigned long long>(r.messages),
               static_cast<unsigned long long>(r.chunks), static_cast<unsigned long long>(r.bytes),
               static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(received));
  std::fprintf(stderr,
               "%s: %llu samples of the state topics never reached the recorder (gaps in the "
               "senders' seqs: dropped by DDS for this best-effort reader, or upstream)\n",
               kCmd, static_cast<unsigned long long>(missed));
}

/// A path the recording cannot be written to, checked before joining the domain: "" if
/// none found (the writer still reports what open(2) says).
std::string out_problem(const std::string& out) {
  std::error_code ec;
  if (fs::is_directory(out, ec)) return out + ": is a directory (expected a file path)";
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent, ec))
    return out + ": its folder " + parent.string() + " does not exist";
  return {};
}

// --rt-priority P: SCHED_FIFO P for the main thread before the bus and the recorder exist,
// so that every thread they start (DDS's receive threads, the writer thread) inherits it.
// Without the rights the recording goes on with normal scheduling, as the programs do.
void enter_priority(int priority) {
  if (priority <= 0) return;
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
    std::fprintf(stderr, "%s: warning: SCHED_FIFO %d: %s; recording with normal scheduling\n", kCmd,
                 priority, std::strerror(errno));
}

// "scheduling: 9 of 9 threads SCHED_FIFO 10": this process's threads as the kernel has them
// now (sched_getscheduler of each /proc/self/task entry), so a log says what was obtained.
void print_scheduling(int priority) {
  int threads = 0, fifo = 0;
  if (DIR* d = opendir("/proc/self/task")) {
    while (const dirent* e = readdir(d)) {
      if (e->d_name[0] == '.') continue;
      const pid_t tid = static_cast<pid_t>(std::atoi(e->d_name));
      sched_param sp{};
      ++threads;
      if (sched_getscheduler(tid) == SCHED_FIFO && sched_getparam(tid, &sp) == 0 &&
          sp.sched_priority == priority)
        ++fifo;
    }
    closedir(d);
  }
  if (priority > 0)
    std::fprintf(stderr, "%s: scheduling: %d of %d threads SCHED_FIFO %d\n", kCmd, fifo, threads,
                 priority);
  else
    std::fprintf(stderr, "%s: scheduling: normal (SCHED_OTHER), %d threads\n", kCmd, threads);
}

/// What --security's identity must be allowed for the recording to start: the state, status
/// and statistics topics. The boundary's rt/ topics are read if the permissions allow them
/// (a recorder's identity issued before they were recorded does not), else reported missing.
std::vector<security::TopicAccess> needed_access(const std::vector<std::uint32_t>& pairs) {
  std::vector<security::TopicAccess> v;
  for (const security::TopicAccess& a : security::recorder_access(pairs))
    if (a.topic.rfind("rt/", 0) != 0) v.push_back(a);
  return v;
}

void wait_until_stopped(double duration) {
  struct sigaction sa {};
  sa.sa_handler = on_record_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration);
  while (!g_stop.load() && (duration <= 0 || std::chrono::steady_clock::now() < end))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

int run_record(RecordOptions o) {
  if (!o.check.empty()) return run_check(o.check);
  if (o.domain < 0 || o.out.empty()) {
    std::cerr << kCmd << ": --domain N and --out FILE.mcap are required (or --check FILE)\n";
    return kExitUsage;
  }
  if (const std::string p = out_problem(o.out); !p.empty()) {
    std::cerr << kCmd << ": --out " << p << "\n";
    return kExitUsage;
  }
  if (o.pairs.empty()) o.pairs.push_back(0);
  enter_priority(o.rt_priority);
  std::unique_ptr<transport::Bus> bus;
  try {
    bus = runtime::make_program_bus(kCmd, o.transport, o.security, o.domain, 64, o.identity,
                                    needed_access(o.pairs));
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitDds;
  }
  runtime::RecorderOptions ro;
  ro.out = o.out;
  ro.pairs = o.pairs;
  ro.ros_namespace = o.ros_namespace;
  ro.queue_capacity = o.queue;
  ro.chunk_period = std::chrono::milliseconds(o.chunk_ms);
  std::unique_ptr<runtime::Recorder> rec;
  try {
    rec = std::make_unique<runtime::Recorder>(*bus, ro);
  } catch (const mcap::McapError& e) {
    std::cerr << kCmd << ": --out " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitDds;
  }
  std::fprintf(stderr, "%s: recording DDS domain %d (%s) to %s\n", kCmd, o.domain,
               o.transport.c_str(), o.out.c_str());
  wait_until_stopped(o.duration);
  print_scheduling(o.rt_priority);
  rec->stop();
  const runtime::RecorderReport r = rec->report();
  print_report(r, o.out);
  if (r.error.empty()) return kExitOk;
  std::cerr << kCmd << ": " << r.error << "; the file is readable up to its last chunk\n";
  return kExitFailure;
}

}  // namespace

Action add_record_command(CLI::App& app) {
  auto o = std::make_shared<RecordOptions>();
  add_join_options(app, *o, "record");
  app.add_option("--out", o->out, "the MCAP file to write");
  app.add_option("--chunk-ms", o->chunk_ms, "close a chunk (write it to disk) every so many ms")
      ->check(CLI::Range(10, 60000));
  app.add_option("--queue", o->queue, "samples queued between the DDS threads and the writer")
      ->check(CLI::Range(16, 1 << 22));
  app.add_option("--rt-priority", o->rt_priority,
                 "SCHED_FIFO priority of every thread of the recorder, 1..99 (below the "
                 "programs' 80); 0 = normal scheduling (the default)")
      ->check(CLI::Range(0, 99));
  app.add_option("--check", o->check, "read FILE.mcap back and verify it (exit 2 if invalid)");
  return [o] { return run_record(*o); };
}

}  // namespace teleop::tools
