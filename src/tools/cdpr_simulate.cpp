// cdpr_simulate: the whole printer on the simulated machine, headless, in lockstep, as fast as
// it goes (closed_loop::ClosedLoop): no ROS master, no wall clock. Prints the main job's
// summary (sim_score's lines), the wall time and the speed-up, the memory, and optionally
// writes a bag with the topics of launch/record.launch plus /sim/truth and a JSON summary.
// SIGINT / SIGTERM end the run early with its summary (a second one kills).
#include <dirent.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cdpr_printer/closed_loop/closed_loop.h"
#include "cdpr_printer/core/config.h"
#include "simulate_bag.h"
#include "simulate_summary.h"
#include "tool_options.h"

using namespace cdpr_printer;

namespace
{
/// Resident and peak memory of this process (MB), from /proc/self/status.
void memoryMb(double* rss_mb, double* peak_mb)
{
  *rss_mb = *peak_mb = 0.0;
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
  {
    long kb = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %ld kB", &kb) == 1)
      *rss_mb = kb / 1024.0;
    else if (std::sscanf(line.c_str(), "VmHWM: %ld kB", &kb) == 1)
      *peak_mb = kb / 1024.0;
  }
}

/// CPU seconds of each thread of this process (/proc/self/task/*/stat), largest first.
std::vector<double> threadCpuSeconds()
{
  std::vector<double> out;
  const long ticks = sysconf(_SC_CLK_TCK);
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr || ticks <= 0)
  {
    return out;
  }
  while (const dirent* entry = readdir(dir))
  {
    if (entry->d_name[0] == '.')
    {
      continue;
    }
    std::ifstream stat(std::string("/proc/self/task/") + entry->d_name + "/stat");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    const std::size_t close = text.rfind(')');
    if (close == std::string::npos)
    {
      continue;
    }
    std::istringstream fields(text.substr(close + 2));
    std::string field;
    double utime = 0.0, stime = 0.0;
    for (int i = 3; i <= 15 && fields >> field; ++i)
    {
      if (i == 14)
        utime = std::atof(field.c_str());
      else if (i == 15)
        stime = std::atof(field.c_str());
    }
    out.push_back((utime + stime) / static_cast<double>(ticks));
  }
  closedir(dir);
  std::sort(out.begin(), out.end(), std::greater<double>());
  return out;
}

class ProgressBar
{
public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  void update(double done_s, double total_s, double wall_s, bool force = false)
  {
    if (!enabled_ || (!force && wall_s - last_wall_s_ < 0.25))
    {
      return;
    }
    last_wall_s_ = wall_s;
    const double f = total_s > 0.0 ? std::min(1.0, done_s / total_s) : 0.0;
    const int width = 30;
    const int filled = static_cast<int>(f * width + 0.5);
    std::fprintf(stderr, "\r[%s%s] %5.1f %%  %8.1f / %.0f s machine, %6.1f s wall, %5.1fx",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(),
                 100.0 * f, done_s, total_s, wall_s, wall_s > 0.0 ? done_s / wall_s : 0.0);
    std::fflush(stderr);
  }
  void finish()
  {
    if (enabled_)
    {
      std::fprintf(stderr, "\n");
    }
  }

private:
  bool enabled_;
  double last_wall_s_ = -1.0;
};

std::string layerLine(const closed_loop::LayerEstimateError& e)
{
  char text[200];
  std::snprintf(text, sizeof(text),
                "layer %d: %.2f mm mean, %.2f mm max (%ld states), mean error (%.2f, %.2f, %.2f) mm",
                e.layer, 1e3 * e.mean_m, 1e3 * e.max_m, e.states, 1e3 * e.mean_error_m.x(),
                1e3 * e.mean_error_m.y(), 1e3 * e.mean_error_m.z());
  return text;
}

volatile std::sig_atomic_t g_stop_signal = 0;

void onStopSignal(int signal) { g_stop_signal = signal; }

void installStopSignals()
{
  struct sigaction sa = {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // the second one kills
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// Writes the JSON summary when asked for; a failure is one line on stderr.
bool writeSummary(const std::string& path, const closed_loop::ClosedLoop* loop,
                  const closed_loop::ClosedLoopOptions& o, const tools::SimulateRunFacts& facts)
{
  if (path.empty())
  {
    return true;
  }
  std::string error;
  if (!tools::writeJsonFile(path, tools::simulateSummaryJson(loop, o, facts), &error))
  {
    std::fprintf(stderr, "cdpr_simulate: --json-summary: %s\n", error.c_str());
    return false;
  }
  return true;
}

/// Steps until the end, a signal or an error (facts->error); the per-layer lines as they end.
void runLoop(closed_loop::ClosedLoop& loop, ProgressBar& bar, double total_s,
             tools::SimulateRunFacts* facts)
{
  const auto wall0 = std::chrono::steady_clock::now();
  const auto wall = [&wall0]
  { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count(); };
  long steps = 0;
  std::size_t layers_reported = 0;
  std::string last_warning;
  try
  {
    while (g_stop_signal == 0 && loop.step())
    {
      if (loop.lastWarning() != last_warning)
      {
        // Stops and refused commands as they happen (a long run's log).
        last_warning = loop.lastWarning();
        bar.finish();
        std::fprintf(stderr, "cdpr_simulate: t = %.2f s: %s\n", loop.machineTime(),
                     last_warning.c_str());
      }
      if (++steps % 100 != 0)
      {
        continue;
      }
      bar.update(loop.machineTime(), total_s, wall());
      // A layer is over when the next one has begun: its line, with the memory then.
      const auto& layers = loop.layerErrors();
      if (layers.size() > layers_reported + 1)
      {
        double rss_mb = 0.0, peak = 0.0;
        memoryMb(&rss_mb, &peak);
        facts->layer_rss_mb.push_back(rss_mb);
        if (loop.layersRequested() > 1)
        {
          bar.finish();
          std::printf("%-28s%s, at %.0f s, RSS %.1f MB, structure %zu points, %ld light-barrier "
                      "crossings\n",
                      "B estimate", layerLine(layers[layers_reported]).c_str(), loop.machineTime(),
                      rss_mb, loop.structurePoints(), loop.lightBarrierCrossings());
          std::fflush(stdout);
        }
        ++layers_reported;
      }
    }
  }
  catch (const std::exception& e)
  {
    bar.finish();
    facts->error = "at t = " + std::to_string(loop.machineTime()) + " s: " + e.what();
    std::fprintf(stderr, "cdpr_simulate: %s\n", facts->error.c_str());
  }
  if (g_stop_signal != 0)
  {
    facts->stopped_by = g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM";
  }
  facts->wall_s = wall();
  bar.update(loop.machineTime(), total_s, facts->wall_s, true);
  bar.finish();
}

/// The text summary after the run (stdout).
void printReport(const closed_loop::ClosedLoop& loop, const tools::SimulateRunFacts& facts,
                 const std::vector<double>& thread_cpu_s, const std::string& bag)
{
  std::printf("\n%s", loop.summary(facts.wall_s).c_str());
  std::printf("%-28s%8.1f s of machine time in %.1f s of wall clock (%.1fx; set-up %.1f s)\n",
              "lockstep run", loop.machineTime(), facts.wall_s,
              facts.wall_s > 0 ? loop.machineTime() / facts.wall_s : 0.0, facts.setup_s);
  if (thread_cpu_s.size() >= 2)
  {
    // On an idle machine the wall time tends to the busiest thread's CPU time.
    std::printf("%-28s%8.1f s and %.1f s of CPU (the two busiest threads)\n", "threads",
                thread_cpu_s[0], thread_cpu_s[1]);
  }
  if (std::isfinite(loop.staticFixError()))
  {
    std::printf("%-28s%8.2f mm (x, y, at rest)\n", "start-up fix vs truth",
                1e3 * loop.staticFixError());
  }
  std::printf("%-28s%8.1f MB after set-up, %.1f MB at the end (peak %.1f MB)\n", "memory (RSS)",
              facts.rss_after_setup_mb, facts.rss_end_mb, facts.rss_peak_mb);
  std::printf("%-28s%8ld\n", "light-barrier crossings", loop.lightBarrierCrossings());
  const core::RunningStatistics& extra = loop.scorer().slackExtraLength();
  std::printf("%-28s%8.2f mm mean, %.2f mm std, %.2f mm max (truth, while printing)\n",
              "slack cable extra length", 1e3 * extra.mean(), 1e3 * extra.stddev(),
              1e3 * extra.maxAbs());
  const auto& layers = loop.layerErrors();
  if (!layers.empty())
  {
    std::printf("%-28s%s\n", "B estimate, first layer", layerLine(layers.front()).c_str());
    if (layers.size() > 1)
    {
      std::printf("%-28s%s\n", "B estimate, last layer", layerLine(layers.back()).c_str());
    }
  }
  if (!loop.lastWarning().empty())
  {
    std::printf("%-28s%s\n", "last warning", loop.lastWarning().c_str());
  }
  if (!facts.stopped_by.empty())
  {
    std::printf("%-28s%s\n", "run stopped by", facts.stopped_by.c_str());
  }
  if (!bag.empty())
  {
    std::printf("%-28s%s\n", "bag", bag.c_str());
  }
  std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv)
{
  installStopSignals();  // from the start: a signal during the set-up still gets its summary
  tools::ToolOptions options(
      "cdpr_simulate", "[options]",
      "The whole printer on the simulated machine, headless, in lockstep and as fast as it goes:\n"
      "plant, sensors, the CiA 402 drives and the winch driver's CANopen master on an in-process\n"
      "bus, the four estimators, the controller; then the main job's summary. Exit status 0:\n"
      "PASS, 1: FAIL, not finished or stopped (SIGINT, SIGTERM), 2: bad option or configuration.");
  options.value("trajectory", core::configPath("trajectories/default.yaml"), "trajectory file")
      .value("layers", "1", "layers to print, more or fewer than the trajectory file's (0: the file's)")
      .value("seed", "42", "seed of the sensor noise (0: the sensors file's)")
      .value("duration-s", "0", "stop after this much machine time (s; 0: when the print is done)")
      .value("bag", "write a rosbag with the topics of record.launch plus /sim/truth")
      .value("pcd-dir", "write the structure model's layers there (layer_NNN.pcd)")
      .value("json-summary", "write the summary there as one JSON object when the run ends")
      .value("light-barrier-rate", "0", "light-barrier crossings per hour of machine time, at random")
      .value("min-self-intersections", "2", "trajectory check (0 for test curves)")
      .flag("constant-radius", "ablation: drum radii stay at their initial value")
      .flag("no-slack-regulation", "ablation: no gamma_t - gamma_m term on the slack cable")
      .flag("no-tilt-correction", "ablation: lidar scans taken as level (IMU not used)")
      .flag("ideal-cables", "ablation: the controller's J^-1 from straight rigid cables")
      .flag("progress", "progress bar on stderr even when it is not a terminal")
      .flag("no-progress", "no progress bar")
      .oneLineErrors();
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  closed_loop::ClosedLoopOptions o;
  tools::SimulateRunFacts facts;
  std::string json_path;
  try
  {
    json_path = options.given("json-summary") ? options.text("json-summary") : "";
    o.trajectory_path = options.text("trajectory");
    o.layers = static_cast<int>(options.integer("layers", 0, 100000));
    o.seed = static_cast<std::uint64_t>(options.integer("seed", 0, 4294967295L));
    o.duration_s = options.number("duration-s", 0.0, 1e8);
    o.light_barrier_rate_per_hour = options.number("light-barrier-rate", 0.0, 3600.0);
    o.min_self_intersections = static_cast<int>(options.integer("min-self-intersections", 0, 1000));
    o.ablations.constant_radius = options.flagSet("constant-radius");
    o.ablations.no_slack_regulation = options.flagSet("no-slack-regulation");
    o.ablations.no_tilt_correction = options.flagSet("no-tilt-correction");
    o.ablations.ideal_cables = options.flagSet("ideal-cables");
    if (options.given("pcd-dir"))
    {
      o.pcd_directory = options.text("pcd-dir");
    }
  }
  catch (const tools::OptionError& e)
  {
    facts.error = e.what();
    writeSummary(json_path, nullptr, o, facts);
    return options.fail(e.what(), std::cerr);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  std::unique_ptr<closed_loop::ClosedLoopObserver> recorder;
  std::unique_ptr<closed_loop::ClosedLoop> loop;
  try
  {
    if (options.given("bag"))
    {
      recorder = tools::makeBagRecorder(options.text("bag"));
    }
    loop = std::make_unique<closed_loop::ClosedLoop>(o, recorder.get());
  }
  catch (const std::exception& e)
  {
    std::cerr << "cdpr_simulate: " << e.what() << std::endl;
    facts.error = e.what();
    writeSummary(json_path, nullptr, o, facts);
    return 2;
  }
  memoryMb(&facts.rss_after_setup_mb, &facts.rss_peak_mb);
  facts.setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  ProgressBar bar(!options.flagSet("no-progress") &&
                  (options.flagSet("progress") || isatty(STDERR_FILENO)));
  // The bar's total: the nominal print time (the run's own limit when it is shorter).
  const double nominal_s = loop->layersRequested() * loop->controller().trajectory().length_m() /
                           loop->controller().trajectoryConfig().speed_m_s;
  const double total_s = o.duration_s > 0.0 ? o.duration_s : std::min(loop->endTime(), nominal_s + 60.0);
  runLoop(*loop, bar, total_s, &facts);
  const std::vector<double> thread_cpu_s = threadCpuSeconds();
  recorder.reset();  // closes the bag
  memoryMb(&facts.rss_end_mb, &facts.rss_peak_mb);
  if (facts.error.empty())
  {
    printReport(*loop, facts, thread_cpu_s, options.given("bag") ? options.text("bag") : "");
  }
  const bool written = writeSummary(json_path, loop.get(), o, facts);
  const bool passed = facts.error.empty() && facts.stopped_by.empty() && loop->finished() &&
                      loop->scorer().passed();
  return passed && written ? 0 : 1;
}
