#pragma once

#include <string>
#include <vector>

#include "report_inputs.hpp"

// The gnuplot script of `teleop report`. It is written into the run directory and uses
// paths relative to it, so a user can edit it and re-run `gnuplot report.gp` there.
namespace teleop::tools {

struct ReportFigure {
  const char* file;   // PNG name inside the run directory
  const char* about;  // one line for the list of files written
};

/// The figures the script draws, in order: the paper's Figs. 4, 5 and 6.
const std::vector<ReportFigure>& report_figures();

/// The figure of a cutting task (the paper's Fig. 8 as data), drawn when rd.cut.
const ReportFigure& cut_figure();
/// report_figures(), and cut_figure() when the run directory has a cutting task.
std::vector<ReportFigure> figures_for(const RunDirectory& rd);
/// Name of the script inside the run directory.
constexpr const char* kReportScriptName = "report.gp";

/// The script drawing report_figures() for the runs in rd, plotting every `every`-th row.
std::string gnuplot_script(const RunDirectory& rd, int every);

}  // namespace teleop::tools
