// `idmp simulate SCENARIO --out SEQ [--frames N] [--depth-scale S] [--threads N]`: renders a built-in
// or JSON scenario with the Embree simulator into the native sequence layout (docs/interfaces.md 1).
#include <idmp/io/sequence_writer.hpp>
#include <idmp/sim/simulator.hpp>

#include <chrono>
#include <iostream>

#include "cli_args.hpp"
#include "commands.hpp"

namespace {

constexpr const char* kSimulateUsage =
    "usage: idmp simulate SCENARIO --out SEQ [--frames N] [--depth-scale S] [--threads N]\n"
    "  SCENARIO   built-in name (ball_table, ball_table_2cam, arm_workcell) or a scenario .json\n"
    "             (format: docs/scenario-format.md)\n"
    "  --out      sequence directory (SEQ/ for one camera, SEQ/cam0, SEQ/cam1, ... for several)\n"
    "  --frames   number of frames (default: the scenario's)\n"
    "  --depth-scale  PNG units per metre (default 1000)\n";

int simulate(const std::vector<std::string>& args) {
  using namespace idmp::cli;
  const ParsedArgs a(args, "idmp simulate", {{"out"}, {"frames"}, {"depth-scale"}, {"threads"}}, {"SCENARIO"});
  if (a.help()) {
    std::cout << kSimulateUsage;
    return 0;
  }
  const auto threads = limit_threads(a.get_int("threads", 1, 4096));
  idmp::sim::Scenario scenario = idmp::sim::resolve_scenario(a.positional(0));
  if (const auto n = a.get_int("frames", 1, 10'000'000)) scenario.frames = static_cast<int>(*n);
  const double depth_scale = a.get_double("depth-scale").value_or(idmp::kDefaultDepthScale);
  // Checked against every camera's range before rendering: an overflowing scale would write all-zero depth.
  for (std::size_t c = 0; c < scenario.cameras.size(); ++c)
    idmp::SequenceWriter::check_depth_scale(depth_scale, scenario.cameras[c].intrinsics.depth_max_m,
                                            "idmp simulate: --depth-scale (camera " + std::to_string(c) + ")");

  idmp::sim::Simulator sim(std::move(scenario));
  idmp::SequenceWriter writer(a.require("out"), sim.camera_count(), depth_scale);
  double render_ms = 0;
  for (int i = 0; i < sim.frame_count(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto frames = sim.render_all(i);
    render_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    writer.write_frame(frames, sim.time_of(i));
  }
  std::cout << "simulate: wrote " << sim.frame_count() << " frames x " << sim.camera_count() << " camera(s) of '"
            << sim.scenario().name << "' to " << a.require("out") << " (render " << render_ms / sim.frame_count()
            << " ms/frame)\n";
  return 0;
}

}  // namespace

int run_simulate_command(const std::vector<std::string>& args) {
  // Errors end here as one line on stderr, so the command behaves the same called from main() or a test.
  try {
    return simulate(args);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    for (char& c : msg)
      if (c == '\n' || c == '\r') c = ' ';
    std::cerr << (msg.rfind("idmp simulate", 0) == 0 ? "" : "idmp simulate: ") << msg << "\n";
    // Exit 2 for bad arguments or input (InvalidInput and the parsers' errors), 1 for anything else,
    // as main() does for the other commands.
    return dynamic_cast<const std::invalid_argument*>(&e) ? 2 : 1;
  }
}
