#include "raven/eval/plots.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace raven::eval {
namespace {

namespace fs = std::filesystem;

// The error kinds the thesis plots per target (Figures 4.21-4.25): x, y, z,
// width, height. The range error is in metrics.json and the table.
constexpr int kPlottedErrors[] = {kErrorX, kErrorY, kErrorZ, kErrorWidth, kErrorHeight};

// Colours per pipeline (colour-blind safe pair, then more for safety).
constexpr const char* kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7"};

std::string Number(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

// File-name-safe form of a truth id: [A-Za-z0-9._-], at most 60 characters.
std::string SafeName(const std::string& id) {
  std::string out;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    out += ok ? c : '_';
    if (out.size() >= 60) break;
  }
  if (out.empty() || out.front() == '.') out.insert(out.begin(), '_');
  return out;
}

const TargetResult* FindTarget(const EvalReport& r, const std::string& id) {
  for (const TargetResult& t : r.targets)
    if (t.id == id) return &t;
  return nullptr;
}

struct Range {
  double lo = 0, hi = 0;
  bool empty = true;
  void Add(double v) {
    if (!std::isfinite(v)) return;
    if (empty) lo = hi = v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    empty = false;
  }
};

// Axis limits with a margin, and a minimum span so that a constant series
// (one frame, or errors of exactly 0) still gets a readable axis instead of
// gnuplot's "empty range" adjustment.
std::pair<double, double> Padded(const Range& r, double min_span, double fraction) {
  double lo = r.empty ? 0 : r.lo, hi = r.empty ? 0 : r.hi;
  double span = hi - lo;
  if (span < min_span) {
    const double mid = (lo + hi) / 2;
    lo = mid - min_span / 2;
    hi = mid + min_span / 2;
    span = min_span;
  }
  return {lo - fraction * span, hi + fraction * span};
}

// Exit status of a child run with a timeout; kills it when the time is up.
int WaitWithTimeout(pid_t pid, double timeout_s, bool* timed_out) {
  *timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1000));
  int status = 0;
  while (true) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("gnuplot: waitpid: ") + std::strerror(errno));
    if (std::chrono::steady_clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      *timed_out = true;
      return status;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// The first line of gnuplot's output that says what went wrong.
std::string FirstErrorLine(const fs::path& log) {
  std::ifstream in(log);
  std::string line, first_nonempty;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t^") == std::string::npos) continue;
    if (first_nonempty.empty()) first_nonempty = line;
    if (line.find("rror") != std::string::npos) return line;
  }
  return first_nonempty.empty() ? "no message" : first_nonempty;
}

void RunGnuplot(const std::string& executable, const fs::path& script, const fs::path& log,
                double timeout_s) {
  posix_spawn_file_actions_t actions;
  if (posix_spawn_file_actions_init(&actions) != 0) throw std::runtime_error("gnuplot: cannot spawn");
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::string arg0 = executable, arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, executable.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("gnuplot: cannot run " + executable + ": " + std::strerror(rc));
  bool timed_out = false;
  const int status = WaitWithTimeout(pid, timeout_s, &timed_out);
  if (timed_out)
    throw std::runtime_error("gnuplot: killed after " + Number(timeout_s) + " s (" + script.string() + ")");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                              : "killed by signal " + std::to_string(WTERMSIG(status));
    throw std::runtime_error("gnuplot failed (" + how + "): " + FirstErrorLine(log));
  }
}

// Writes one pipeline's series of one target: the rows with a defined
// normalized distance, in frame order.
// Columns: 1 normalized distance, 2 range m, 3 confidence, 4.. the errors in
// per cent in ErrorKind order.
bool WriteSeries(const fs::path& path, const TargetResult& target, Range* x, Range* range_m,
                 std::array<Range, kNumErrorKinds>* errors) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot create file");
  out << "# normalized_distance range_m confidence ex% ey% ez% er% ew% eh%\n";
  bool any = false;
  for (const TargetFrame& f : target.frames) {
    if (!f.normalized_distance) continue;
    any = true;
    x->Add(*f.normalized_distance);
    range_m->Add(f.range_m);
    out << Number(*f.normalized_distance) << ' ' << Number(f.range_m) << ' ' << Number(f.confidence);
    for (int k = 0; k < kNumErrorKinds; ++k) {
      out << ' ' << (f.errors[k] ? Number(100.0 * *f.errors[k]) : "NaN");
      if (f.errors[k]) (*errors)[k].Add(100.0 * *f.errors[k]);
    }
    out << '\n';
  }
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
  return any;
}

// The true geometric mean size of the target when it is the same (within
// 1 %) in every frame, so that range in metres is a linear function of
// normalized distance and can label the top axis.
std::optional<double> ConstantSizeM(const TargetResult& target) {
  Range g;
  for (const TargetFrame& f : target.frames)
    if (f.normalized_distance && *f.normalized_distance > 0) g.Add(f.range_m / *f.normalized_distance);
  if (g.empty || !(g.lo > 0) || g.hi > g.lo * 1.01) return std::nullopt;
  return (g.lo + g.hi) / 2;
}

// 1, 2 or 5 times a power of ten, the nearest at or above step.
double NiceStep(double step) {
  if (!(step > 0) || !std::isfinite(step)) return 1;
  const double power = std::pow(10.0, std::floor(std::log10(step)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= step * (1 - 1e-9)) return m * power;
  return 10 * power;
}

}  // namespace

ScratchDir::ScratchDir(const fs::path& parent, const std::string& prefix) {
  static std::atomic<int> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::path candidate =
        parent / (prefix + "." + std::to_string(::getpid()) + "." + std::to_string(counter++));
    std::error_code ec;
    if (fs::create_directory(candidate, ec)) {
      path_ = candidate;
      return;
    }
    if (ec && ec != std::errc::file_exists)
      throw std::runtime_error(candidate.string() + ": cannot create folder: " + ec.message());
  }
  throw std::runtime_error(parent.string() + ": cannot create a temporary folder");
}

ScratchDir::~ScratchDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

std::string GnuplotQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (c == '\n' || c == '\r') out += ' ';
    else out += c;
  }
  return out + "'";
}

std::string PlotOptions::Check() const {
  if (gnuplot.empty()) return "gnuplot: empty executable name";
  if (width_px < 100 || width_px > 10000 || height_px < 100 || height_px > 10000)
    return "width_px, height_px: must be in [100, 10000], got " + std::to_string(width_px) + "x" +
           std::to_string(height_px);
  if (!std::isfinite(timeout_s) || !(timeout_s > 0) || timeout_s > 3600)
    return "timeout_s: must be in (0, 3600], got " + Number(timeout_s);
  return {};
}

void RunGnuplotScript(const std::string& executable, const fs::path& script, const fs::path& log,
                      double timeout_s) {
  RunGnuplot(executable, script, log, timeout_s);
}

std::string FindExecutable(const std::string& name) {
  auto executable = [](const fs::path& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
  };
  if (name.empty()) return {};
  if (name.find('/') != std::string::npos) return executable(name) ? name : std::string();
  const char* path_env = std::getenv("PATH");
  const std::string path = path_env ? path_env : "/usr/local/bin:/usr/bin:/bin";
  size_t start = 0;
  while (start <= path.size()) {
    const size_t end = std::min(path.find(':', start), path.size());
    const std::string dir = end > start ? path.substr(start, end - start) : ".";
    const fs::path candidate = fs::path(dir) / name;
    if (executable(candidate)) return candidate.string();
    start = end + 1;
  }
  return {};
}

PlotResult WritePlots(const std::vector<PipelineReport>& pipelines, const fs::path& out_dir,
                      const PlotOptions& options) {
  if (pipelines.empty()) throw std::invalid_argument("WritePlots: no pipeline reports");
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("plot options: " + e);
  PlotResult result;
  const std::string gnuplot = FindExecutable(options.gnuplot);
  if (gnuplot.empty()) return result;
  result.gnuplot_found = true;
  if (!fs::is_directory(out_dir)) throw std::runtime_error(out_dir.string() + ": not a folder");

  ScratchDir temp(out_dir, ".raven-eval-plots");
  std::ostringstream gp;
  gp << "# Written by raven eval: confidence and relative errors against normalized distance.\n"
     << "set terminal pngcairo size " << options.width_px << "," << options.height_px
     << " noenhanced font 'sans,10'\n"
     << "set grid\nset key below horizontal\nset ytics nomirror\n";

  std::set<std::string> used_names;
  std::vector<PlotFile> planned;
  size_t target_number = 0;
  for (const TargetResult& target : pipelines.front().report.targets) {
    ++target_number;
    // One data file per pipeline for this target.
    Range x, range_m;
    std::array<Range, kNumErrorKinds> errors;
    std::vector<std::string> data;
    bool any = false;
    for (size_t i = 0; i < pipelines.size(); ++i) {
      const TargetResult* own = FindTarget(pipelines[i].report, target.id);
      if (!own) {
        data.emplace_back();
        continue;
      }
      // (Built with += : GCC 12 warns falsely (-Wrestrict) on "lit" + string&&.)
      std::string name = "t";
      name += std::to_string(target_number);
      name += "_p";
      name += std::to_string(i);
      name += ".dat";
      const fs::path file = temp.path() / name;
      any = WriteSeries(file, *own, &x, &range_m, &errors) || any;
      data.push_back(file.string());
    }
    if (!any) continue;  // no defined normalized distance: nothing to plot against

    std::string base = SafeName(target.id);
    for (int n = 2; used_names.count(base); ++n) base = SafeName(target.id) + "-" + std::to_string(n);
    used_names.insert(base);
    const std::string who = target.id + " (" + target.label + ")";
    // Distance decreases to the right, as in the thesis's plots: the x range
    // is given high to low.
    const auto [x_lo, x_hi] = Padded(x, 1.0, 0.03);
    const auto [r_lo, r_hi] = Padded(range_m, 1.0, 0.03);
    const std::optional<double> size_m = ConstantSizeM(target);

    // Confidence (Figures 4.7-4.9): against normalized distance above and
    // against range in metres below, both exact whatever the size does.
    {
      PlotFile plot{"confidence_" + base + ".png", target.id, "confidence",
                    "Confidence in detection, " + who};
      gp << "\n# " << plot.title << "\n"
         << "set output " << GnuplotQuote((temp.path() / plot.file).string()) << "\n"
         << "set multiplot layout 2,1 title " << GnuplotQuote(plot.title) << "\n"
         << "set yrange [0:1.05]\nset ylabel 'confidence'\n"
         << "set xrange [" << Number(x_hi) << ":" << Number(x_lo) << "]\n"
         << "set xlabel 'normalized distance (range / sqrt(width * height))'\n"
         << "plot ";
      for (size_t i = 0, n = 0; i < pipelines.size(); ++i) {
        if (data[i].empty()) continue;
        gp << (n++ ? ", " : "") << GnuplotQuote(data[i]) << " using 1:3 with linespoints lw 2 pt 7 ps 0.5 lc rgb '"
           << kColours[i % 4] << "' title " << GnuplotQuote(pipelines[i].name);
      }
      gp << "\nset xrange [" << Number(r_hi) << ":" << Number(r_lo) << "]\n"
         << "set xlabel 'range (m)'\nplot ";
      for (size_t i = 0, n = 0; i < pipelines.size(); ++i) {
        if (data[i].empty()) continue;
        gp << (n++ ? ", " : "") << GnuplotQuote(data[i]) << " using 2:3 with linespoints lw 2 pt 7 ps 0.5 lc rgb '"
           << kColours[i % 4] << "' title " << GnuplotQuote(pipelines[i].name);
      }
      gp << "\nunset multiplot\nset output\n";
      planned.push_back(std::move(plot));
    }

    // Errors (Figures 4.21-4.30) with the confidence on the second y axis.
    for (int k : kPlottedErrors) {
      const bool positional = k <= kErrorZ;
      const std::string kind = ErrorKindName(k);
      PlotFile plot{"error_" + kind + "_" + base + ".png", target.id, kind,
                    std::string("Relative ") + (positional ? kind + "-direction error" : kind + " error") +
                        ", " + who};
      Range y = errors[k];
      y.Add(0.0);  // keep the zero line in view
      const auto [y_lo, y_hi] = Padded(y, 1.0, 0.08);
      gp << "\n# " << plot.title << "\n"
         << "set output " << GnuplotQuote((temp.path() / plot.file).string()) << "\n"
         << "set title " << GnuplotQuote(plot.title) << "\n"
         << "set xrange [" << Number(x_hi) << ":" << Number(x_lo) << "]\n"
         << "set xlabel 'normalized distance (range / sqrt(width * height))'\n"
         << "set yrange [" << Number(y_lo) << ":" << Number(y_hi) << "]\n"
         << "set ylabel " << GnuplotQuote(positional ? "relative " + kind + " error (% of straight-line distance)"
                                              : "relative " + kind + " error (% of true " + kind + ")")
         << "\nset y2range [0:1.05]\nset y2tics\nset y2label 'confidence'\n";
      if (size_m) {
        // Tics every NiceStep metres: gnuplot's automatic tics on a linked
        // axis fall where the x1 tics are, at odd ranges.
        gp << "set link x2 via x*" << Number(*size_m) << " inverse x/" << Number(*size_m) << "\n"
           << "set xtics nomirror\nset x2tics " << Number(NiceStep((x_hi - x_lo) * *size_m / 6)) << "\n"
           << "set x2label 'range (m)'\n";
      }
      gp << "plot 0 axes x1y1 with lines lc rgb '#999999' notitle";
      for (size_t i = 0; i < pipelines.size(); ++i) {
        if (data[i].empty()) continue;
        gp << ", " << GnuplotQuote(data[i]) << " using 1:" << 4 + k << " with points pt 7 ps 0.7 lc rgb '"
           << kColours[i % 4] << "' title " << GnuplotQuote(pipelines[i].name + " error");
        gp << ", " << GnuplotQuote(data[i]) << " using 1:3 axes x1y2 with lines dt 2 lw 1.5 lc rgb '"
           << kColours[i % 4] << "' title " << GnuplotQuote(pipelines[i].name + " confidence");
      }
      gp << "\nset output\nunset title\nunset y2tics\nunset y2label\nset y2range [*:*]\n";
      if (size_m) gp << "unset link x2\nunset x2tics\nunset x2label\nset xtics mirror\n";
      planned.push_back(std::move(plot));
    }
  }
  if (planned.empty()) return result;

  const fs::path script = temp.path() / "plots.gp";
  {
    std::ofstream out(script);
    out << gp.str();
    out.close();
    if (!out) throw std::runtime_error(script.string() + ": write failed");
  }
  RunGnuplot(gnuplot, script, temp.path() / "gnuplot.log", options.timeout_s);

  // Rendered in the temporary folder of the same file system: a rename puts
  // each complete PNG in place at once.
  for (const PlotFile& plot : planned) {
    const fs::path rendered = temp.path() / plot.file;
    std::error_code ec;
    if (!fs::is_regular_file(rendered) || fs::file_size(rendered, ec) == 0)
      throw std::runtime_error(rendered.string() + ": gnuplot wrote no image (" +
                               FirstErrorLine(temp.path() / "gnuplot.log") + ")");
    fs::rename(rendered, out_dir / plot.file, ec);
    if (ec) throw std::runtime_error((out_dir / plot.file).string() + ": cannot rename: " + ec.message());
    result.files.push_back(plot);
  }
  return result;
}

}  // namespace raven::eval
