#include "teleop/io/run_logs.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "teleop/delay/delay_profile.hpp"
#include "teleop/model/robot_model.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::io {
namespace {

using nlohmann::json;

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(
        trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

// One field of a data line; false if it is not entirely a number.
bool parse_number(const char* b, const char* e, double& v) {
  while (b < e && (*b == ' ' || *b == '\t')) ++b;
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
  if (b < e && *b == '+') ++b;  // from_chars takes no leading '+'
  if (b == e) return false;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e;
}

// Parses a data line into out (appending columns values); false if malformed.
bool parse_row(const std::string& line, size_t columns, std::vector<double>& out) {
  const size_t mark = out.size();
  const char* p = line.data();
  const char* end = p + line.size();
  for (size_t c = 0; c < columns; ++c) {
    const char* comma = p;
    while (comma < end && *comma != ',') ++comma;
    if (c + 1 < columns && comma == end) break;   // too few fields
    if (c + 1 == columns && comma != end) break;  // too many fields
    double v = 0.0;
    if (!parse_number(p, comma, v)) break;
    out.push_back(v);
    p = comma + 1;
  }
  if (out.size() - mark == columns) return true;
  out.resize(mark);
  return false;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Column indices of one side's log, resolved from its header.
struct SideColumns {
  int t = -1, mode = -1;
  std::vector<int> groups[5];  // per joint, in the order of the group stems
  std::vector<int> scalars;    // in the order of the scalar names
};

int count_joints(const CsvTable& tab, const std::string& stem) {
  int n = 0;
  while (tab.column(stem + "_" + std::to_string(n + 1)) >= 0) ++n;
  return n;
}

SideColumns resolve(const CsvTable& tab, const char* role, int dof,
                    const std::vector<std::string>& stems,
                    const std::vector<std::string>& scalars) {
  const int n = count_joints(tab, stems.front());
  if (n != dof)
    throw RunLogError(tab.path + ": the " + role + " log has " + std::to_string(n) + " joint(s) (" +
                      stems.front() + "_1..), the scenario has " + std::to_string(dof));
  SideColumns sc;
  std::vector<std::string> missing;
  auto need = [&](const std::string& name) {
    const int c = tab.column(name);
    if (c < 0) missing.push_back(name);
    return c;
  };
  sc.t = need("t");
  for (size_t g = 0; g < stems.size(); ++g)
    for (int i = 1; i <= dof; ++i) sc.groups[g].push_back(need(stems[g] + "_" + std::to_string(i)));
  for (const auto& s : scalars) sc.scalars.push_back(need(s));
  sc.mode = tab.column("mode");
  if (!missing.empty())
    throw RunLogError(tab.path + ": the " + role + " log's header lacks column(s) " +
                      joined(missing));
  return sc;
}

void count_mode(std::array<long, 4>& counts, int col, const double* r) {
  if (col < 0) return;
  const double v = r[col];
  if (v >= 0 && v <= 3 && v == std::floor(v)) ++counts[static_cast<size_t>(v)];
}

// The tick k = t / h of every row: t must sit on a tick (to 1e-9 s, allowing for the
// 10-digit logs) and increase.
std::vector<long> row_ticks(const CsvTable& tab, int t_col, double h) {
  std::vector<long> ks(tab.rows());
  for (size_t r = 0; r < tab.rows(); ++r) {
    const double t = tab.row(r)[t_col];
    const double k = std::round(t / h);
    std::ostringstream why;
    why.precision(10);
    if (!(std::fabs(t - k * h) <= 1e-9 * std::max(1.0, std::fabs(t))) || k < 0) {
      why << tab.path << ": line " << r + 2 << ": t = " << t << " s is not a tick k h of the "
          << "control period h = " << h << " s";
      throw RunLogError(why.str());
    }
    ks[r] = static_cast<long>(k);
    if (r > 0 && ks[r] <= ks[r - 1]) {
      why << tab.path << ": line " << r + 2 << ": t = " << t << " s does not increase (the "
          << "line before is at t = " << tab.row(r - 1)[t_col] << " s)";
      throw RunLogError(why.str());
    }
  }
  return ks;
}

std::string describe_pointer(const std::string& key) { return "\"" + key + "\""; }

// Copies src[key] to dst[key] when present, else warns.
void copy_key(const json& src, json& dst, const std::string& key, const std::string& where,
              std::vector<std::string>& warnings) {
  if (src.is_object() && src.contains(key)) {
    dst[key] = src[key];
  } else {
    warnings.push_back(where + ": no key " + describe_pointer(key) + "; left out of the summary");
  }
}

// Reads a JSON file; null (and a warning) if it is missing or not valid JSON.
json read_json_file(const std::string& path, std::vector<std::string>& warnings) {
  std::string text;
  try {
    text = util::read_regular_file(path, "run log", util::kMaxConfigFileBytes);
  } catch (const std::runtime_error& e) {
    warnings.push_back(std::string(e.what()) + "; its counters are left out of the summary");
    return nullptr;
  }
  try {
    json j = json::parse(text);
    if (!j.is_object()) {
      warnings.push_back(path + ": not a JSON object; left out of the summary");
      return nullptr;
    }
    return j;
  } catch (const json::exception& e) {
    warnings.push_back(path + ": not valid JSON (" + e.what() + "); left out of the summary");
    return nullptr;
  }
}

json endpoint_runtime(const json& src, const std::string& path,
                      std::vector<std::string>& warnings) {
  json out = json::object();
  if (src.is_null()) return out;
  if (src.contains("period_jitter_us") && src["period_jitter_us"].is_object()) {
    json jitter = json::object();
    for (const char* k : {"p50", "p99", "p999", "max"})
      copy_key(src["period_jitter_us"], jitter, k, path + " period_jitter_us", warnings);
    out["period_jitter_us"] = jitter;
  } else {
    warnings.push_back(path + ": no object \"period_jitter_us\"; left out of the summary");
  }
  for (const char* k : {"overruns", "rejected", "safe_hold_entries", "samples_received", "lost",
                        "duplicate_peer_episodes", "fault"})
    copy_key(src, out, k, path, warnings);
  return out;
}

json direction_runtime(const json& src, const std::string& where,
                       std::vector<std::string>& warnings) {
  json out = json::object();
  for (const char* k :
       {"received", "forwarded", "dropped", "duplicated", "out_of_bounds", "upstream_lost"})
    copy_key(src, out, k, where, warnings);
  if (src.contains("release_error_us") && src["release_error_us"].is_object()) {
    json err = json::object();
    for (const char* k : {"p50", "p99", "max"})
      copy_key(src["release_error_us"], err, k, where + " release_error_us", warnings);
    out["release_error_us"] = err;
  } else {
    warnings.push_back(where + ": no object \"release_error_us\"; left out of the summary");
  }
  return out;
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

CsvTable read_csv_table(const std::string& path) {
  CsvTable tab;
  tab.path = path;
  std::string text;
  try {
    text = util::read_regular_file(path, "run log", util::kMaxLogFileBytes);
  } catch (const std::runtime_error& e) {
    throw RunLogError(e.what());
  }

  size_t pos = 0, line_no = 0;
  auto next_line = [&](std::string& line, bool& complete) {
    if (pos >= text.size()) return false;
    const size_t nl = text.find('\n', pos);
    complete = nl != std::string::npos;
    line = text.substr(pos, complete ? nl - pos : std::string::npos);
    pos = complete ? nl + 1 : text.size();
    ++line_no;
    return true;
  };
  std::string line;
  bool complete = false;
  if (!next_line(line, complete) || !complete)
    throw RunLogError(path + ": empty or no complete header line");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  tab.header = split(line);
  std::set<std::string> seen;
  for (const auto& name : tab.header) {
    if (name.empty()) throw RunLogError(path + ": line 1: empty column name in the header");
    if (!seen.insert(name).second)
      throw RunLogError(path + ": line 1: column '" + name + "' appears twice");
    if (name.find_first_not_of("0123456789.+-eE") == std::string::npos)
      throw RunLogError(path + ": line 1: '" + name +
                        "' is a number, not a column name "
                        "(the header line is missing)");
  }
  tab.values.reserve(text.size() / 8);
  while (next_line(line, complete)) {
    if (trim(line).empty()) continue;
    const bool last = pos >= text.size();
    // Rows always end with '\n': an unterminated last line was cut short, even if what is
    // left of it parses.
    if (last && !complete) {
      tab.dropped_partial_line = true;
      break;
    }
    if (!parse_row(line, tab.columns(), tab.values)) {
      if (last) {
        tab.dropped_partial_line = true;
        break;
      }
      throw RunLogError(path + ": line " + std::to_string(line_no) + ": expected " +
                        std::to_string(tab.columns()) + " numbers separated by commas");
    }
  }
  return tab;
}

namespace {

// One side's log as the merge reads it: the table, its resolved columns, the tick of each row.
struct SideLog {
  CsvTable tab;
  SideColumns cols;
  std::vector<long> ticks;
};

SideLog read_side(const std::string& path, const char* role, int dof,
                  const std::vector<std::string>& stems, const std::vector<std::string>& scalars) {
  SideLog side{read_csv_table(path), {}, {}};
  side.cols = resolve(side.tab, role, dof, stems, scalars);
  return side;
}

// The ticks lo..hi both sides logged within 0..K (K = round(duration / period), as
// Scenario::ticks()).
struct TickRange {
  long lo = 0, hi = 0, K = 0;
};

// Throws when the sides share no tick; warns when one starts late, ends early, or both go
// on beyond K.
TickRange common_ticks(const SideLog& l, const SideLog& f, double period, double duration,
                       std::vector<std::string>& warnings) {
  const std::vector<long>&kl = l.ticks, &kf = f.ticks;
  TickRange r;
  r.K = std::lround(duration / period);
  r.lo = std::max(kl.front(), kf.front());
  r.hi = std::min({kl.back(), kf.back(), r.K});
  if (r.lo > r.hi) {
    std::ostringstream why;
    why << l.tab.path << " (ticks " << kl.front() << ".." << kl.back() << ") and " << f.tab.path
        << " (ticks " << kf.front() << ".." << kf.back() << ") have no tick in common within "
        << "0.." << r.K;
    throw RunLogError(why.str());
  }
  auto side_name = [&](bool leader) { return leader ? l.tab.path : f.tab.path; };
  if (kl.front() != kf.front()) {
    const bool leader_late = kl.front() > kf.front();
    std::ostringstream why;
    why << side_name(leader_late) << " starts at tick " << r.lo << ", " << side_name(!leader_late)
        << " at tick " << std::min(kl.front(), kf.front()) << ": merged from tick " << r.lo;
    warnings.push_back(why.str());
  }
  if (kl.back() != kf.back() && std::min(kl.back(), kf.back()) < r.K) {
    const bool leader_short = kl.back() < kf.back();
    std::ostringstream why;
    why << side_name(leader_short) << " ends at tick " << r.hi << " ("
        << (leader_short ? l : f).tab.rows() << " rows), " << side_name(!leader_short)
        << " at tick " << std::max(kl.back(), kf.back()) << " ("
        << (leader_short ? f : l).tab.rows() << " rows): using the common ticks up to " << r.hi;
    warnings.push_back(why.str());
  }
  if (std::max(kl.back(), kf.back()) > r.K) {
    std::ostringstream why;
    why << "the logs go on to tick " << std::max(kl.back(), kf.back()) << ", beyond the " << r.K + 1
        << " ticks of " << duration << " s: using ticks up to " << r.K;
    warnings.push_back(why.str());
  }
  return r;
}

// Ticks one side logged and the other did not: how many, and the first.
struct Unmatched {
  long count = 0, first = -1;
  void add(long k) {
    if (count++ == 0) first = k;
  }
};

// The per-row buffers of the metrics (sized once).
struct JointVectors {
  explicit JointVectors(int dof) : ql(dof), qf(dof), ql_rx(dof) {}
  Eigen::VectorXd ql, qf, ql_rx;
};

// Appends tick k from leader row L and follower row F to m.log, its metrics to acc and its
// modes to m's counts.
void merge_row(long k, const double* L, const double* F, const SideColumns& lc,
               const SideColumns& fc, MergedLogs& m, sim::MetricsAccumulator& acc,
               JointVectors& q) {
  const sim::Columns& cols = m.log.columns();
  double* row = m.log.append();
  row[cols.t] = L[lc.t];
  for (int c = 0; c < cols.dof; ++c) {
    const size_t g = static_cast<size_t>(c);
    row[cols.ql + c] = q.ql[c] = L[lc.groups[0][g]];
    row[cols.dql + c] = L[lc.groups[1][g]];
    row[cols.qf_rx + c] = L[lc.groups[2][g]];
    row[cols.taul + c] = L[lc.groups[3][g]];
    row[cols.xil + c] = L[lc.groups[4][g]];
    row[cols.qf + c] = q.qf[c] = F[fc.groups[0][g]];
    row[cols.dqf + c] = F[fc.groups[1][g]];
    row[cols.ql_rx + c] = q.ql_rx[c] = F[fc.groups[2][g]];
    row[cols.tauf + c] = F[fc.groups[3][g]];
    row[cols.xif + c] = F[fc.groups[4][g]];
  }
  row[cols.d_bwd] = L[lc.scalars[0]];
  row[cols.fe] = F[fc.scalars[0]];
  row[cols.fe_meas] = F[fc.scalars[1]];
  row[cols.d_fwd] = F[fc.scalars[2]];
  row[cols.e_follower] = F[fc.scalars[3]];
  row[cols.e_leader] = F[fc.scalars[4]];
  // The same expressions as sim::Simulation::run, on the logged numbers.
  acc.add(k, (q.ql - q.qf).norm(), (q.ql_rx - q.qf).norm(), row[cols.e_follower],
          row[cols.e_leader], row[cols.fe]);
  count_mode(m.leader_modes, lc.mode, L);
  count_mode(m.follower_modes, fc.mode, F);
}

// Joins the rows of the ticks both sides logged in r.lo..r.hi into m (log, metrics, modes);
// the ticks only one side logged go to missing_l (no leader row) or missing_f.
void join_rows(const SideLog& l, const SideLog& f, const TickRange& r, double period,
               double duration, MergedLogs& m, Unmatched& missing_l, Unmatched& missing_f) {
  const std::vector<long>&kl = l.ticks, &kf = f.ticks;
  m.log.reserve(static_cast<size_t>(r.hi - r.lo + 1));
  sim::MetricsAccumulator acc(sim::MetricsAccumulator::settle_tick(duration, period));
  JointVectors q(m.log.columns().dof);
  size_t i = 0, j = 0;
  while (i < kl.size() && kl[i] < r.lo) ++i;
  while (j < kf.size() && kf[j] < r.lo) ++j;
  while (i < kl.size() && j < kf.size() && kl[i] <= r.hi && kf[j] <= r.hi) {
    if (kl[i] < kf[j]) {
      missing_f.add(kl[i++]);
    } else if (kf[j] < kl[i]) {
      missing_l.add(kf[j++]);
    } else {
      merge_row(kl[i], l.tab.row(i), f.tab.row(j), l.cols, f.cols, m, acc, q);
      ++i, ++j;
    }
  }
  // Whatever is left up to hi on one side has no partner on the other.
  for (; i < kl.size() && kl[i] <= r.hi; ++i) missing_f.add(kl[i]);
  for (; j < kf.size() && kf[j] <= r.hi; ++j) missing_l.add(kf[j]);
  m.metrics = acc.result();
}

}  // namespace

MergedLogs merge_run_logs(const std::string& leader_csv, const std::string& follower_csv, int dof,
                          double period, double duration) {
  if (dof <= 0) throw RunLogError("merge_run_logs: dof must be positive");
  // Group and scalar order is what merge_row indexes.
  SideLog l =
      read_side(leader_csv, "leader", dof, {"ql", "dql", "qf_rx", "taul", "xil"}, {"d_bwd"});
  SideLog f = read_side(follower_csv, "follower", dof, {"qf", "dqf", "ql_rx", "tauf", "xif"},
                        {"fe", "fe_meas", "d_fwd", "e_follower", "e_leader"});

  MergedLogs m(dof);
  m.leader_rows = l.tab.rows();
  m.follower_rows = f.tab.rows();
  for (const CsvTable* tab : {&l.tab, &f.tab})
    if (tab->dropped_partial_line)
      m.warnings.push_back(tab->path +
                           ": dropped an incomplete last line (the writer stopped "
                           "mid-row)");
  if (l.tab.rows() == 0) throw RunLogError(leader_csv + ": no data rows");
  if (f.tab.rows() == 0) throw RunLogError(follower_csv + ": no data rows");

  // Rows are joined on the tick k = t / h: normally both files hold ticks 0..K, row k being
  // tick k; a side that started late (after --start-at), stopped early or lost rows just
  // contributes fewer ticks, and only the ticks both sides logged are merged.
  l.ticks = row_ticks(l.tab, l.cols.t, period);
  f.ticks = row_ticks(f.tab, f.cols.t, period);
  const TickRange r = common_ticks(l, f, period, duration, m.warnings);
  Unmatched missing_l, missing_f;
  join_rows(l, f, r, period, duration, m, missing_l, missing_f);
  for (const auto& [leader, miss] : {std::pair{true, missing_l}, std::pair{false, missing_f}}) {
    if (miss.count == 0) continue;
    std::ostringstream why;
    why << (leader ? leader_csv : follower_csv) << " has no row for " << miss.count
        << " tick(s) that " << (leader ? follower_csv : leader_csv) << " logged (the first: tick "
        << miss.first << "): those ticks are left out";
    m.warnings.push_back(why.str());
  }
  m.first_tick = r.lo;
  const sim::Columns& cols = m.log.columns();
  m.last_tick = m.log.rows() > 0 ? std::lround(m.log.row(m.log.rows() - 1)[cols.t] / period) : r.lo;
  return m;
}

void add_cut_metrics(const config::Scenario& s, MergedLogs& m) {
  if (!s.cut) return;
  const std::unique_ptr<model::RobotModel> robot = config::make_robot(s.follower.robot);
  const int n = robot->dof();
  const sim::Columns& cols = m.log.columns();
  if (cols.dof != n)
    throw RunLogError("the logs have " + std::to_string(cols.dof) +
                      " joints, the follower's model " + std::to_string(n));
  Eigen::VectorXd q(n), qd(n);
  sim::CutMetricsAccumulator acc(*s.cut);
  m.cut_path = sim::CutPath{};
  m.cut_path.reserve(m.log.rows());
  for (size_t r = 0; r < m.log.rows(); ++r) {
    const double* row = m.log.row(r);
    for (int i = 0; i < n; ++i) {
      q[i] = row[cols.qf + i];
      qd[i] = row[cols.dqf + i];
    }
    robot->update(q, qd);
    const model::Vector3 x = robot->ee_position();
    acc.add(x, row[cols.fe]);
    m.cut_path.append(row[cols.t], x, row[cols.fe], acc.cutting());
  }
  m.cut = acc.result();
}

json runtime_summary_json(const std::string& leader_json, const std::string& follower_json,
                          const std::string& channel_json, std::vector<std::string>& warnings,
                          long channel_pair) {
  json rt = json::object();
  rt["leader"] = endpoint_runtime(read_json_file(leader_json, warnings), leader_json, warnings);
  rt["follower"] =
      endpoint_runtime(read_json_file(follower_json, warnings), follower_json, warnings);
  json ch = read_json_file(channel_json, warnings);
  const json whole = ch;  // the totals of every pair (the transport's drops are per process)
  std::string where = channel_json;
  if (!ch.is_null() && channel_pair >= 0) {
    const std::string key = std::to_string(channel_pair);
    if (ch.contains("per_pair") && ch["per_pair"].is_object() && ch["per_pair"].contains(key) &&
        ch["per_pair"][key].is_object()) {
      ch = json(ch["per_pair"][key]);
      where += " per_pair." + key;
    } else {
      warnings.push_back(channel_json + ": no object \"per_pair\": {\"" + key +
                         "\": ...}; using the totals over all pairs");
    }
  }
  json channel = json::object();
  if (!ch.is_null()) {
    for (const char* dir : {"forward", "backward"}) {
      if (ch.contains(dir) && ch[dir].is_object())
        channel[dir] = direction_runtime(ch[dir], where + " " + dir, warnings);
      else
        warnings.push_back(where + ": no object \"" + std::string(dir) +
                           "\"; left out of the summary");
    }
    // Samples the transport dropped before the channel saw them (issue 22); absent in the
    // channel.json of older runs, so copied only when there.
    for (const char* k : {"rejected_foreign_key", "rejected_resource_limits"})
      if (whole.contains(k)) channel[k] = whole[k];
  }
  rt["channel"] = channel;
  // Which DDS implementation each program ran on (docs/transport.md), and with which DDS
  // Security identity (null: none; docs/security.md); missing files were warned about above.
  json transports = json::object();
  json security = json::object();
  std::vector<std::string> again;
  for (const auto& [role, file] :
       {std::pair<const char*, const std::string&>{"leader", leader_json},
        {"follower", follower_json},
        {"channel", channel_json}}) {
    const json f = read_json_file(file, again);
    if (f.is_object() && f.contains("transport") && f["transport"].is_string())
      transports[role] = f["transport"];
    if (f.is_object() && f.contains("security") &&
        (f["security"].is_null() || f["security"].is_object()))
      security[role] = f["security"];
  }
  rt["transport"] = transports;
  rt["security"] = security;
  return rt;
}

namespace {

// The endpoints' "saturation" counts ({"torque_ticks", "force_ticks"}); none (and a warning)
// when a file or a count is missing.
std::optional<sim::RunSaturation> read_saturation(const std::string& leader_json,
                                                  const std::string& follower_json,
                                                  std::vector<std::string>& warnings) {
  sim::RunSaturation out;
  for (const auto& [path, counts, leader] :
       {std::tuple{&leader_json, &out.leader, true}, {&follower_json, &out.follower, false}}) {
    std::vector<std::string> ignored;  // an unreadable file is already reported
    const json f = read_json_file(*path, ignored);
    const json* c = f.is_object() && f.contains("saturation") ? &f["saturation"] : nullptr;
    const bool ok =
        c && c->is_object() && c->contains("torque_ticks") &&
        (*c)["torque_ticks"].is_number_integer() &&
        (!leader || (c->contains("force_ticks") && (*c)["force_ticks"].is_number_integer()));
    if (!ok) {
      warnings.push_back(*path + ": no \"saturation\" counts; left out of the summary");
      return std::nullopt;
    }
    counts->torque_ticks = (*c)["torque_ticks"].get<long>();
    if (leader) counts->force_ticks = (*c)["force_ticks"].get<long>();
  }
  return out;
}

}  // namespace

ControllerSummary run_controller_summary(const config::Scenario& s, const std::string& type,
                                         const MergedLogs& merged, double wall_time_s) {
  ControllerSummary c;
  c.controller = type;
  c.metrics = merged.metrics;
  const long K = s.ticks();
  const double h = s.control_period;
  // Theorem 1 per channel exactly as sim::Simulation::run: over the scenario's K ticks.
  const double bound = config::theorem1_bound(type, s.controller, s.stability_mu);
  c.forward = control::check_channel(*config::make_delay(s.forward), bound, s.stability_mu, K, h);
  c.backward = control::check_channel(*config::make_delay(s.backward), bound, s.stability_mu, K, h);
  c.wall_time_s = wall_time_s;
  c.ticks = merged.last_tick;
  c.interrupted = c.ticks < K;
  c.cut = merged.cut;
  return c;
}

json run_summary_json(const config::Scenario& s, const ControllerSummary& c, const json& runtime) {
  json j = summary_json(s, std::vector<ControllerSummary>{c});
  j["runtime"] = runtime;
  return j;
}

RunResults write_run_results(const config::Scenario& s, const std::string& dir,
                             const std::string& channel_json, long channel_pair, double wall_time_s,
                             std::vector<std::string>& warnings) {
  RunResults r(s.dof());
  r.merged = merge_run_logs(dir + "/leader.csv", dir + "/follower.csv", s.dof(), s.control_period,
                            s.duration);
  warnings.insert(warnings.end(), r.merged.warnings.begin(), r.merged.warnings.end());
  add_cut_metrics(s, r.merged);
  r.runtime = runtime_summary_json(dir + "/leader.json", dir + "/follower.json", channel_json,
                                   warnings, channel_pair);
  r.summary = run_controller_summary(s, s.controller_type, r.merged, wall_time_s);
  r.summary.saturation = read_saturation(dir + "/leader.json", dir + "/follower.json", warnings);
  r.summary_json = run_summary_json(s, r.summary, r.runtime);
  r.merged.log.write_csv(dir + "/" + s.controller_type + ".csv");
  if (r.merged.cut) r.merged.cut_path.write_csv(dir + "/cut_" + s.controller_type + ".csv");
  write_json(dir + "/summary.json", r.summary_json);
  return r;
}

}  // namespace teleop::io
