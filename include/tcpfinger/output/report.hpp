#pragma once
/// @file report.hpp
/// One self-contained HTML file for a result: the summary numbers (peak angles and their
/// times, peak force, maximum temperature, the energy audit), the figures of plot.hpp embedded
/// as SVG data URIs, the finger drawn on a <canvas> from embedded joint positions with a time
/// slider and a play button, the config that made the run and the program version. It loads
/// nothing from anywhere (a Content-Security-Policy forbids it), so it opens offline.
///
/// Self-test: opened with the URL fragment #selftest, the page moves the slider to the first
/// and the last sample, reads back the joint positions it drew (and the canvas pixels there),
/// counts the figures the browser decoded and any errors, and writes key=value lines into
/// <pre id="selftest">. Tests read it with `chromium --headless --dump-dom`.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/output/provenance.hpp"

namespace tcpfinger {

struct JointSummary {
  double max_deg = 0, t_max = 0;  ///< peak (largest) angle, deg, and when, s (time to peak)
  double min_deg = 0, t_min = 0;  ///< smallest angle, deg, and when, s
  double final_deg = 0;           ///< at the last row, deg
};

/// Summary numbers of a result; times are from the first row's time.
struct ReportSummary {
  double t_first = 0, t_last = 0;
  std::size_t rows = 0;
  std::array<JointSummary, 3> joints;     ///< MCP, PIP, DIP
  double force_max = 0, t_force_max = 0;  ///< N, s
  bool has_temperature = false;
  double temperature_max = 0, t_temperature_max = 0;  ///< deg C, s
  bool has_power = false;
  double power_max = 0;  ///< W
  /// With several actuators, each one's peaks and its muscle's thermal audit (then the fields
  /// above are the first one's, and the thermal audit below is empty).
  struct ActuatorSummary {
    std::string name;
    double force_max = 0, t_force_max = 0;  ///< N, s
    bool has_temperature = false;
    double temperature_max = 0, t_temperature_max = 0;  ///< deg C, s
    bool has_power = false;
    double power_max = 0;  ///< W
    /// its thermal audit, J (as the fields of the same names below)
    bool has_thermal_audit = false;
    bool work_coupling = true;
    double e_elec = 0, e_loss = 0, e_stored = 0, w_active = 0, thermal_residual = 0,
           thermal_relative = 0;
  };
  std::vector<ActuatorSummary> actuators;
  // mechanical energy audit over the run (changes from the first to the last row), J:
  // W_tendon = dE_mech + E_damp
  double w_tendon = 0, de_mech = 0, e_damp = 0, mech_residual = 0, mech_relative = 0;
  bool has_impact =
      false;  ///< hard stops: E_impact (the kinetic energy lost at impacts) in the audit
  double e_impact = 0;
  // thermal audit (thermal muscle with an electrical input), J:
  // E_elec = E_loss + E_stored (+ W_active when the muscle's work is drawn from the heat)
  bool has_thermal_audit = false;
  bool work_coupling = true;  ///< from the run record (work_coupling = false disables)
  double e_elec = 0, e_loss = 0, e_stored = 0, w_active = 0, thermal_residual = 0,
         thermal_relative = 0;
  bool has_e_elec = false;  ///< electrical energy column present
};

/// The summary of a result (needs t, q1..q3, F and the energy columns).
ReportSummary Summarise(const CsvTable& result, const Provenance& provenance);

/// A table of (name, value) rows shown in the report's Summary (plain text; escaped there), e.g.
/// the control metrics that the CLI computes for a controlled run.
struct ReportTable {
  std::string id;     ///< the HTML table's id
  std::string title;  ///< its heading
  std::vector<std::array<std::string, 2>> rows;
};

struct ReportOptions {
  std::vector<ReportTable> tables;    ///< extra Summary tables, in order
  PlotOptions plot;                   ///< the figures (their SVGs are embedded)
  bool figures = true;                ///< false: no figures (no gnuplot needed)
  std::filesystem::path figures_dir;  ///< keep the figure files here; empty: a temporary folder
  std::size_t max_samples = 2000;     ///< rows embedded for the slider (evenly spaced, ends kept)
};

/// Writes the report. Throws ToolError if gnuplot is missing (figures), InputError otherwise.
void WriteReport(const CsvTable& result, const Provenance& provenance,
                 const std::filesystem::path& out, const ReportOptions& options);

/// Rows embedded for the slider: 0, k, 2k, ... and the last row, at most max_samples (>= 2).
std::vector<std::size_t> SliderRows(std::size_t rows, std::size_t max_samples);

}  // namespace tcpfinger
