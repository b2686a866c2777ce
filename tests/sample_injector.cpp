// sample_injector: a misbehaving publisher for the runtime's rejection test (issue 3,
// "A test publisher injects bad samples"). It publishes, on the topics the endpoints read,
// state samples that every endpoint must reject: NaN, wrong DOF, wrong pair, old seq,
// joint limits exceeded, and wrong role; each kind `--count` times at 100 Hz, then prints
// how many of each it sent. Marker values (3.33 rad, within the joint limits, and 10 rad) let the
// test check that none of them ever reached a controller.
//   sample_injector --domain N --pair P --dof n --count C [--delay-start S]

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>

#include "teleop/transport/dds_state_link.hpp"

using namespace teleop::transport;

int main(int argc, char** argv) {
  CLI::App app("sample_injector: publishes invalid state samples for the rejection test");
  int domain = -1, dof = 2, count = 20;
  unsigned pair = 0;
  double delay_start = 0.0;
  app.add_option("--domain", domain)->required();
  app.add_option("--pair", pair);
  app.add_option("--dof", dof);
  app.add_option("--count", count);
  app.add_option("--delay-start", delay_start, "s to sleep after matching before injecting");
  CLI11_PARSE(app, argc, argv);
  try {
    auto bus = make_dds_bus({domain, 8});
    // To the follower (as if from the leader) and to the leader (as if from the follower).
    // In the pair's partition, where the endpoints read (the wrong-pair samples too).
    auto to_follower = bus->state_writer(kLeaderDelayedTopic, pair_partition(pair));
    auto to_leader = bus->state_writer(kFollowerDelayedTopic, pair_partition(pair));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (to_follower->matched() == 0 || to_leader->matched() == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        std::fprintf(stderr, "sample_injector: no endpoint matched\n");
        return 3;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_start));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    int sent[6] = {0, 0, 0, 0, 0, 0};
    const char* names[6] = {"non_finite", "dof", "pair", "old_seq", "joint_limits", "role"};
    for (int i = 0; i < count; ++i) {
      for (int kind = 0; kind < 6; ++kind) {
        for (int side = 0; side < 2; ++side) {
          WireState s;
          s.pair = pair;
          s.role = side == 0 ? kWireLeader : kWireFollower;  // the role the receiver expects
          s.seq = 1'000'000'000 + i;  // newer than anything real, except for old_seq
          s.t_send_ns = 1;
          s.echo_seq = -1;
          s.mode = kWireEngaged;
          s.n_joints = dof;
          s.n_force = 1;
          for (int j = 0; j < dof; ++j) s.q[static_cast<std::size_t>(j)] = 3.33;
          switch (kind) {
            case 0:
              s.q[0] = nan;
              break;
            case 1:
              s.n_joints = dof + 1;
              break;
            case 2:
              s.pair = pair + 7;
              break;
            case 3:
              s.seq = -5;
              break;  // older than any sample the receiver accepts
            case 4:
              s.q[0] = 10.0;
              s.qd[0] = 1e3;
              break;
            case 5:
              s.role = side == 0 ? kWireFollower : kWireLeader;
              break;
          }
          (side == 0 ? to_follower : to_leader)->publish(s);
        }
        ++sent[kind];
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    for (int kind = 0; kind < 6; ++kind) std::printf("%s %d\n", names[kind], sent[kind]);
  } catch (const DdsError& e) {
    std::fprintf(stderr, "sample_injector: %s\n", e.what());
    return 3;
  }
  return 0;
}
