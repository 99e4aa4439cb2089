// `idmp` entry point: dispatches to the subcommands and turns every failure into one stderr line and a
// non-zero exit code (2 = bad argument or input, 1 = anything else), never a crash.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "commands.hpp"

namespace {

const char* kUsage =
    "usage: idmp <command> [options]\n"
    "\n"
    "  run SEQ --out DIR [--format auto|idmp|7scenes|replica|tum] [--config FILE.json]\n"
    "          [--queries Q.csv] [--query-frames all|last|N,M,...] [--frames A:B] [--threads N]\n"
    "          [--resolution M] [--save-map FILE] [--save-points FILE.ply] [--slice z=H|x=X|y=Y ...]\n"
    "          [--robot ur5|panda [--base x,y,z[,roll,pitch,yaw]]]   (self-filter with SEQ/joints.txt)\n"
    "        map a depth sequence; writes frames.csv, queries/frame_NNNNNN.csv, summary.json\n"
    "  query MAPFILE --queries Q.csv --out ANSWERS.csv [--threads N]\n"
    "        answer distance, gradient and variance at the query points of a saved map\n"
    "  slice MAPFILE --out F.png (--z H | --axis x|y|z --offset M) [--extent umin,umax,vmin,vmax]\n"
    "          [--res M] [--threads N]\n"
    "        heat map of the distance on a plane, with gradient arrows\n"
    "  config [--config FILE.json] [--resolution M]\n"
    "        print every configuration key with its (effective) value as JSON\n"
    "  simulate SCENARIO --out SEQ      render a sequence with the built-in simulator\n"
    "  plan (--map MAPFILE | --seq SEQ) --robot ur5|panda --planner chomp|reactive|rrtconnect ...\n"
    "  help | --help, --version | -V\n";

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

int dispatch(const std::string& cmd, const std::vector<std::string>& rest) {
  if (cmd == "run") return run_run_command(rest);
  if (cmd == "query") return run_query_command(rest);
  if (cmd == "config") return run_config_command(rest);
  if (cmd == "slice") return run_slice_command(rest);
  if (cmd == "simulate") return run_simulate_command(rest);
  if (cmd == "plan") return run_plan_command(rest);
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    std::cout << kUsage;
    return 0;
  }
  if (cmd == "--version" || cmd == "-V" || cmd == "version") {
    std::cout << "idmp " << idmp::cli::kVersion << "\n";
    return 0;
  }
  std::cerr << "idmp: unknown command '" << one_line(cmd) << "' (commands: run, query, slice, config, simulate, plan, help)\n";
  return 2;
}

// A CLI choice, not the library's (which never tunes the allocator): blocks of 1 MB and more get their
// own mappings, returned to the system when freed. glibc's default threshold starts at 128 KB but rises
// to the size of every larger block freed (up to 32 MB); after that the per-frame blocks of about 1 MB
// (each depth image read, 1.2 MB at 640 x 480) are carved from the heap between long-lived blocks and
// leave holes there that stay resident. With the fixed threshold `idmp run` at 2 cm on 7-Scenes 0:200
// peaks ~4-6 MB lower; 256 KB saved ~8 MB more but cost 10x the page faults and ~10 % update time
// (RESULTS section 40).
// A fixed mmap threshold also fixes the trim threshold at glibc's 128 KB (the dynamic one would follow it
// to 2 MB): since the update frees its samples and view before the refit (RESULTS section 44), frees near
// the top of the heap then handed pages back that the next frame faulted in again (2.3x main's page faults
// and sys time at 2 cm). A 2 MB trim threshold brings them back down. One arena for every thread
// (M_ARENA_MAX 1) saved another ~1.5 MB at 2 cm, but the Frustum Field's workers, which allocate side by
// side, then contend for its one lock: that stage took 2-4 ms longer and the update ~7% (RESULTS section 46), so
// each thread keeps its own arena.
// IDMP_MALLOC_DEFAULTS=1 keeps glibc's defaults (for those comparisons).
void tune_allocator() {
  const char* keep = std::getenv("IDMP_MALLOC_DEFAULTS");
  if (keep && *keep && std::string(keep) != "0") return;
  mallopt(M_MMAP_THRESHOLD, 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 2 * 1024 * 1024);
}

}  // namespace

int main(int argc, char** argv) {
  tune_allocator();
  if (argc < 2) {
    std::cerr << "idmp: missing command (run, query, slice, config, simulate, plan; see 'idmp help')\n";
    return 2;
  }
  const std::string cmd = argv[1];
  const std::vector<std::string> rest(argv + 2, argv + argc);
  try {
    return dispatch(cmd, rest);
  } catch (const std::invalid_argument& e) {  // idmp::InvalidInput and the parsers' own errors
    const std::string msg = one_line(e.what());
    std::cerr << (msg.rfind("idmp ", 0) == 0 ? "" : "idmp " + one_line(cmd) + ": ") << msg << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "idmp " << one_line(cmd) << ": out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "idmp " << one_line(cmd) << ": " << one_line(e.what()) << "\n";
    return 1;
  } catch (...) {
    std::cerr << "idmp " << one_line(cmd) << ": unknown error\n";
    return 1;
  }
}
