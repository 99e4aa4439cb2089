#!/bin/bash
# bad_inputs.sh IDMP WORK: bad input end to end. Builds variants of a tiny valid sequence (3 frames, 64x48, a wall at
# 1.5 m) and runs `idmp run/query/plan/simulate` on each; prints rc, the stderr line count and the last stderr line.
# Wanted: rc 2 with one line naming the culprit, or rc 0 where the input is legal (an empty frame keeps the map).
I=$1; W=$2; G=$W/good; P=/usr/bin/python3
mk() { rm -rf "$W/$1"; cp -r "$G" "$W/$1"; }
poses() { mk "$1"; printf '%s\n' "0 0 0 0 0 0 0 1" "$2" "0.2 0 0 0 0 0 0 1" > "$W/$1/poses.txt"; }
png() { mk "$1"; $P -c "import numpy as np;from PIL import Image;Image.fromarray(np.full((48,64),$2,np.uint16)).save('$W/$1/depth/000001.png')"; }
poses nan_pose "0.1 nan 0 0 0 0 0 1"; poses inf_pose "0.1 0 inf 0 0 0 0 1"; poses zero_quat "0.1 0 0 0 0 0 0 0"
poses big_quat "0.1 0 0 0 0 0 0 2"; poses short_pose "0.1 0 0 0 0 0 1"; poses huge_t "0.1 1e300 0 0 0 0 0 1"
poses nan_ts "nan 0 0 0 0 0 0 1"; poses back_ts "-5 0 0 0 0 0 0 1"
png empty_frame 0; png all_sat 65535
mk missing_png; rm "$W/missing_png/depth/000001.png"
mk trunc_png; head -c 60 "$G/depth/000001.png" > "$W/trunc_png/depth/000001.png"
mk text_png; echo hello > "$W/text_png/depth/000001.png"
mk unread_png; chmod 000 "$W/unread_png/depth/000001.png"
mk size_png; $P -c "import numpy as np;from PIL import Image;Image.fromarray(np.full((40,64),1500,np.uint16)).save('$W/size_png/depth/000001.png')"
mk rgb_png; $P -c "import numpy as np;from PIL import Image;Image.fromarray(np.full((48,64,3),100,np.uint8)).save('$W/rgb_png/depth/000001.png')"
mk extra_pose; echo "0.3 0 0 0 0 0 0 1" >> "$W/extra_pose/poses.txt"
mk few_poses; sed -i '$d' "$W/few_poses/poses.txt"
for k in fx:0 fx:-50 fx:nan width:0 width:100000 depth_scale:0 depth_scale:-1 depth_max_m:-1 depth_max_m:0; do
  n=intr_${k%%:*}_${k##*:}; mk "$n"
  $P -c "import json;f='$W/$n/intrinsics.json';K=json.load(open(f));k,v='${k%%:*}','${k##*:}';v=float(v)
if k=='fx': K['intrinsic_matrix'][0]=v
else: K[k]=int(v) if k=='width' else v
open(f,'w').write(json.dumps(K).replace('NaN','nan'))"
done
mk intr_garbage; echo "{" > "$W/intr_garbage/intrinsics.json"
mk no_intr; rm "$W/no_intr/intrinsics.json"
run() { local n=$1; shift; "$@" > "$W/$n.out" 2> "$W/$n.err"; echo "$n rc=$? lines=$(wc -l < "$W/$n.err") | $(tail -1 "$W/$n.err" | cut -c1-200)"; }
for d in nan_pose inf_pose zero_quat big_quat short_pose huge_t nan_ts back_ts empty_frame all_sat missing_png trunc_png text_png unread_png \
         size_png rgb_png extra_pose few_poses intr_fx_0 intr_fx_-50 intr_fx_nan intr_width_0 intr_width_100000 intr_depth_scale_0 \
         intr_depth_scale_-1 intr_depth_max_m_-1 intr_depth_max_m_0 intr_garbage no_intr; do
  run "$d" "$I" run "$W/$d" --out "$W/o_$d" --threads 1 --quiet --queries "$W/q.csv"
done
echo '{"resolutoin": 0.02}' > "$W/c_typo.json"; echo '{"resolution": -0.02}' > "$W/c_neg.json"; echo '{"resolution": 0}' > "$W/c_zero.json"
echo '{"resolution": "0.02"}' > "$W/c_str.json"; echo '{"resolution": 1e9}' > "$W/c_huge.json"; echo '[1]' > "$W/c_arr.json"
for c in c_typo c_arr; do run "$c" "$I" run "$G" --out "$W/o_$c" --config "$W/$c.json" --threads 1 --quiet; done
run missing_cfg "$I" run "$G" --out "$W/o_x" --config "$W/nope.json" --quiet
for a in "--resolution -1" "--resolution nan" "--resolution 0" "--threads 0" "--threads -3" "--frames 2:1" "--frames 5:9" "--frames a:b" \
         "--format weird" "--robot ur7" "--threads 100000"; do
  run "arg_${a// /_}" "$I" run "$G" --out "$W/o_arg" $a --quiet
done
run out_is_file "$I" run "$G" --out "$G/poses.txt" --quiet
run no_seq "$I" run "$W/nowhere" --out "$W/o_n" --quiet
"$I" run "$G" --out "$W/o_good" --save-map "$W/good.map" --quiet --threads 1 >/dev/null 2>&1
printf 'x,y,z\n0,nan,1\n' > "$W/q_nan.csv"; printf 'x,y,z\n0,0\n' > "$W/q_short.csv"; printf 'a,b,c\n0,0,1\n' > "$W/q_hdr.csv"
printf 'x,y,z\n' > "$W/q_empty.csv"; printf 'x,y,z\n0,0,1e400\n' > "$W/q_ovf.csv"; printf 'x,y,z\n0,0,1,5\n' > "$W/q_extra.csv"
for q in q_nan q_short q_hdr q_empty q_ovf q_extra; do run "$q" "$I" query "$W/good.map" --queries "$W/$q.csv" --out "$W/a_$q.csv"; done
head -c 100 "$W/good.map" > "$W/trunc.map"; run trunc_map "$I" query "$W/trunc.map" --queries "$W/q.csv" --out "$W/a.csv"
run query_out_dir "$I" query "$W/good.map" --queries "$W/q.csv" --out "$W"
Z=0,-1.57,1.2,-1.2,-1.57,0
for a in 7 -1 1,x; do run "qf_$a" "$I" run "$G" --out "$W/o_arg" --queries "$W/q.csv" --query-frames $a --quiet; done
for a in "--start 0,0,0" "--start 0,nan,0,0,0,0" "--start 0,0,0,0,0,99" "--start 0,0,0,0,0,1e308"; do
  run "plan_${a// /_}" "$I" plan --map "$W/good.map" --robot ur5 --planner chomp --goal $Z --out "$W/o_plan" $a
done
for a in "--base 0,0,nan" "--base 1,2"; do run "plan_${a// /_}" "$I" plan --map "$W/good.map" --robot ur5 --planner chomp --start $Z --goal $Z --out "$W/o_plan" $a; done
run plan_planner_foo "$I" plan --map "$W/good.map" --robot ur5 --planner foo --start $Z --goal $Z --out "$W/o_plan"
run plan_robot_abc "$I" plan --map "$W/good.map" --robot abc --planner chomp --start $Z --goal $Z --out "$W/o_plan"
for p in chomp reactive rrtconnect; do run "plan_seq_start_is_goal_$p" "$I" plan --seq "$G" --robot ur5 --planner $p --start $Z --goal $Z --out "$W/o_pg_$p"; done
for c in '{"field": {"resolution_m": -0.02}}' '{"field": {"resolution_m": 1e9}}' '{"field": {"resolution_m": "0.02"}}' '{"eta_fuse_m": -1}' \
         '{"pixel_stride": 2.5}' '{"field": {"kernel": "foo"}}' '{"no_return_clear_frames": -2}'; do
  echo "$c" > "$W/c.json"; run "cfg_${c//[^a-z0-9_.-]/}" "$I" run "$G" --out "$W/o_c" --config "$W/c.json" --threads 1 --quiet
done
echo '{"chomp": {"iteratons": 3}}' > "$W/p_typo.json"; echo '{"ompl": {"solve_time_s": -1}}' > "$W/p_neg.json"
echo '{"interactive": {"update_period_s": 0}}' > "$W/p_zero.json"; echo '{"chomp": {"iterations": 1.5}}' > "$W/p_frac.json"
for c in p_typo p_neg p_zero p_frac; do run "$c" "$I" plan --map "$W/good.map" --robot ur5 --planner chomp --start $Z --goal $Z --out "$W/o_plan" --config "$W/$c.json"; done
run plan_seq_nanpose "$I" plan --seq "$W/nan_pose" --robot ur5 --planner chomp --start $Z --goal $Z --out "$W/o_plan2"
run plan_seq_empty "$I" plan --seq "$W/empty_frame" --robot ur5 --planner chomp --start $Z --goal $Z --out "$W/o_plan3"
echo '{"cameras": [{"pose": {"position": [0, 0, "x"]}}]}' > "$W/s_bad.json"; echo '{"cameras": [{"pose": {"position": [0,0,0], "quaternion_xyzw": [0,0,0,0]}}]}' > "$W/s_q0.json"
echo '{"cameras": [{"pose": {}, "fx": -1}]}' > "$W/s_fx.json"; echo '{"frames": -3, "cameras": [{"pose": {}}]}' > "$W/s_fr.json"
echo '{"cameras": [{"pose": {"position": [0,0,1e300]}}]}' > "$W/s_big.json"; echo '{"cameras": [{"pose": {}}], "objects": [{"type": "sphere", "radius_m": -1}]}' > "$W/s_rneg.json"
for s in s_bad s_q0 s_fx s_fr s_big s_rneg; do run "$s" "$I" simulate "$W/$s.json" --out "$W/o_$s"; done
