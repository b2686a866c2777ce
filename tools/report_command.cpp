// `teleop report DIR`: the paper's Figs. 4-6 as PNGs from a `teleop sim --out DIR` run.
// The figures are drawn by gnuplot from a script left in DIR, so that users can restyle
// them without touching this program.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "recording_input.hpp"
#include "report_inputs.hpp"
#include "report_process.hpp"
#include "report_script.hpp"
#include "sweep_report.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;

struct ReportOptions {
  std::string dir;
  int every = 10;
  std::string gnuplot = "gnuplot";
  RecordingMergeOptions recording;  // FILE.mcap: --config, --set, --pair, --out
};

int run_report(const ReportOptions& o) {
  if (is_sweep_directory(o.dir)) return run_sweep_report(o.dir, o.gnuplot);  // docs/sweep.md
  std::string dir = o.dir;
  if (is_recording_path(o.dir)) {  // merged into a folder first (docs/recording.md)
    RecordingMergeOptions m = o.recording;
    m.path = o.dir;
    if (const int rc = merge_recording_file("teleop report", m, dir); rc != 0) return rc;
  }
  RunDirectory rd;
  try {
    rd = load_run_directory(dir);
  } catch (const ReportInputError& e) {
    std::cerr << "teleop report: " << e.what() << "\n";
    return kExitUsage;
  }

  const fs::path script = rd.dir / kReportScriptName;
  {
    std::ofstream out(script, std::ios::binary | std::ios::trunc);
    out << gnuplot_script(rd, o.every);
    out.close();
    if (!out) {
      std::cerr << "teleop report: " << script.string() << ": cannot write\n";
      return 1;
    }
  }
  // Figures left over from an earlier report would otherwise pass the check below even if
  // this gnuplot run failed to write them.
  for (const ReportFigure& f : figures_for(rd)) {
    std::error_code ec;
    fs::remove(rd.dir / f.file, ec);
  }

  const ProcessResult p = run_process({o.gnuplot, kReportScriptName}, rd.dir.string());
  if (!p.started) {
    if (p.failed_step == "exec" && (p.error == ENOENT || p.error == ENOTDIR)) {
      std::cerr << "teleop report: '" << o.gnuplot
                << "' not found: gnuplot is needed to draw the figures; install it "
                   "(Debian/Ubuntu: apt-get install gnuplot-nox) and re-run, or run "
                   "`gnuplot "
                << kReportScriptName << "` in " << rd.dir.string()
                << " (the script has been written)\n";
    } else {
      std::cerr << "teleop report: cannot run '" << o.gnuplot << "' (" << p.failed_step
                << "): " << std::strerror(p.error) << "\n";
    }
    return 1;
  }
  if (!p.ok()) {
    std::cerr << "teleop report: gnuplot failed on " << script.string() << " ("
              << (p.signal ? "killed by signal " + std::to_string(p.signal)
                           : "exit status " + std::to_string(p.exit_code))
              << ")\n";
    return 1;
  }
  for (const ReportFigure& f : figures_for(rd)) {
    std::error_code ec;
    const fs::path png = rd.dir / f.file;
    if (!fs::is_regular_file(png, ec) || fs::file_size(png, ec) == 0) {
      std::cerr << "teleop report: gnuplot exited normally but did not write " << png.string()
                << "\n";
      return 1;
    }
  }

  std::cout << "teleop report: " << rd.runs.size() << " controller(s):";
  for (const ControllerRun& r : rd.runs) std::cout << " " << r.name;
  std::cout << "\nwrote " << script.string() << "  (gnuplot script; edit and re-run)\n";
  for (const ReportFigure& f : figures_for(rd))
    std::cout << "wrote " << (rd.dir / f.file).string() << "  " << f.about << "\n";
  return 0;
}

}  // namespace

Action add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  app.add_option("dir", o->dir,
                 "run directory with summary.json and <controller>.csv "
                 "(the --out of `teleop sim`), a sweep directory (`teleop sweep`: "
                 "stability maps), or a recording FILE.mcap (`teleop record`)")
      ->required();
  app.add_option("--every", o->every, "plot every N-th row of the CSVs (default 10)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--gnuplot", o->gnuplot, "gnuplot program to run (default: gnuplot on PATH)");
  app.add_option("--config", o->recording.config,
                 "with FILE.mcap: the scenario the programs ran (default: scenario.json beside "
                 "FILE)");
  app.add_option("--set", o->recording.sets, "with FILE.mcap: override a config field: path=value")
      ->type_name("K=V");
  app.add_option("--pair", o->recording.pair,
                 "with FILE.mcap: the pair to report (default: the recording's only one)")
      ->check(CLI::Range(0L, 1'000'000L));
  app.add_option("--out", o->recording.out,
                 "with FILE.mcap: the folder for the merged run and the figures (default: FILE "
                 "without .mcap)");
  std::string footer = "Writes into DIR, one panel per controller:";
  for (const ReportFigure& f : report_figures())
    footer += std::string("\n  ") + f.file + "  " + f.about;
  footer += std::string("\n  ") + kReportScriptName + "  the gnuplot script drawing them";
  app.footer(footer);
  return [o] { return run_report(*o); };
}

}  // namespace teleop::tools
