// device_injector: an endpoint's end of one side's device boundary that also forges commands
// (docs/devices.md, "Safety"; tests/system/test_device_runs.cpp). It reads the device's
// measured_js and, at 1 kHz for `--duration` s, sends from one writer a valid effort command
// (`--effort` N·m on every joint, echoing the newest state's stamp), and every `--every`-th
// tick one forged command of each class:
//
//   size           from the valid writer: dof + 1 efforts
//   non_finite     from the valid writer: a NaN effort
//   names          from a writer made with other joint names
//   second_sender  from a second writer: a plausible command while the first is live
//
// Every forged command carries the marker effort 3.33 N·m, so that the test can check that
// none was ever applied (the device's <side>-device.csv).
//
//   device_injector --domain N --side leader|follower [--pair P] [--dof n] [--duration S]
//                   [--every K] [--effort E] [--transport cyclonedds|fastdds]
// Prints "<class> <sent>" per line and "valid <sent>". Exit 0, or 3 if no device matched
// within 10 s.

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport_factory.hpp"

using namespace teleop::transport;

namespace {

constexpr double kMarker = 3.33;  // N·m: no applied effort may ever be this

std::int64_t realtime_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Options {
  int domain = -1;
  std::string side = "follower";
  std::uint32_t pair = 0;
  int dof = 2;
  double duration = 2.0;
  int every = 10;
  double effort = 0.1;
  std::string transport = "cyclonedds";
};

std::vector<std::string> names(int dof, const char* prefix) {
  std::vector<std::string> v;
  for (int i = 1; i <= dof; ++i) v.push_back(prefix + std::to_string(i));
  return v;
}

DeviceJoints command(std::int64_t stamp, int dof, double e) {
  DeviceJoints c;
  c.stamp_ns = stamp;
  c.n_effort = dof;
  for (int i = 0; i < dof; ++i) c.effort[static_cast<std::size_t>(i)] = e;
  return c;
}

int run(const Options& o) {
  const std::shared_ptr<Bus> bus(make_bus(o.transport, BusOptions(o.domain)));
  DeviceBus& dev = device_bus(*bus);
  const auto topic = [&](const char* leaf) {
    return ros_to_dds_topic(device_topic("/teleop", o.pair, o.side, leaf));
  };
  std::mutex mu;
  std::int64_t newest = 0;
  std::atomic<long> states{0};
  const auto reader =
      dev.joints_reader(topic(kMeasuredJs), {}, DeviceQos::kSensorData, [&](const DeviceJoints& s) {
        std::lock_guard<std::mutex> lock(mu);
        newest = std::max(newest, s.stamp_ns);
        ++states;
      });
  const std::vector<std::string> model = names(o.dof, "joint");
  const auto valid = dev.joints_writer(topic(kServoJf), model, DeviceQos::kSensorData);
  const auto renamed =
      dev.joints_writer(topic(kServoJf), names(o.dof, "other"), DeviceQos::kSensorData);
  const auto second = dev.joints_writer(topic(kServoJf), model, DeviceQos::kSensorData);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (states.load() == 0 || valid->matched() == 0) {
    if (std::chrono::steady_clock::now() > until) {
      std::fprintf(stderr, "device_injector: no device on %s\n", topic(kMeasuredJs).c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  long sent[5] = {};
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0;; ++k) {
    const auto at = t0 + std::chrono::milliseconds(k);
    if (at > t0 + std::chrono::milliseconds(static_cast<long>(o.duration * 1e3))) break;
    std::this_thread::sleep_until(at);
    std::int64_t stamp = 0;
    {
      std::lock_guard<std::mutex> lock(mu);
      stamp = newest;
    }
    sent[4] += valid->publish(command(stamp, o.dof, o.effort)) ? 1 : 0;
    // The forgeries once the valid writer is the device's accepted sender.
    if (k < 100 || k % o.every != 0) continue;
    DeviceJoints bad = command(stamp, o.dof + 1, kMarker);
    sent[0] += valid->publish(bad) ? 1 : 0;
    bad = command(stamp, o.dof, kMarker);
    bad.effort[0] = std::numeric_limits<double>::quiet_NaN();
    sent[1] += valid->publish(bad) ? 1 : 0;
    sent[2] += renamed->publish(command(stamp, o.dof, kMarker)) ? 1 : 0;
    sent[3] += second->publish(command(realtime_now(), o.dof, kMarker)) ? 1 : 0;
  }
  const char* classes[5] = {"size", "non_finite", "names", "second_sender", "valid"};
  for (int i = 0; i < 5; ++i) std::printf("%s %ld\n", classes[i], sent[i]);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("device_injector: forged effort commands for teleop-device");
  Options o;
  app.add_option("--domain", o.domain)->required();
  app.add_option("--side", o.side)->check(CLI::IsMember({"leader", "follower"}));
  app.add_option("--pair", o.pair);
  app.add_option("--dof", o.dof)->check(CLI::Range(1, kMaxJoints - 1));
  app.add_option("--duration", o.duration);
  app.add_option("--every", o.every)->check(CLI::PositiveNumber);
  app.add_option("--effort", o.effort);
  app.add_option("--transport", o.transport);
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "device_injector: %s\n", e.what());
    return 3;
  }
}
