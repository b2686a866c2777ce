#include "report_script.hpp"

#include <cstdio>
#include <functional>
#include <sstream>

namespace teleop::tools {
namespace {

// Okabe-Ito colours: distinguishable with the common colour-vision deficiencies.
const char* const kJointColours[] = {"#0072B2", "#D55E00", "#009E73",
                                     "#CC79A7", "#E69F00", "#56B4E9"};
constexpr int kNumColours = sizeof kJointColours / sizeof kJointColours[0];
const char* joint_colour(int j) { return kJointColours[j % kNumColours]; }

// A gnuplot single-quoted string: no escapes are processed inside except '' for a quote.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\n' || c == '\r') continue;  // a newline would end the command
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// One series of a panel: a gnuplot `using` expression and its style and legend entry.
struct Series {
  std::string using_expr;
  std::string style;
  std::string title;  // enhanced text (subscripts)
};

struct FigureSpec {
  const ReportFigure* figure;
  std::string heading;  // multiplot title
  std::string ylabel;
  bool zero_line = false;
  std::function<std::string(const ControllerRun&)> panel_title;
  std::function<std::vector<Series>(const ControllerRun&)> series;
};

std::string col(int c) { return "(column(" + std::to_string(c) + "))"; }

std::string data_spec(const ControllerRun& r) {
  return quoted(r.csv_name) + " skip 1 every every_n";
}

void write_figure(std::ostringstream& gp, const RunDirectory& rd, const FigureSpec& f) {
  gp << "\n# ---- " << f.figure->file << ": " << f.figure->about << "\n";
  gp << "set output " << quoted(f.figure->file) << "\n";
  // Shared y range: stats over every series of every panel, so that the panels compare
  // controllers at one scale instead of each being stretched to its own data.
  // stats skips points outside the current ranges, so the previous figure's yrange must
  // go first. Series go in pairs (x and y of one stats call) to halve the passes over
  // the CSVs.
  gp << "if (shared_y) {\n  set autoscale y\n  ymin = 1e300; ymax = -1e300\n";
  for (const ControllerRun& r : rd.runs) {
    const std::vector<Series> series = f.series(r);
    for (size_t i = 0; i < series.size(); i += 2) {
      gp << "  stats " << data_spec(r) << " using " << series[i].using_expr;
      if (i + 1 < series.size()) {
        gp << ":" << series[i + 1].using_expr << " nooutput\n"
           << "  ymin = min(ymin, min(STATS_min_x, STATS_min_y)); "
              "ymax = max(ymax, max(STATS_max_x, STATS_max_y))\n";
      } else {
        gp << " nooutput\n"
           << "  ymin = min(ymin, STATS_min); ymax = max(ymax, STATS_max)\n";
      }
    }
  }
  gp << "  ypad = ymax > ymin ? 0.05 * (ymax - ymin) : 1.0\n"
        "  set yrange [ymin - ypad : ymax + ypad]\n"
        "} else {\n  set autoscale y\n}\n";
  gp << "set ylabel " << quoted(f.ylabel) << "\n";
  gp << (f.zero_line ? "set xzeroaxis lt -1 lw 0.5\n" : "unset xzeroaxis\n");
  gp << "set multiplot layout " << rd.runs.size() << ",1 title " << quoted(f.heading)
     << " noenhanced font ',12'\n";
  for (const ControllerRun& r : rd.runs) {
    gp << "set title " << quoted(f.panel_title(r)) << " noenhanced\n";
    const std::vector<Series> series = f.series(r);
    gp << "plot ";
    for (size_t i = 0; i < series.size(); ++i) {
      const Series& s = series[i];
      gp << (i ? ", \\\n     " : "") << data_spec(r) << " using " << col(r.t) << ":" << s.using_expr
         << " with lines " << s.style << " title " << quoted(s.title);
    }
    gp << "\n";
  }
  gp << "unset multiplot\nset output\n";
}

std::string joint_label(const char* side, int j) {
  return "q_{" + std::string(side) + "," + std::to_string(j + 1) + "}";
}

}  // namespace

const std::vector<ReportFigure>& report_figures() {
  static const std::vector<ReportFigure> figures = {
      {"fig4_joints.png", "leader and follower joint angles vs time (paper Fig. 4)"},
      {"fig5_tracking_error.png", "tracking error q_l - q_f per joint vs time (paper Fig. 5)"},
      {"fig6_energy.png", "environment input energy, follower vs leader (paper Fig. 6)"},
  };
  return figures;
}

const ReportFigure& cut_figure() {
  static const ReportFigure f = {
      "fig8_cut.png",
      "the cut: tool path on the plate coloured by cutting, and F_e along it (paper Fig. 8)"};
  return f;
}

std::vector<ReportFigure> figures_for(const RunDirectory& rd) {
  std::vector<ReportFigure> v = report_figures();
  if (rd.cut) v.push_back(cut_figure());
  return v;
}

namespace {

/// Fig. 8 as data: per controller (columns), the follower's tool path on the plate (top:
/// along the line vs across it, green where cutting, red where not) and the contact force
/// along the line (bottom). cut_<name>.csv columns: t, x, y, z, fe, cutting.
void write_cut_figure(std::ostringstream& gp, const RunDirectory& rd, const std::string& about) {
  const ReportFigure& f = cut_figure();
  const size_t n = rd.runs.size();
  gp << "\n# ---- " << f.file << ": " << f.about << "\n";
  gp << "set terminal push\n"
     << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
     << "  set terminal pngcairo enhanced size " << 60 + 330 * n << ", 640 font ',9'\n"
     << "} else {\n  set terminal png enhanced size " << 60 + 330 * n << ", 640\n}\n"
     << "set output " << quoted(f.file) << "\n"
     << "unset xzeroaxis\nset autoscale\nset key off\n"
     << "set multiplot layout 2," << n << " title "
     << quoted(
            "Fig. 8  The cut: tool path on the plate (green cutting, red not) and contact "
            "force, " +
            about)
     << " noenhanced font ',11'\n";
  // The path: y along the line (x axis of the plot), x across it in mm around its mean.
  for (const ControllerRun& r : rd.runs) {
    const std::string data = quoted("cut_" + r.name + ".csv") + " skip 1 every every_n";
    std::string title = r.name;
    if (r.fraction_cut) title += "  cut " + fmt("%.1f", 100.0 * *r.fraction_cut) + " %";
    if (r.contact_losses) title += ", " + std::to_string(*r.contact_losses) + " losses";
    if (r.longest_gap) title += ", gap " + fmt("%.1f", 1e3 * *r.longest_gap) + " mm";
    gp << "set title " << quoted(title) << " noenhanced\n"
       << "set xlabel 'y along the line (m)'\nset ylabel 'x across (m)'\n"
       << "plot " << data << " using 3:($6 > 0.5 ? $2 : 1/0) with points pt 7 ps 0.25 "
       << "lc rgb '#009E73', \\\n     " << data
       << " using 3:($6 > 0.5 ? 1/0 : ($5 > 0 ? $2 : 1/0)) with points pt 7 ps 0.25 "
          "lc rgb '#D55E00'\n";
  }
  gp << "set yrange [0:*]\n";
  for (const ControllerRun& r : rd.runs) {
    const std::string data = quoted("cut_" + r.name + ".csv") + " skip 1 every every_n";
    gp << "set title " << quoted(r.name) << " noenhanced\n"
       << "set xlabel 'y along the line (m)'\nset ylabel 'F_e (N)'\n"
       << "plot " << data << " using 3:5 with lines lc rgb '#0072B2' lw 1\n";
  }
  gp << "unset multiplot\nset output\nset terminal pop\nset autoscale\n";
}

/// The script's head: what the run is, the CSVs' column numbers, and the settings the
/// figures share (every_n, shared_y, the terminal).
void write_preamble(std::ostringstream& gp, const RunDirectory& rd, const std::string& about_run,
                    int every) {
  gp << "# Figures of `teleop report` for " << about_run << ".\n"
     << "# Paths are relative to the run directory; edit and re-run there with\n"
     << "#   gnuplot " << kReportScriptName << "\n"
     << "# Column numbers in the CSVs, from their headers:\n";
  for (const ControllerRun& r : rd.runs) {
    gp << "#   " << r.csv_name << ": t=" << r.t;
    for (int j = 0; j < r.dof; ++j)
      gp << " ql_" << j + 1 << "=" << r.ql[static_cast<size_t>(j)] << " qf_" << j + 1 << "="
         << r.qf[static_cast<size_t>(j)];
    gp << " e_follower=" << r.e_follower << " e_leader=" << r.e_leader << "\n";
  }
  gp << "\nset datafile separator ','\n"
     << "every_n = " << every << "   # plot every n-th row: 1 kHz logs have 30 001 rows\n"
     << "shared_y = 1  # 1: one y range for all panels of a figure; 0: each its own\n"
     << "panel_h = 240\n"
     << "fig_w = 1000; fig_h = 70 + panel_h * " << rd.runs.size() << "\n"
     << "# pngcairo anti-aliases; libgd's png is the fallback for builds without cairo.\n"
     << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
     << "  set terminal pngcairo enhanced size fig_w, fig_h font ',10'\n"
     << "} else {\n"
     << "  set terminal png enhanced size fig_w, fig_h\n"
     << "}\n"
     << "set xlabel 't (s)'\n"
     << "set autoscale xfix\n"
     << "set grid\n"
     << "set key outside right top vertical Left reverse\n"
     << "min(a, b) = a < b ? a : b\n"
     << "max(a, b) = a > b ? a : b\n";
}

/// Figs. 4–6: what each panel plots of one controller's run.
std::vector<FigureSpec> figure_specs(const std::string& about_run) {
  return {
      {&report_figures()[0],
       "Fig. 4  Joint angles: leader (solid) and follower (dashed), " + about_run,
       "joint angle (rad)", false, [](const ControllerRun& r) { return r.name; },
       [](const ControllerRun& r) {
         std::vector<Series> s;
         for (int j = 0; j < r.dof; ++j) {
           const std::string lc = std::string("lc rgb '") + joint_colour(j) + "' lw 1.5";
           s.push_back(
               {col(r.ql[static_cast<size_t>(j)]), lc + " dt 1", joint_label("l", j) + " leader"});
           s.push_back({col(r.qf[static_cast<size_t>(j)]), lc + " dt 2",
                        joint_label("f", j) + " follower"});
         }
         return s;
       }},
      {&report_figures()[1], "Fig. 5  Tracking error q_l - q_f, " + about_run, "q_l - q_f (rad)",
       true,
       [](const ControllerRun& r) {
         return r.rms_tracking_error ? r.name + "   (rms tracking error " +
                                           fmt("%.4g", *r.rms_tracking_error) + " rad)"
                                     : r.name;
       },
       [](const ControllerRun& r) {
         std::vector<Series> s;
         for (int j = 0; j < r.dof; ++j) {
           const size_t k = static_cast<size_t>(j);
           s.push_back({"(column(" + std::to_string(r.ql[k]) + ") - column(" +
                            std::to_string(r.qf[k]) + "))",
                        std::string("lc rgb '") + joint_colour(j) + "' lw 1.5",
                        joint_label("l", j) + " - " + joint_label("f", j)});
         }
         return s;
       }},
      {&report_figures()[2], "Fig. 6  Environment input energy: follower vs leader, " + about_run,
       "energy (J)", true,
       [](const ControllerRun& r) {
         return r.final_energy_error ? r.name + "   (final e_follower - e_leader = " +
                                           fmt("%.4g", *r.final_energy_error) + " J)"
                                     : r.name;
       },
       [](const ControllerRun& r) {
         return std::vector<Series>{
             {col(r.e_follower), "lc rgb '#D55E00' lw 1.5 dt 1", "e_{follower}"},
             {col(r.e_leader), "lc rgb '#0072B2' lw 1.5 dt 2", "e_{leader}"}};
       }},
  };
}

}  // namespace

std::string gnuplot_script(const RunDirectory& rd, int every) {
  std::string about_run = rd.scenario.empty() ? std::string("run") : "scenario " + rd.scenario;
  if (rd.duration) about_run += ", " + fmt("%g", *rd.duration) + " s";
  std::ostringstream gp;
  write_preamble(gp, rd, about_run, every);
  for (const FigureSpec& f : figure_specs(about_run)) write_figure(gp, rd, f);
  if (rd.cut) write_cut_figure(gp, rd, about_run);
  return gp.str();
}

}  // namespace teleop::tools
