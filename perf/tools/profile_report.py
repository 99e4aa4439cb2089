#!/usr/bin/env python3
"""Summarises a `perf report --no-children --sort symbol --stdio` listing of `idmp run` (see perf/profile.sh).

Prints the top symbols by self time, the same samples grouped by the mapper stage whose code the symbol
belongs to, and the per-stage medians from summary.json ("stages_ms_median", else the means).

Stage of a symbol: by where the function lives in libidmp/src (table STAGES below). The Frustum Field fit and
the map refit run the same GP fitting code (DistanceField::refit, fit_leaf, LocalGP), so a self-time profile
cannot tell them apart: they form one group "fit", to be split by their UpdateStats times.
"""
import argparse
import json
import re
import sys

# (group, UpdateStats stages it covers, regex on the demangled symbol); first match wins.
STAGES = [
    ("kernel", "-", r"^\[k\]"),
    ("load (frame I/O, outside update)", "-", r"read_depth_png|libpng|libz\.|SequenceReader"),
    ("points", "ms_points", r"backproject|VoxelAccumulator|downsample|depth_edge|FramePoints"),
    ("cull", "ms_cull", r"LeafCuller|leaf_cull|rtc|embree|Embree|frustum_contains|Frustum::"),
    ("fit (frustum_field + refit)", "ms_frustum_field + ms_refit", r"build_snapshot_index"),  # publish after refit
    ("frustum projection (cull + removal in rules)", "ms_cull + ms_rules", r"idmp::detail::project$|in_frustum"),
    ("query", "ms_query", r"accumulate_field|field_query|FieldSnapshot|SnapshotIndex|LeafBvh|leaf_bvh|query"),
    ("rules (fusion, removal, insertion, observed space)", "ms_rules",
     r"SurfaceIndex|fusion|fuse|removal|remov|ObservedSpace|mark_brick|grow_per_point|Mapper::update"),
    ("fit (frustum_field + refit)", "ms_frustum_field + ms_refit",
     r"fit_leaf|LocalGP|kernel_matrix|kernel_block|leaf_rowsums|sums<|accumulate_rows|split_blocks|thin_leaf|"
     r"DistanceField::|PointStore|Eigen::|llt|LLT|triangular|gebp|gemm|ThinnedLeaf|CellKey"),
    ("allocator / libc", "-", r"malloc|free|memset|memcpy|memmove|brk|_int_|mmap|munmap|operator new|operator delete"),
    ("threads (TBB scheduling)", "-", r"tbb|sched_yield|futex|pthread"),
]
STAGE_KEYS = ["points", "frustum_field", "cull", "query", "rules", "refit", "total"]
# "  16.00%  idmp   [.] idmp::detail::accumulate_field" (perf report --sort dso,symbol)
LINE = re.compile(r"^\s*([0-9.]+)%\s+(\S+)\s+(\[[^\]]+\])\s+(.*?)\s*(?:-\s+-\s*)?$")


def parse_symbols(path):
    rows = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            m = LINE.match(line)
            if m:
                kind = m.group(3) if m.group(3) == "[k]" else f"{m.group(3)} {m.group(2)}:"
                rows.append((float(m.group(1)), kind, m.group(4).strip()))
    samples = 0
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = re.match(r"^# Samples: (\S+)", line)
            if m:
                text = m.group(1)
                mult = {"K": 1e3, "M": 1e6}.get(text[-1], 1)
                samples = int(float(text.rstrip("KM")) * mult)
                break
    return rows, samples


def group_of(kind, sym):
    full = f"{kind} {sym}"
    for name, _, pattern in STAGES:
        if re.search(pattern, full):
            return name
    return "other"


def short(sym, width=100):
    return sym if len(sym) <= width else sym[: width - 3] + "..."


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("symbols")
    ap.add_argument("summary")
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--per-group", type=int, default=5)
    ap.add_argument("--event", default="?")
    a = ap.parse_args()
    rows, samples = parse_symbols(a.symbols)
    if not rows:
        sys.exit(f"profile_report.py: no samples in '{a.symbols}' (did perf record work?)")
    print(f"== perf: {samples} samples of {a.event}; top {a.top} symbols by self time ==")
    for pct, kind, sym in rows[: a.top]:
        print(f"{pct:6.2f}%  {kind} {short(sym)}")

    groups = {}
    for pct, kind, sym in rows:
        groups.setdefault(group_of(kind, sym), []).append((pct, kind, sym))
    print("\n== self time by stage (symbol -> stage by where its code lives; see perf/tools/profile_report.py) ==")
    covers = {name: cov for name, cov, _ in STAGES}
    for name, items in sorted(groups.items(), key=lambda kv: -sum(p for p, _, _ in kv[1])):
        total = sum(p for p, _, _ in items)
        print(f"{total:6.2f}%  {name}  [{covers.get(name, '-')}]")
        for pct, kind, sym in items[: a.per_group]:
            print(f"          {pct:6.2f}%  {short(sym, 90)}" + ("" if "idmp:" in kind else f"  ({kind.split()[-1].rstrip(':')})"))

    with open(a.summary, encoding="utf-8") as f:
        s = json.load(f)
    key = "stages_ms_median" if "stages_ms_median" in s else "stage_ms_mean"
    st = s.get(key, {})
    print(f"\n== UpdateStats per stage ({key}, ms per frame over {s.get('frames')} frames) ==")
    print("  ".join(f"{k}={st[k]:.2f}" for k in STAGE_KEYS if k in st))
    print(f"update_ms_median={s.get('update_ms_median', 0):.2f}  load_ms_mean={s.get('load_ms_mean', 0):.2f}  "
          f"train_points={s.get('train_points')}  threads={s.get('threads')}")


if __name__ == "__main__":
    main()
