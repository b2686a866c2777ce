#pragma once
// What the transport tests share (test_dds_transport, test_fastdds_transport): a state
// sample with distinct values per field and per sample, so that a swapped, stale or
// truncated field shows, and a field-by-field comparison.

#include <gtest/gtest.h>

#include <cstdint>

#include "teleop/transport/transport.hpp"

namespace teleop::testing {

inline transport::WireState make_sample(std::uint32_t pair, std::uint8_t role, std::int64_t seq,
                                        int dof, int n_force = 3) {
  transport::WireState s;
  s.pair = pair;
  s.role = role;
  s.session = 0x1234'5678'9abc'def0ULL + role;
  s.seq = seq;
  s.t_send_ns = 1'700'000'000'000'000'000 + seq * 1'000'000 + role;
  s.echo_seq = seq - 3;
  s.echo_t_send_ns = 1'600'000'000'000'000'000 + seq * 7;
  s.echo_hold_ns = 250'000 + seq;
  s.mode = static_cast<std::uint8_t>(1 + seq % 3);
  s.n_joints = dof;
  s.n_force = n_force;
  s.energy = 0.125 * static_cast<double>(seq) + 1e-12;
  for (int i = 0; i < dof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // Not round numbers: every bit of the mantissa has to survive the wire.
    s.q[k] = 0.01 * static_cast<double>(seq) + i + 0.1 * role + 1e-13;
    s.qd[k] = -0.5 * static_cast<double>(seq) - i / 3.0;
    s.tau[k] = 1e-3 * static_cast<double>(seq * (i + 1)) / 7.0;
    s.wave[k] = 0.3 * static_cast<double>(seq) - i / 11.0 + 1e-14;
  }
  for (int i = 0; i < n_force; ++i)
    s.force[static_cast<std::size_t>(i)] = 10.0 * static_cast<double>(seq) + i / 9.0 + role;
  return s;
}

inline void expect_equal(const transport::WireState& a, const transport::WireState& b) {
  EXPECT_EQ(a.pair, b.pair);
  EXPECT_EQ(a.wire_version, b.wire_version);
  EXPECT_EQ(a.energy, b.energy);
  EXPECT_EQ(a.role, b.role);
  EXPECT_EQ(a.session, b.session);
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.t_send_ns, b.t_send_ns);
  EXPECT_EQ(a.echo_seq, b.echo_seq);
  EXPECT_EQ(a.echo_t_send_ns, b.echo_t_send_ns);
  EXPECT_EQ(a.echo_hold_ns, b.echo_hold_ns);
  EXPECT_EQ(a.mode, b.mode);
  ASSERT_EQ(a.n_joints, b.n_joints);
  ASSERT_EQ(a.n_force, b.n_force);
  for (std::size_t i = 0; i < static_cast<std::size_t>(a.n_joints); ++i) {
    EXPECT_EQ(a.q[i], b.q[i]) << "q[" << i << "]";
    EXPECT_EQ(a.qd[i], b.qd[i]) << "qd[" << i << "]";
    EXPECT_EQ(a.tau[i], b.tau[i]) << "tau[" << i << "]";
    EXPECT_EQ(a.wave[i], b.wave[i]) << "wave[" << i << "]";
  }
  for (std::size_t i = 0; i < static_cast<std::size_t>(a.n_force); ++i)
    EXPECT_EQ(a.force[i], b.force[i]) << "force[" << i << "]";
}

}  // namespace teleop::testing
