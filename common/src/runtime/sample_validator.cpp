#include "teleop/runtime/sample_validator.hpp"

#include <cmath>

namespace teleop::runtime {

const char* reject_reason_name(RejectReason r) {
  switch (r) {
    case RejectReason::kPair:
      return "pair";
    case RejectReason::kRole:
      return "role";
    case RejectReason::kDof:
      return "dof";
    case RejectReason::kNonFinite:
      return "non_finite";
    case RejectReason::kJointLimits:
      return "joint_limits";
    case RejectReason::kOldSeq:
      return "old_seq";
    case RejectReason::kCount:
      break;
  }
  return "?";
}

bool SampleValidator::accept(const transport::WireState& s) noexcept {
  if (s.pair != pair_) return reject(RejectReason::kPair);
  if (s.role != role_) return reject(RejectReason::kRole);
  if (s.n_joints != dof_) return reject(RejectReason::kDof);
  for (int i = 0; i < dof_; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (!std::isfinite(s.q[j]) || !std::isfinite(s.qd[j]) || !std::isfinite(s.tau[j]))
      return reject(RejectReason::kNonFinite);
  }
  for (int i = 0; i < s.n_force; ++i)
    if (!std::isfinite(s.force[static_cast<std::size_t>(i)]))
      return reject(RejectReason::kNonFinite);
  for (int i = 0; i < dof_; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (std::fabs(s.q[j]) > q_lim_ || std::fabs(s.qd[j]) > qd_lim_)
      return reject(RejectReason::kJointLimits);
  }
  if (s.seq <= last_seq_) return reject(RejectReason::kOldSeq);
  last_seq_ = s.seq;
  return true;
}

std::uint64_t SampleValidator::rejected() const noexcept {
  std::uint64_t n = 0;
  for (int r = 1; r < static_cast<int>(RejectReason::kCount); ++r)
    n += counts_[static_cast<std::size_t>(r)];
  return n;
}

}  // namespace teleop::runtime
