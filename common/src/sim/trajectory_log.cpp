#include "teleop/sim/trajectory_log.hpp"

#include <charconv>
#include <cstdio>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::sim {

Columns::Columns(int n) : dof(n) {
  int c = 0;
  auto group = [&](const char* stem, int size) {
    const int first = c;
    for (int i = 1; i <= size; ++i) names.push_back(std::string(stem) + "_" + std::to_string(i));
    c += size;
    return first;
  };
  names.push_back("t");
  t = c++;
  ql = group("ql", n);
  dql = group("dql", n);
  qf = group("qf", n);
  dqf = group("dqf", n);
  ql_rx = group("ql_rx", n);
  qf_rx = group("qf_rx", n);
  taul = group("taul", n);
  tauf = group("tauf", n);
  for (const char* s : {"fe", "fe_meas", "d_fwd", "d_bwd", "e_follower", "e_leader"})
    names.push_back(s);
  fe = c++;
  fe_meas = c++;
  d_fwd = c++;
  d_bwd = c++;
  e_follower = c++;
  e_leader = c++;
  xil = group("xil", n);
  xif = group("xif", n);
  count = c;
}

void append_number(std::string& out, double v, int precision) {
  char buf[40];
  auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  out.append(buf, r.ptr);
}

void TrajectoryLog::write_csv(const std::string& path) const {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw RunError(path + ": cannot open for writing");
  std::string buf;
  for (size_t i = 0; i < cols_.names.size(); ++i) {
    if (i) buf += ',';
    buf += cols_.names[i];
  }
  buf += '\n';
  const size_t n = rows();
  bool ok = true;  // a failed write (a full disk) fails the whole file
  for (size_t r = 0; r < n && ok; ++r) {
    const double* row = this->row(r);
    for (int c = 0; c < cols_.count; ++c) {
      if (c) buf += ',';
      append_number(buf, row[c]);
    }
    buf += '\n';
    if (buf.size() > (1u << 20)) {
      ok = std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
      buf.clear();
    }
  }
  ok = ok && std::fwrite(buf.data(), 1, buf.size(), f) == buf.size();
  ok = std::fflush(f) == 0 && ok;
  if (std::fclose(f) != 0 || !ok) throw RunError(path + ": write failed (disk full?)");
}

}  // namespace teleop::sim
