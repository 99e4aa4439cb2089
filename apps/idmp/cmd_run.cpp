// `idmp run SEQ --out DIR ...`: maps a sequence frame by frame and writes frames.csv, the query answers
// and summary.json (docs/interfaces.md section 3). All inputs are checked before the first update so a typo
// fails in milliseconds, not after an hour of mapping.
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>
#include <idmp/io/points_io.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/mapper.hpp>
#include <nlohmann/json.hpp>
#include <oneapi/tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "cli_args.hpp"
#include "cli_config.hpp"
#include "commands.hpp"
#include "run_report.hpp"
#include "run_robot.hpp"

namespace fs = std::filesystem;
using namespace idmp::cli;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct FrameRange {
  std::size_t begin = 0, end = 0;
};

FrameRange parse_frames(const ParsedArgs& a, std::size_t n) {
  FrameRange r{0, n};
  const auto s = a.get("frames");
  if (!s) return r;
  const auto colon = s->find(':');
  if (colon == std::string::npos) a.fail("--frames: expected A:B, got '" + *s + "'");
  auto part = [&](const std::string& p, std::size_t dflt) {
    if (p.empty()) return dflt;
    const auto v = to_double(p);
    if (!v || *v < 0 || *v != static_cast<double>(static_cast<std::size_t>(*v)))
      a.fail("--frames: expected A:B with non-negative integers, got '" + *s + "'");
    return static_cast<std::size_t>(*v);
  };
  r.begin = part(s->substr(0, colon), 0);
  r.end = part(s->substr(colon + 1), n);
  if (r.begin >= r.end || r.end > n)
    a.fail("--frames: " + *s + " is empty or outside the sequence's frames 0:" + std::to_string(n));
  return r;
}

std::set<std::size_t> parse_query_frames(const ParsedArgs& a, const FrameRange& r) {
  const std::string s = a.get("query-frames").value_or("last");
  std::set<std::size_t> out;
  if (s == "last") return {r.end - 1};
  if (s == "all") {
    for (std::size_t i = r.begin; i < r.end; ++i) out.insert(i);
    return out;
  }
  std::stringstream ss(s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    const auto v = to_double(tok);
    if (!v || *v < 0 || *v != static_cast<double>(static_cast<std::size_t>(*v)))
      a.fail("--query-frames: expected all, last or N,M,..., got '" + s + "'");
    const auto f = static_cast<std::size_t>(*v);
    if (f < r.begin || f >= r.end)
      a.fail("--query-frames: frame " + tok + " is outside the frames mapped (" + std::to_string(r.begin) + ":" +
             std::to_string(r.end) + ")");
    out.insert(f);
  }
  return out;
}

void require_parent_dir(const ParsedArgs& a, const std::string& opt, const std::string& path) {
  const fs::path parent = fs::absolute(path).parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) a.fail("--" + opt + ": directory '" + parent.string() + "' does not exist");
}

std::string frame_name(std::size_t i) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "frame_%06zu.csv", i);
  return buf;
}

}  // namespace

int run_run_command(const std::vector<std::string>& args) {
  const ParsedArgs a(args, "idmp run",
                     {{"out"}, {"format"}, {"config"}, {"queries"}, {"query-frames"}, {"frames"}, {"threads"},
                      {"resolution"}, {"save-map"}, {"save-points"}, {"slice", true, true}, {"quiet", false}, {"robot"},
                      {"base"}},
                     {"SEQ"});
  if (a.help()) {
    std::cout << "usage: idmp run SEQ --out DIR [--format auto|idmp|7scenes|replica|tum] [--config FILE.json]\n"
                 "  [--queries Q.csv] [--query-frames all|last|N,M,...] [--frames A:B] [--threads N]\n"
                 "  [--resolution M] [--save-map FILE] [--save-points FILE.ply] [--slice z=H|x=X|y=Y ...] [--quiet]\n"
                 "  [--robot ur5|panda [--base x,y,z[,roll,pitch,yaw]]]\n"
                 "--resolution M rescales every default derived from the resolution; keys set in --config keep\n"
                 "their values (see 'idmp config --config FILE --resolution M' for the effective config)\n"
                 "--robot filters the robot out of the map: its collision spheres at each frame's joint state\n"
                 "(SEQ/joints.txt, one line 'timestamp q0 q1 ...' per frame) plus self_filter_margin_m; --base is\n"
                 "its base pose in the world (metres, radians; default the origin)\n";
    return 0;
  }
  // 1. Every argument and input file, before any mapping.
  const std::string out_dir = a.require("out");
  const auto threads_opt = a.get_int("threads", 1, 4096);
  const auto thread_limit = limit_threads(threads_opt);
  const idmp::MapperConfig cfg = idmp::cli::resolve_config(a.get("config"), a.get_double("resolution"));
  const auto reader = idmp::SequenceReader::open(a.positional(0), a.get("format").value_or("auto"));
  const FrameRange range = parse_frames(a, reader->num_frames());
  const std::unique_ptr<RobotFilter> robot = RobotFilter::from_args(a, *reader);
  std::optional<Eigen::Matrix3Xd> queries;
  if (const auto q = a.get("queries")) queries = idmp::read_query_csv(*q);
  if (!queries && a.has("query-frames")) a.fail("--query-frames needs --queries");
  const std::set<std::size_t> query_frames = queries ? parse_query_frames(a, range) : std::set<std::size_t>{};
  std::vector<SliceSpec> slices;
  for (const auto& s : a.all("slice")) slices.push_back(parse_slice_spec(s, "idmp run: --slice"));
  std::error_code ec;
  fs::create_directories(fs::path(out_dir) / (queries ? "queries" : ""), ec);
  if (!fs::is_directory(out_dir, ec)) a.fail("--out: cannot create directory '" + out_dir + "'");
  for (const char* opt : {"save-map", "save-points"})
    if (const auto p = a.get(opt)) require_parent_dir(a, opt, *p);
  std::ofstream frames_csv(fs::path(out_dir) / "frames.csv");
  if (!frames_csv) a.fail("--out: cannot write '" + (fs::path(out_dir) / "frames.csv").string() + "'");
  write_frames_csv_header(frames_csv);

  // 2. The mapping loop.
  auto mapper_owned = std::make_unique<idmp::Mapper>(cfg);
  idmp::Mapper& mapper = *mapper_owned;
  RunReport report;
  Progress progress(range.end - range.begin, a.has("quiet"));
  std::vector<double> d, g, v, sd;
  std::vector<idmp::DepthFrame> frames;  // reused: its depth buffers are not faulted in again each frame
  for (std::size_t i = range.begin; i < range.end; ++i) {
    auto t0 = Clock::now();
    reader->frame(i, frames);
    const std::span<const idmp::RobotSphere> robot_W =
        robot ? robot->spheres_at(i) : std::span<const idmp::RobotSphere>{};
    report.load_ms.push_back(ms_since(t0));
    t0 = Clock::now();
    const idmp::UpdateStats st = mapper.update(frames, robot_W);
    const double update_ms = ms_since(t0);
    report.add(st, update_ms);
    write_frames_csv_row(frames_csv, i, st, update_ms);
    if (queries && query_frames.count(i)) {
      const auto snap = mapper.snapshot();
      report.query_us += answer_queries(*snap, *queries, d, g, v, &sd);
      report.query_points += static_cast<std::size_t>(queries->cols());
      std::vector<std::uint8_t> observed(static_cast<std::size_t>(queries->cols()));
      mapper.observed()->observed(*queries, observed);
      idmp::write_answer_csv((fs::path(out_dir) / "queries" / frame_name(i)).string(), *queries, d, g, v, sd, observed, true);
    }
    progress.tick(st.train_points);
  }
  frames_csv.close();
  if (!frames_csv) a.fail("--out: writing frames.csv failed (disk full?)");
  progress.finish();

  // 3. Final outputs. Everything they need from the mapper is taken first; then the mapper goes (its
  // point store, surface index, per-point counters and update scratch: ~15 MB at 2 cm, RESULTS
  // section 40), so that the sample queries' variance factors and the outputs reuse those bytes instead
  // of raising the peak. The snapshot keeps the field's leaves and index alive on its own.
  const auto snap = mapper.snapshot();
  const auto observed = mapper.observed();
  const Eigen::Matrix3Xd points = mapper.training_points();
  const Eigen::Matrix3Xd normals = a.has("save-map") ? mapper.training_normals() : Eigen::Matrix3Xd();
  mapper_owned.reset();
  if (!queries) report.measure_sample_queries(*snap, points);
  if (const auto p = a.get("save-map")) idmp::save_map(*p, cfg, points, normals, observed.get());
  if (const auto p = a.get("save-points")) idmp::write_points_ply(*p, points);
  for (const SliceSpec& s : slices) {
    char name[64];
    std::snprintf(name, sizeof name, "slice_%c_%g.png", "xyz"[s.axis], s.offset_m);
    render_slice(*snap, points, s, (fs::path(out_dir) / name).string());
  }
  const int threads = threads_opt ? static_cast<int>(*threads_opt) : tbb::this_task_arena::max_concurrency();
  nlohmann::ordered_json extra = {{"sequence", a.positional(0)},
                          {"format", idmp::to_string(reader->format())},
                          {"cameras", reader->num_cameras()},
                          {"first_frame", range.begin},
                          {"threads", threads},
                          {"version", kVersion},
                          {"config", nlohmann::ordered_json::parse(idmp::config_to_json(cfg))},
                          {"observed", {{"voxel_m", observed->voxel_m()},
                                        {"voxels", observed->num_observed_voxels()},
                                        {"bricks", observed->num_bricks()},
                                        {"bytes", observed->memory_bytes()}}}};
  if (robot) extra["robot"] = robot->summary();
  report.write_summary((fs::path(out_dir) / "summary.json").string(), points.cols(), extra);
  return 0;
}
