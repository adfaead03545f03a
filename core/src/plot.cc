#include "trms/plot.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <unistd.h>

#include "trms/errors.h"
#include "trms/io.h"
#include "trms/output_policy.h"

namespace trms {

namespace {
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else out += c;
  }
  return out + "'";
}
}  // namespace

bool GnuplotAvailable() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

int CsvColumn(const std::string& csv_path, const std::string& name) {
  const std::string text = ReadFile(output_internal::StagedPath(csv_path));
  const std::string header = text.substr(0, text.find('\n'));
  std::istringstream ss(header);
  std::string field;
  int col = 0;
  while (std::getline(ss, field, ',')) {
    ++col;
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(field.begin());
    if (field == name) return col;
  }
  throw InputError(csv_path + ": no column '" + name + "' to plot");
}

void RenderFigure(const Figure& fig, const std::string& png_path) {
  if (!GnuplotAvailable()) {
    throw InputError("gnuplot not found on PATH (scripts/setup.sh installs gnuplot-nox); cannot "
                     "write " + png_path);
  }
  namespace fs = std::filesystem;
  const fs::path target(ResolveOutputPath(png_path));
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string tmp_png =
      (dir / ("." + target.filename().string() + ".tmp" + std::to_string(getpid()))).string();
  const int n = static_cast<int>(fig.panels.size());
  std::ostringstream gp;
  gp << "set terminal pngcairo size " << fig.width << "," << (fig.panel_height * n + 60)
     << " font 'sans,10' noenhanced\n";
  gp << "set output " << Quote(tmp_png) << "\n";
  gp << "set datafile separator ','\n";
  gp << "set key outside right top\nset grid\n";
  gp << "set multiplot layout " << n << ",1 title " << Quote(fig.title) << "\n";
  gp << "set lmargin 12\nset rmargin 28\n";
  for (int i = 0; i < n; ++i) {
    const PlotPanel& p = fig.panels[i];
    gp << "set ylabel " << Quote(p.ylabel) << "\n";
    gp << (i + 1 == n ? "set xlabel " + Quote(fig.xlabel) + "\n" : "unset xlabel\n");
    gp << (p.log_y ? "set logscale y\n" : "unset logscale y\n");
    gp << "plot ";
    bool first = true;
    for (const PlotLine& l : p.lines) {
      gp << (first ? "" : ", ") << Quote(output_internal::StagedPath(l.data_file))
         << " skip 1 using ";
      if (l.using_spec.empty()) {
        gp << l.x_column << ":" << l.y_column;
      } else {
        gp << l.using_spec;
      }
      gp << " with " << l.style << " title " << Quote(l.title);
      first = false;
    }
    for (double h : p.hlines) {
      gp << (first ? "" : ", ") << FormatDouble(h) << " with lines dt 3 lc rgb 'gray40' notitle";
      first = false;
    }
    gp << "\n";
  }
  gp << "unset multiplot\nset output\n";
  const std::string script_path = tmp_png + ".gp";
  {
    // The script is scratch, never an output: written directly, not staged.
    std::FILE* f = std::fopen(script_path.c_str(), "w");
    if (!f) throw InputError(png_path + ": cannot write in its folder");
    const std::string text = gp.str();
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok) {
      std::remove(script_path.c_str());
      throw InputError(png_path + ": cannot write in its folder");
    }
  }
  const std::string cmd = "gnuplot " + Quote(script_path) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string output;
  if (pipe) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  }
  const int rc = pipe ? pclose(pipe) : -1;
  std::remove(script_path.c_str());
  if (rc != 0 || !fs::exists(tmp_png)) {
    std::remove(tmp_png.c_str());
    throw InputError("gnuplot failed for " + png_path + ": " + Printable(output, 400));
  }
  CommitTemporaryFile(tmp_png, png_path);
}

}  // namespace trms
