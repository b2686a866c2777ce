// device_probe: known values on the device boundary's wire (issue 24; docs/devices.md,
// "Checked by"), for the checks by clients nobody here wrote (tests/system/device_wire_clients.sh)
// until a full boundary run (teleop-device and an endpoint) is checked the same way. On the
// follower side of pair 0 under /teleop, through the project's DeviceBus of the chosen
// transport, it waits (up to --wait-ms) for a remote reader of measured_js and of measured_cf,
// then publishes --count samples at 1 kHz of each: measured_js (joint1..joint3) and
// measured_cf (frame "base"), and one operating_state (ENABLED, homed). Each sample as it was
// written goes to stdout, one CSV line (probe_values()):
//   js,<stamp_ns>,<names ;-joined>,<p0>,<p1>,<p2>,<v0>,<v1>,<v2>,<e0>,<e1>,<e2>
//   cf,<stamp_ns>,<frame>,<fx>,<fy>,<fz>,<tx>,<ty>,<tz>
// Exit 0 when everything was published, 1 when no reader appeared, 2 for bad arguments.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace {

using namespace teleop::transport;

const std::vector<std::string> kNames = {"joint1", "joint2", "joint3"};
constexpr std::int64_t kStamp0 = 1'700'000'000'000'000'000;

DeviceJoints joints(int k) {
  DeviceJoints s;
  s.stamp_ns = kStamp0 + static_cast<std::int64_t>(k) * 1'000'000 + 7;
  s.n_position = s.n_velocity = s.n_effort = 3;
  for (std::size_t j = 0; j < 3; ++j) {
    const double i = static_cast<double>(j + 1);
    s.position[j] = 0.1 * i + 1e-3 * k;
    s.velocity[j] = -0.2 * i + 1e-4 * k;
    s.effort[j] = 0.5 * i - 1e-5 * k;
  }
  return s;
}

DeviceWrench wrench(int k) {
  DeviceWrench w;
  w.stamp_ns = kStamp0 + static_cast<std::int64_t>(k) * 1'000'000 + 11;
  w.force = {0.25 * k, -0.5 * k, 3.0};
  w.torque = {0.125, -0.0625 * k, 1e-3 * k};
  return w;
}

void print(const DeviceJoints& s) {
  std::printf("js,%lld,%s;%s;%s", static_cast<long long>(s.stamp_ns), kNames[0].c_str(),
              kNames[1].c_str(), kNames[2].c_str());
  for (const auto* a : {&s.position, &s.velocity, &s.effort})
    for (std::size_t j = 0; j < 3; ++j) std::printf(",%.17g", (*a)[j]);
  std::printf("\n");
}

void print(const DeviceWrench& w, const std::string& frame) {
  std::printf("cf,%lld,%s", static_cast<long long>(w.stamp_ns), frame.c_str());
  for (const auto* a : {&w.force, &w.torque})
    for (std::size_t j = 0; j < 3; ++j) std::printf(",%.17g", (*a)[j]);
  std::printf("\n");
}

std::string topic(const char* leaf) {
  return ros_to_dds_topic(device_topic("/teleop", 0, "follower", leaf));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"device_probe: known values on the device boundary's topics"};
  std::string transport = kCycloneDds;
  int domain = 0, count = 200, wait_ms = 10000;
  app.add_option("--transport", transport, "cyclonedds | fastdds");
  app.add_option("--domain", domain, "DDS domain id")->required();
  app.add_option("--count", count, "samples of each topic")->check(CLI::Range(1, 100000));
  app.add_option("--wait-ms", wait_ms, "how long to wait for the readers");
  CLI11_PARSE(app, argc, argv);
  try {
    std::shared_ptr<Bus> bus = make_bus(transport, BusOptions{domain, 8});
    DeviceBus& d = device_bus(*bus);
    const std::string frame = "base";
    auto js = d.joints_writer(topic(kMeasuredJs), kNames, DeviceQos::kSensorData);
    auto cf = d.wrench_writer(topic(kMeasuredCf), frame);
    auto os = d.operating_state_writer(topic(kOperatingState));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
    while (js->matched() == 0 || cf->matched() == 0) {
      if (std::chrono::steady_clock::now() >= deadline) {
        std::fprintf(stderr, "device_probe: no reader of %s and %s within %d ms\n",
                     topic(kMeasuredJs).c_str(), topic(kMeasuredCf).c_str(), wait_ms);
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    // Discovery is done both ways only a little after the writer matched.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    DeviceOperatingState st;
    st.stamp_ns = kStamp0;
    st.state = DeviceState::kEnabled;
    st.is_homed = true;
    os->publish(st);
    int failed = 0;
    for (int k = 0; k < count; ++k) {
      const DeviceJoints s = joints(k);
      const DeviceWrench w = wrench(k);
      failed += js->publish(s) ? 0 : 1;
      failed += cf->publish(w) ? 0 : 1;
      print(s);
      print(w, frame);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last samples leave
    if (failed != 0) std::fprintf(stderr, "device_probe: %d publishes refused\n", failed);
    return failed == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "device_probe: %s\n", e.what());
    return 2;
  }
}
