#include "sweep_report.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "report_process.hpp"
#include "teleop/util/error.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// What the script needs of the table: column numbers (1-based, gnuplot's), the axes.
struct Layout {
  std::map<std::string, int> col;
  struct Ax {
    std::string name, label;
    bool log = false, delay_value = false;  // a constant delay axis: the bounds are lines on it
    std::string range;                      // gnuplot's [lo:hi], a little wider than the axis
    int log_base = 10;                      // 2 for a short log range: ticks inside it
  };
  std::vector<Ax> axes;
  std::vector<std::string> controllers;
};

Layout layout_of(const json& info) {
  Layout l;
  std::stringstream ss(info.value("header", ""));
  int i = 1;
  for (std::string c; std::getline(ss, c, ',');) l.col[c] = i++;
  for (const json& a : info["spec"]["axes"]) {
    Layout::Ax ax;
    std::vector<std::string> paths;
    if (a.contains("paths"))
      for (const json& p : a["paths"]) paths.push_back(p.get<std::string>());
    else
      paths.push_back(a["path"].get<std::string>());
    ax.name = a.value("name", paths.front());
    ax.label = ax.name;
    ax.delay_value = true;
    for (const std::string& p : paths) {
      if (ax.label == ax.name && p != ax.name)
        ax.label += " (" + p;
      else if (p != ax.name)
        ax.label += ", " + p;
      ax.delay_value = ax.delay_value && p.rfind("delay.", 0) == 0 && p.size() > 6 &&
                       p.compare(p.size() - 6, 6, ".value") == 0;
    }
    if (ax.label != ax.name) ax.label += ")";
    ax.log = a.contains("range") && a["range"].value("scale", "linear") == "log";
    if (a.contains("range")) {
      const double lo = std::min(a["range"].value("from", 0.0), a["range"].value("to", 0.0));
      const double hi = std::max(a["range"].value("from", 0.0), a["range"].value("to", 0.0));
      const double pad = 0.03 * (hi - lo);
      if (lo > 0 && hi / lo < 100) ax.log_base = 2;
      ax.range = "[" + std::to_string(ax.log ? lo / 1.1 : lo - pad) + ":" +
                 std::to_string(ax.log ? hi * 1.1 : hi + pad) + "]";
    }
    l.axes.push_back(ax);
  }
  return l;
}

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string common_preamble() {
  return "# teleop report: the maps of a sweep (docs/sweep.md, \"Maps\"). Edit and re-run:\n"
         "#   gnuplot sweep_report.gp\n"
         "set datafile separator \",\"\n"
         "set datafile missing \"\"\n"
         "verdict_colour(v) = v eq \"stable\" ? 0x1a9850 : v eq \"growing\" ? 0xfdae61 : "
         "v eq \"diverged\" ? 0xd73027 : 0x999999\n"
         "set grid\n";
}

/// Rows of controller c only: the x value, else NaN (gnuplot skips the point).
std::string only(const std::string& c, const std::string& expr) {
  return "(strcol(2) eq " + quoted(c) + " ? " + expr + " : NaN)";
}

std::string legend_entries() {
  return ", NaN with points pt 5 ps 2 lc rgb \"#1a9850\" title \"stable\""
         ", NaN with points pt 5 ps 2 lc rgb \"#fdae61\" title \"growing (tracking error grows)\""
         ", NaN with points pt 5 ps 2 lc rgb \"#d73027\" title \"diverged (stopped early)\""
         ", NaN with points pt 5 ps 2 lc rgb \"#999999\" title \"invalid point\"";
}

/// One panel of the verdict map for controller c.
std::string verdict_panel(const Layout& l, const std::string& c) {
  const Layout::Ax &x = l.axes[0], &y = l.axes[1];
  const std::string X = "$" + std::to_string(l.col.at(x.name));
  const std::string Y = "($" + std::to_string(l.col.at(y.name)) + ")";
  std::string p = "set title " + quoted(c) + " noenhanced\n";
  p += "plot \"results.csv\" skip 1 using " + only(c, X) + ":" + Y + ":(verdict_colour(strcol(" +
       std::to_string(l.col.at("verdict")) + "))) with points pt 5 ps 1.6 lc rgb variable notitle";
  p += ", \"\" skip 1 using " +
       only(c,
            "(strcol(" + std::to_string(l.col.at("thm1_holds")) + ") eq \"1\" ? " + X + " : NaN)") +
       ":" + Y + " with points pt 6 ps 2 lc rgb \"black\" title \"Theorem 1 holds\"";
  if (x.delay_value) {
    const std::string ex = "column(" + std::to_string(l.col.at("exact_round_trip")) + ")";
    const std::string th = "column(" + std::to_string(l.col.at("thm1_bound")) + ")";
    p += ", \"\" skip 1 using " + only(c, "(" + ex + " < 1e30 ? " + ex + " / 2 : NaN)") + ":" + Y +
         " with points pt 13 ps 2.2 lc rgb \"#2166ac\" title \"exact boundary (teleop check)\"";
    p += ", \"\" skip 1 using " + only(c, "(" + th + " > 0 ? " + th + " : NaN)") + ":" + Y +
         " with points pt 9 ps 2.2 lc rgb \"black\" title \"Theorem 1 bound (one way)\"";
  }
  return p + legend_entries() + "\n";
}

std::string rms_panel(const Layout& l, const std::string& c) {
  const std::string X = "$" + std::to_string(l.col.at(l.axes[0].name));
  const std::string Y = "($" + std::to_string(l.col.at(l.axes[1].name)) + ")";
  return "set title " + quoted(c) + " noenhanced\nplot \"results.csv\" skip 1 using " + only(c, X) +
         ":" + Y + ":" + std::to_string(l.col.at("rms_track")) +
         " with points pt 5 ps 1.6 palette notitle\n";
}

std::string axes_setup(const Layout& l) {
  std::string s = "set xlabel " + quoted(l.axes[0].label) + " noenhanced\n";
  if (l.axes.size() > 1) s += "set ylabel " + quoted(l.axes[1].label) + " noenhanced\n";
  s += l.axes[0].log ? "set logscale x " + std::to_string(l.axes[0].log_base) + "\n"
                     : "unset logscale x\n";
  s += "set xrange " + (l.axes[0].range.empty() ? "[*:*]" : l.axes[0].range) + "\n";
  if (l.axes.size() > 1)
    s += "set yrange " + (l.axes[1].range.empty() ? "[*:*]" : l.axes[1].range) + "\n";
  if (l.axes.size() > 1)
    s += l.axes[1].log ? "set logscale y " + std::to_string(l.axes[1].log_base) + "\n"
                       : "unset logscale y\n";
  return s;
}

std::string multiplot(const Layout& l, const std::string& file, const std::string& title,
                      std::string (*panel)(const Layout&, const std::string&)) {
  const size_t n = l.controllers.size();
  const size_t cols = std::min<size_t>(n, 3), rows = (n + cols - 1) / cols;
  std::string s = "set terminal pngcairo size " + std::to_string(620 * cols) + "," +
                  std::to_string(560 * rows) + " font \",10\"\nset output " + quoted(file) + "\n";
  s += "set multiplot layout " + std::to_string(rows) + "," + std::to_string(cols) + " title " +
       quoted(title) + " noenhanced\n" + axes_setup(l);
  for (const std::string& c : l.controllers) s += panel(l, c);
  return s + "unset multiplot\n";
}

/// One colour per controller (the points' verdict colours would otherwise shift gnuplot's).
constexpr const char* kLineColours[8] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a",
                                         "#000000", "#e6ab02", "#a6761d", "#666666"};

std::string lines_figure(const Layout& l) {
  const std::string X = "$" + std::to_string(l.col.at(l.axes[0].name));
  std::string s =
      "set terminal pngcairo size 1000,700 font \",10\"\nset output \"sweep_lines.png\"\n";
  s += axes_setup(l) + "set ylabel \"rms tracking error (rad)\"\nset logscale y\n";
  s += "set title \"rms tracking error and verdict per controller (teleop sweep)\"\nplot ";
  for (size_t i = 0; i < l.controllers.size(); ++i) {
    const std::string& c = l.controllers[i];
    s += std::string(i ? ", " : "") + "\"results.csv\" skip 1 using " + only(c, X) + ":" +
         std::to_string(l.col.at("rms_track")) + " with lines lw 2 lc rgb " +
         quoted(kLineColours[i % 8]) + " title " + quoted(c) + " noenhanced, \"\" skip 1 using " +
         only(c, X) + ":" + std::to_string(l.col.at("rms_track")) + ":(verdict_colour(strcol(" +
         std::to_string(l.col.at("verdict")) +
         "))) with points pt 7 ps 1.2 lc rgb variable notitle";
  }
  return s + legend_entries() + "\n";
}

}  // namespace

bool is_sweep_directory(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / "sweep.json", ec) &&
         fs::is_regular_file(fs::path(dir) / "results.csv", ec);
}

std::string sweep_gnuplot_script(const json& info, std::vector<std::string>& figures) {
  Layout l = layout_of(info);
  for (const json& c : info.value("controllers", json::array()))
    l.controllers.push_back(c.get<std::string>());
  std::string s = common_preamble();
  const std::string spec = fs::path(info.value("spec_file", "sweep")).filename().string();
  if (l.axes.size() == 1) {
    figures.push_back("sweep_lines.png");
    return s + lines_figure(l);
  }
  const std::string over = l.axes[1].name + " over " + l.axes[0].name;
  figures.push_back("sweep_map.png");
  s += "set key below\n" +
       multiplot(l, "sweep_map.png",
                 "Stability verdict of each point: " + over + " (teleop sweep " + spec + ")",
                 verdict_panel);
  figures.push_back("sweep_map_rms.png");
  s += "unset key\nset cblabel \"rms tracking error (rad)\"\nset logscale cb\n"
       "set palette defined (0 \"#2166ac\", 1 \"#f7f7f7\", 2 \"#b2182b\")\n" +
       multiplot(l, "sweep_map_rms.png",
                 "rms tracking error after t_settle: " + over + " (teleop sweep " + spec + ")",
                 rms_panel);
  return s;
}

int run_sweep_report(const std::string& dir, const std::string& gnuplot) {
  json info;
  try {
    std::ifstream in(fs::path(dir) / "sweep.json");
    info = json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(dir + "/sweep.json: " + e.what());
  }
  std::vector<std::string> figures;
  const std::string script = sweep_gnuplot_script(info, figures);
  std::ofstream(fs::path(dir) / kSweepReportScriptName, std::ios::binary) << script;
  for (const std::string& f : figures) {
    std::error_code ec;
    fs::remove(fs::path(dir) / f, ec);
  }
  const ProcessResult p = run_process({gnuplot, kSweepReportScriptName}, dir);
  if (!p.ok())
    throw RunError("gnuplot ('" + gnuplot + "') failed on " + dir + "/" + kSweepReportScriptName +
                   "; is gnuplot installed (apt-get install gnuplot-nox)?");
  for (const std::string& f : figures) {
    std::error_code ec;
    if (fs::file_size(fs::path(dir) / f, ec) == 0 || ec)
      throw RunError("gnuplot did not write " + dir + "/" + f);
    std::cout << "wrote " << (fs::path(dir) / f).string() << "\n";
  }
  std::cout << "wrote " << (fs::path(dir) / kSweepReportScriptName).string()
            << "  (gnuplot script; edit and re-run)\n";
  return kExitOk;
}

}  // namespace teleop::tools
