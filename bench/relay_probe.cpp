// relay_probe: the bare two-hop DDS path of the runtime, without the runtime. Three
// processes, as leader -> channel -> follower:
//   source  publishes a 2-joint WireState at a fixed rate (absolute CLOCK_MONOTONIC
//           deadlines, like an endpoint's loop) with t_send_ns = CLOCK_REALTIME at publish;
//   relay   republishes every sample it receives from its listener (like the channel's
//           zero-delay fast path, without queue, loss model or statistics);
//   sink    records t_receive - t_send of every sample and prints the percentiles as JSON.
// It uses the project's own transport (teleop::transport::make_dds_bus: the IDL type,
// the state QoS, a pair partition) and the programs' real-time set-up (enter_realtime,
// promote_dds_receive_threads), so the difference between its figure and the runtime's
// zero-delay latency is what the endpoint and channel programs add, and the difference
// between its figure and the ddsperf round trip is a third process and our type and QoS.
// A benchmark tool (bench/runtime_bench.sh runs it), not part of the product.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "teleop/runtime/program.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::kExitDds;
using teleop::kExitOk;
using teleop::kExitUsage;
namespace transport = teleop::transport;

constexpr const char* kProgram = "relay_probe";
constexpr const char* kInTopic = "teleop/probe/in";
constexpr const char* kOutTopic = "teleop/probe/out";

struct Options {
  std::string role;
  int domain = -1;
  double rate_hz = 1000.0;
  long samples = 10000;
  long warmup = 500;
  int rt_priority = 0;
  int rx_priority = -1;
  double match_timeout = 10.0;
  double timeout = 120.0;
};

// Waits until matched() > 0 or the timeout; false on timeout or stop.
template <class F>
bool wait_matched(F matched, double timeout_s, const std::atomic<bool>& stop) {
  const std::int64_t end =
      teleop::runtime::monotonic_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
  while (matched() == 0) {
    if (stop.load() || teleop::runtime::monotonic_ns() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

double percentile(const std::vector<double>& sorted, double p) {
  const auto i = static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

// Cyclone's receive threads to the programs' priority; says so if none was found. Call it
// after a match, as the programs do: the threads name themselves only once running.
bool has_dds_receive_thread() {
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (std::getline(comm, name) && (name == "recv" || name == "recvUC" || name == "recvMC"))
      return true;
  }
  return false;
}

void promote_receive_threads(const Options& o) {
  const int prio = teleop::runtime::receive_priority(o.rt_priority, o.rx_priority);
  if (prio <= 0 || teleop::runtime::promote_dds_receive_threads(kProgram, prio, false) > 0) return;
  // None promoted: refused (promote_threads warned with the reason), or none found at all
  // (bench/smoke_test.sh fails on the second: the probe would not measure what it says).
  if (!has_dds_receive_thread())
    std::cerr << kProgram << ": warning: no DDS receive thread found to run at SCHED_FIFO " << prio
              << "\n";
  else
    std::cerr << kProgram << ": warning: SCHED_FIFO " << prio
              << " refused for the DDS receive threads; they run with normal scheduling\n";
}

int run_source(transport::Bus& bus, const Options& o, const std::atomic<bool>& stop) {
  auto w = bus.state_writer(kInTopic, transport::pair_partition(0));
  if (!wait_matched([&] { return w->matched(); }, o.match_timeout, stop)) {
    std::cerr << kProgram << ": source: no relay matched within " << o.match_timeout << " s\n";
    return kExitDds;
  }
  promote_receive_threads(o);
  teleop::runtime::enter_realtime(kProgram, o.rt_priority, false);
  // Discovery of the relay's writer by the sink takes a moment after we matched.
  teleop::runtime::sleep_until_monotonic(teleop::runtime::monotonic_ns() + 1'000'000'000, &stop);
  transport::WireState s;
  s.role = transport::kWireLeader;
  s.mode = transport::kWireEngaged;
  s.n_joints = 2;
  const auto period = static_cast<std::int64_t>(1e9 / o.rate_hz);
  // Enough for the sink to collect warmup + samples with some loss, then stop.
  const long total = (o.warmup + o.samples) * 11 / 10 + 100;
  std::int64_t deadline = teleop::runtime::monotonic_ns() + period;
  for (long i = 0; i < total && !stop.load(); ++i, deadline += period) {
    teleop::runtime::sleep_until_monotonic(deadline, &stop);
    s.seq = i;
    s.q[0] = 1e-3 * static_cast<double>(i);
    s.t_send_ns = teleop::runtime::realtime_ns();
    w->publish(s);
  }
  return kExitOk;
}

int run_relay(transport::Bus& bus, const Options& o, const std::atomic<bool>& stop) {
  auto w = bus.state_writer(kOutTopic, transport::pair_partition(0));
  transport::StateWriter* out = w.get();
  auto r = bus.state_reader(kInTopic, transport::pair_partition(0),
                            [out](const transport::WireState& s) { out->publish(s); });
  if (!wait_matched([&] { return r->matched(); }, o.timeout, stop)) {
    std::cerr << kProgram << ": relay: no source matched within " << o.timeout << " s\n";
    return kExitDds;
  }
  promote_receive_threads(o);
  const std::int64_t end =
      teleop::runtime::monotonic_ns() + static_cast<std::int64_t>(o.timeout * 1e9);
  while (!stop.load() && teleop::runtime::monotonic_ns() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return kExitOk;
}

int run_sink(transport::Bus& bus, const Options& o, const std::atomic<bool>& stop) {
  const auto capacity = static_cast<std::size_t>(o.warmup + o.samples);
  std::vector<double> lat_us(capacity, 0.0);  // touched now, not in the listener
  std::atomic<std::size_t> n{0};
  auto r =
      bus.state_reader(kOutTopic, transport::pair_partition(0), [&](const transport::WireState& s) {
        const std::size_t i = n.load(std::memory_order_relaxed);
        if (i >= capacity) return;
        lat_us[i] = 1e-3 * static_cast<double>(s.t_receive_ns - s.t_send_ns);
        n.store(i + 1, std::memory_order_release);
      });
  if (!wait_matched([&] { return r->matched(); }, o.timeout, stop)) {
    std::cerr << kProgram << ": sink: no relay matched within " << o.timeout << " s\n";
    return kExitDds;
  }
  promote_receive_threads(o);
  const std::int64_t end =
      teleop::runtime::monotonic_ns() + static_cast<std::int64_t>(o.timeout * 1e9);
  while (n.load(std::memory_order_acquire) < capacity) {
    if (stop.load() || teleop::runtime::monotonic_ns() > end) {
      std::cerr << kProgram << ": sink: " << n.load() << " of " << capacity << " samples within "
                << o.timeout << " s\n";
      return kExitDds;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.reset();  // no more listener calls
  std::vector<double> v(lat_us.begin() + o.warmup, lat_us.end());
  std::sort(v.begin(), v.end());
  std::printf(
      "{\"samples\": %zu, \"rate_hz\": %.1f, \"rt_priority\": %d, \"rx_priority\": %d, "
      "\"p50_us\": %.2f, \"p90_us\": %.2f, \"p99_us\": %.2f, \"max_us\": %.2f}\n",
      v.size(), o.rate_hz, o.rt_priority,
      teleop::runtime::receive_priority(o.rt_priority, o.rx_priority), percentile(v, 0.5),
      percentile(v, 0.9), percentile(v, 0.99), v.back());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "bare two-hop DDS relay on the project's transport: source -> relay -> sink, one "
      "process each; the sink prints the one-way latency percentiles as JSON"};
  app.add_option("role", o.role, "source, relay or sink")
      ->required()
      ->check(CLI::IsMember({"source", "relay", "sink"}));
  app.add_option("--domain", o.domain, "DDS domain id")->required()->check(CLI::Range(0, 230));
  app.add_option("--rate", o.rate_hz, "source: publishing rate in Hz (default 1000)")
      ->check(CLI::Range(1.0, 100000.0));
  app.add_option("--samples", o.samples,
                 "sink: samples to measure after the warm-up (default 10000)")
      ->check(CLI::Range(1L, 100'000'000L));
  app.add_option("--warmup", o.warmup, "sink: first samples not counted (default 500)")
      ->check(CLI::Range(0L, 100'000'000L));
  app.add_option("--rt-priority", o.rt_priority,
                 "SCHED_FIFO priority of the source's loop, as the programs' --rt-priority "
                 "(default 0: normal scheduling)")
      ->check(CLI::Range(0, 99));
  app.add_option("--rx-priority", o.rx_priority,
                 "SCHED_FIFO priority of Cyclone's receive threads, as the programs' "
                 "(default: --rt-priority)")
      ->check(CLI::Range(0, 99));
  app.add_option("--match-timeout", o.match_timeout, "source: s to wait for the relay (default 10)")
      ->check(CLI::PositiveNumber);
  app.add_option("--timeout", o.timeout, "relay: run time; sink: give up after (s, default 120)")
      ->check(CLI::PositiveNumber);
  app.footer(
      "Start relay and sink, then source, with the same --domain and CYCLONEDDS_URI "
      "(bench/runtime_bench.sh does). The source sends (warmup + samples) x 1.1 + 100 "
      "samples. Exit: 0 done, 2 bad command line, 3 DDS failure or no peer / too few "
      "samples in time.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  try {
    teleop::runtime::check_dds_environment();
  } catch (const teleop::InputError& e) {
    std::cerr << kProgram << ": " << e.what() << "\n";
    return kExitUsage;
  }
  const std::atomic<bool>& stop = teleop::runtime::install_stop_signals();
  try {
    std::unique_ptr<transport::Bus> bus = transport::make_dds_bus({o.domain, 8});
    if (o.role == "source") return run_source(*bus, o, stop);
    if (o.role == "relay") return run_relay(*bus, o, stop);
    return run_sink(*bus, o, stop);
  } catch (const std::exception& e) {
    std::cerr << kProgram << ": " << e.what() << "\n";
    return kExitDds;
  }
}
