#include "report_inputs.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <system_error>

#include "teleop/control/controller.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;

// Controller names become file names and gnuplot string literals; a name such as
// "../x" or one with a quote would escape the run directory or break the script.
bool safe_name(const std::string& s) {
  if (s.empty() || s.front() == '.') return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-' || c == '.';
  });
}

std::vector<std::string> split_csv_line(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();  // CSV edited on Windows
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    std::string f =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const size_t b = f.find_first_not_of(" \t");
    const size_t e = f.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? std::string() : f.substr(b, e - b + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::optional<double> number_at(const nlohmann::json& obj, const char* key) {
  if (!obj.is_object()) return std::nullopt;
  const auto it = obj.find(key);
  if (it == obj.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

ControllerRun read_csv_header(const fs::path& dir, const std::string& name) {
  ControllerRun run;
  run.name = name;
  run.csv_name = name + ".csv";
  const fs::path path = dir / run.csv_name;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ReportInputError(path.string() + ": missing (summary.json lists controller '" + name +
                           "')");
  std::ifstream in(path);
  std::string header_line, first_row;
  if (!in || !std::getline(in, header_line))
    throw ReportInputError(path.string() + ": cannot read the header line");
  // Strip a UTF-8 byte-order mark, which spreadsheet programs add when saving.
  if (header_line.rfind("\xEF\xBB\xBF", 0) == 0) header_line.erase(0, 3);
  const std::vector<std::string> header = split_csv_line(header_line);
  std::map<std::string, int> column;  // name -> 1-based column number
  for (size_t i = 0; i < header.size(); ++i) column.emplace(header[i], static_cast<int>(i) + 1);

  std::vector<std::string> missing;
  auto need = [&](const std::string& col) {
    const auto it = column.find(col);
    if (it != column.end()) return it->second;
    missing.push_back(col);
    return 0;
  };
  // The joint count is however many ql_1, ql_2, ... there are; qf_i must match it.
  while (column.count("ql_" + std::to_string(run.dof + 1))) ++run.dof;
  run.t = need("t");
  if (run.dof == 0) need("ql_1");
  for (int i = 1; i <= std::max(run.dof, 1); ++i) {
    if (run.dof > 0) run.ql.push_back(need("ql_" + std::to_string(i)));
    run.qf.push_back(need("qf_" + std::to_string(i)));
  }
  run.e_follower = need("e_follower");
  run.e_leader = need("e_leader");
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw ReportInputError(path.string() + ": header lacks column(s) " + list +
                           " (expected the columns written by `teleop sim`: t, ql_i, qf_i, "
                           "..., e_follower, e_leader)");
  }
  // gnuplot would only warn about an empty file and leave a blank panel.
  if (!std::getline(in, first_row) || split_csv_line(first_row).size() != header.size())
    throw ReportInputError(path.string() + ": no data row with " + std::to_string(header.size()) +
                           " fields after the header");
  return run;
}

}  // namespace

RunDirectory load_run_directory(const fs::path& dir) {
  RunDirectory rd;
  rd.dir = dir;
  std::error_code ec;
  if (!fs::exists(dir, ec))
    throw ReportInputError(dir.string() + ": no such directory (the --out of `teleop sim`)");
  if (!fs::is_directory(dir, ec)) throw ReportInputError(dir.string() + ": not a directory");

  const fs::path summary_path = dir / "summary.json";
  if (!fs::is_regular_file(summary_path, ec))
    throw ReportInputError(summary_path.string() +
                           ": not found; create the run directory with "
                           "`teleop sim CONFIG --out " +
                           dir.string() + "`");
  nlohmann::json summary;
  try {
    std::ifstream in(summary_path);
    if (!in) throw ReportInputError(summary_path.string() + ": cannot open");
    summary = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ReportInputError(summary_path.string() + ": not valid JSON: " + e.what());
  }
  if (!summary.is_object() || !summary.contains("controllers") ||
      !summary["controllers"].is_object() || summary["controllers"].empty())
    throw ReportInputError(summary_path.string() +
                           ": expected a non-empty object \"controllers\": {NAME: {...}}");
  if (summary.contains("scenario") && summary["scenario"].is_string())
    rd.scenario = summary["scenario"].get<std::string>();
  rd.duration = number_at(summary, "duration");

  // nlohmann::json orders keys alphabetically; the paper's order (P+d first, AFPD+d last)
  // reads better, so known controllers come in that order and any others after them.
  const nlohmann::json& controllers = summary["controllers"];
  std::vector<std::string> names;
  for (control::ControllerType t : control::all_controller_types()) {
    const char* n = control::controller_type_name(t);
    if (controllers.contains(n)) names.emplace_back(n);
  }
  for (const auto& item : controllers.items())
    if (std::find(names.begin(), names.end(), item.key()) == names.end())
      names.push_back(item.key());

  for (const std::string& name : names) {
    if (!safe_name(name))
      throw ReportInputError(summary_path.string() + ": controller name '" + name +
                             "' is not usable as a file name (letters, digits, _ - .)");
    ControllerRun run = read_csv_header(dir, name);
    const nlohmann::json& metrics = controllers[name];
    run.rms_tracking_error = number_at(metrics, "rms_tracking_error");
    run.final_energy_error = number_at(metrics, "final_energy_error");
    if (metrics.contains("cut") && metrics["cut"].is_object()) {
      const nlohmann::json& c = metrics["cut"];
      run.fraction_cut = number_at(c, "fraction_cut");
      run.longest_gap = number_at(c, "longest_gap");
      if (c.contains("contact_losses") && c["contact_losses"].is_number_integer())
        run.contact_losses = c["contact_losses"].get<int>();
    }
    rd.runs.push_back(std::move(run));
  }
  rd.cut = !rd.runs.empty();
  for (const ControllerRun& r : rd.runs)
    rd.cut = rd.cut && r.fraction_cut && fs::is_regular_file(dir / ("cut_" + r.name + ".csv"), ec);
  return rd;
}

}  // namespace teleop::tools
