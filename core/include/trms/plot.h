// Plots through gnuplot (Debian package gnuplot-nox; scripts/setup.sh installs
// it). A figure is a stack of panels sharing the x axis; each line reads two
// columns of a CSV data file. The PNG is written atomically.
#pragma once

#include <string>
#include <vector>

namespace trms {

struct PlotLine {
  std::string data_file;  // CSV with a header row
  int x_column = 1;       // 1-based column numbers
  int y_column = 2;
  std::string title;
  std::string style = "lines";  // gnuplot "with" clause, e.g. "lines dt 2"
  // When set, used verbatim as gnuplot's "using" clause instead of
  // x_column:y_column, e.g. "1:($2-$4)" or "1:2:3" (with filledcurves).
  std::string using_spec;
};

struct PlotPanel {
  std::string ylabel;
  std::vector<PlotLine> lines;
  std::vector<double> hlines;  // horizontal reference lines (e.g. input bounds)
  bool log_y = false;          // logarithmic y axis
};

struct Figure {
  std::string title;
  std::string xlabel = "t [s]";
  std::vector<PlotPanel> panels;
  int width = 1200;
  int panel_height = 260;
};

// True when the gnuplot executable is on PATH.
bool GnuplotAvailable();

// Renders `fig` to `png_path`. Throws InputError when gnuplot is missing or
// fails (its message included).
void RenderFigure(const Figure& fig, const std::string& png_path);

// 1-based column of `name` in the header of a CSV file, or throws.
int CsvColumn(const std::string& csv_path, const std::string& name);

}  // namespace trms
