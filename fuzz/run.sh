#!/usr/bin/env bash
# Fuzzes every reader of sttrack (cargo-fuzz / libFuzzer) with a budget, seeded with the real
# fixtures of the repository, and prints per target: executions, seconds, exec/s, crashes.
#
# Needs the nightly toolchain and cargo-fuzz:
#   rustup toolchain install nightly && cargo install cargo-fuzz
#
# Usage: fuzz/run.sh [--runs N | --seconds S] [targets...]
#   --runs N       executions per target (libFuzzer -runs=N)
#   --seconds S    seconds per target (libFuzzer -max_total_time=S); the default is 30 s
#   both given, a target stops at whichever budget it reaches first
#   targets        default: every target listed below
# Environment: FUZZ_SANITIZER (default `none`: no sanitizer, release build with debug
#   assertions, several times faster than `address` for these safe-Rust readers; set
#   FUZZ_SANITIZER=address for ASan); FUZZ_PREBUILT=1 runs the binaries already built under
#   fuzz/target (`cargo +nightly fuzz build -s none -a`) without letting cargo rebuild them;
#   FUZZ_FORK=N runs libFuzzer's fork mode with N worker processes (one target on N cores;
#   --runs then counts the executions of all workers together); FUZZ_MALLOC_LIMIT_MB (default
#   2048): the largest single allocation and the RSS allowed (libFuzzer -malloc_limit_mb and
#   -rss_limit_mb). libFuzzer can only see single allocations under a sanitizer (its malloc
#   hooks come with the sanitizer runtime), so without one the target also runs under
#   `ulimit -v` of that limit plus 1024 MiB: a larger allocation then fails and aborts the
#   target (reported as a crash) instead of passing unseen because it never touches its pages.
#   ASan reserves terabytes of shadow address space, so it runs without `ulimit -v`.
# A crash stops that target (libFuzzer writes fuzz/artifacts/<target>/crash-*), the other targets
# still run, and the script exits 1. Minimise a crasher with
#   cargo +nightly fuzz tmin -s none -a <target> fuzz/artifacts/<target>/crash-...
# and keep it in crates/sttrack_io/tests/fuzz_regressions/<target>/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/.."
fix="$root/crates/sttrack_io/tests/fixtures"
cd "$here"

all=(jd icd xodr landxml csv_path trajectory_csv mcap_log scenario merge_scenario merge_envelopes
    merge_track_csv sweep_grid commonroad sumo_fcd replan_schedule sqx)
budget=()
budget_text=""
targets=()
while [ $# -gt 0 ]; do
    case "$1" in
    --runs) budget+=(-runs="$2"); budget_text="$budget_text $2 runs"; shift 2 ;;
    --seconds) budget+=(-max_total_time="$2"); budget_text="$budget_text $2 s"; shift 2 ;;
    -h | --help) sed -n '2,28p' "$0"; exit 0 ;;
    -*) echo "unknown option $1 (see fuzz/run.sh --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
    esac
done
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
if [ ${#budget[@]} -eq 0 ]; then budget=(-max_total_time=30); budget_text="30 s"; fi
san="${FUZZ_SANITIZER:-none}"
mem="${FUZZ_MALLOC_LIMIT_MB:-2048}"

seed() { # target, files...
    local t="$1"; shift
    mkdir -p "corpus/$t"
    for f in "$@"; do
        if [ -f "$f" ] && ! [ -e "corpus/$t/$(basename "$f")" ]; then cp "$f" "corpus/$t/"; fi
    done
}
seed_text() { # target, name, text
    mkdir -p "corpus/$1"
    printf '%s' "$3" >"corpus/$1/$2"
}
regressions() { # target: keep the minimised crashers in the corpus too
    local d="$root/crates/sttrack_io/tests/fuzz_regressions/$1"
    if [ -d "$d" ]; then seed "$1" "$d"/*; fi
}
seed jd "$fix"/cn_alignment_srbpy/*.JD
seed icd "$fix"/cn_alignment_srbpy/*.ICD
seed sqx "$fix"/cn_alignment_srbpy/*.SQX
seed xodr "$fix"/esmini/*.xodr "$fix"/asam_qc_opendrive/*.xodr
seed csv_path "$fix"/autoware_mini_tartu/*.csv
for f in "$fix"/autoware_mini_tartu/*.csv; do # a short piece of each, within max_len
    seed_text csv_path "head-$(basename "$f")" "$(head -n 80 "$f")"
done
seed trajectory_csv "$fix"/autoware_mini_tartu/*.csv "$fix"/comma2k19/*.csv
seed mcap_log "$fix"/comma2k19/*.mcap
seed commonroad "$fix"/commonroad/*.xml
seed_text sumo_fcd fcd.xml '<fcd-export>
<timestep time="0.00"><vehicle id="v" x="10.00" y="5.00" angle="90.00" type="car" speed="10.00" pos="1.00" lane="e_0" slope="0.00"/></timestep>
<timestep time="0.05"><vehicle id="v" x="10.50" y="5.00" angle="90.00" type="car" speed="10.00" pos="1.50" lane="e_0" slope="0.00"/><vehicle id="w" x="1" y="1" angle="0" speed="0"/></timestep>
<timestep time="0.10"><vehicle id="v" x="11.00" y="5.01" angle="89.00" type="car" speed="10.10" pos="2.00" lane="e_0" slope="0.00"/></timestep>
</fcd-export>'
seed_text landxml small.xml '<LandXML><Alignments><Alignment name="A" staStart="100"><CoordGeom>
<Line><Start>0 0</Start><End>100 0</End></Line>
<Spiral rot="ccw" spiType="clothoid" length="50" radiusStart="INF" radiusEnd="200"><Start>100 0</Start><PI>125 0</PI><End>149.9 2.08</End></Spiral>
<Curve rot="ccw" radius="200" length="60"><Start>149.9 2.08</Start><Center>140 200</Center><End>200 20</End></Curve>
</CoordGeom></Alignment></Alignments></LandXML>'
seed scenario "$root"/scenarios/paper/*.toml
for f in "$root"/scenarios/paper/curve_10.toml "$root"/scenarios/paper/highway100.toml; do
    seed_text scenario "set-$(basename "$f")" "$(cat "$f")
%%
profile.desired_speed=20km/h
vehicle.preset=sedan
controller.name=paper
simulation.dt=0.02s
sampling.spacing=2m"
done
seed merge_scenario "$root"/scenarios/merge/highway_merge_100/merge.toml
seed_text merge_envelopes env.toml '[default]
max_lead_m = 0.5
max_lag_m = 1.0
max_lateral_m = 0.1
[vehicles.r1]
max_lead_m = 3.0
max_lag_m = 3.0
max_lateral_m = 0.3
[vehicles.m2]
summary = "m2/summary.json"
[vehicles.m3]
sweep = "sweep"
quantile = 0.99
filter = { speed_mps = 20 }
'
seed_text merge_track_csv r1.track.csv 't,s,n,v
0,100,-3.5,13.888
0.05,100.69,-3.5,13.9
0.1,101.39,-3.49,13.95
0.15,102.09,-3.4,14
'
mkdir -p corpus/replan_schedule # the seed holds a NUL byte, which $(...) would drop
printf 'arrives_s,epoch_s,target\n1.1,1.0,p1.csv\n2.1,2.0,p2.csv\n\0t,x,y\n0,10,0\n1,30,0\n2,50,0\n' \
    >corpus/replan_schedule/replan.txt
seed_text sweep_grid grid.txt 'noise_m=0,0.1; delay_s=0:0.05:0.1; speed_mps=5,20; seed=1..3; duration_s=2'
seed_text sweep_grid grid2.txt 'controller="paper","speed-pid"; comp.enabled=true,false; speed=10km/h,1e1; x=-1_000..1_000'
for t in "${targets[@]}"; do regressions "$t"; done

# Largest input per target, bytes. csv_path fits a spline through every point and projects each
# point back onto it (about 8 µs a point): 8 KB (about 200 points) keeps it near 1000 exec/s
# where the 66 KB Tartu file alone runs at 80.
max_len() {
    case "$1" in
    csv_path) echo 8192 ;;
    *) echo 65536 ;;
    esac
}
summary=()
failed=0
for t in "${targets[@]}"; do
    echo "== fuzzing $t ($budget_text, sanitizer $san)"
    mkdir -p "artifacts/$t"
    before=$(find "artifacts/$t" -type f \( -name "crash-*" -o -name "timeout-*" -o -name "oom-*" -o -name "leak-*" \) | wc -l)
    log="$(mktemp)"
    set +e
    flags=("${budget[@]}" -max_len="$(max_len "$t")" -timeout=30 -rss_limit_mb="$mem"
        -malloc_limit_mb="$mem" -print_final_stats=1)
    if [ -n "${FUZZ_FORK:-}" ]; then flags+=(-fork="$FUZZ_FORK"); fi
    if [ "${FUZZ_PREBUILT:-0}" = 1 ]; then
        run=("target/x86_64-unknown-linux-gnu/release/$t" -artifact_prefix="artifacts/$t/"
            "${flags[@]}" "corpus/$t")
    else
        run=(cargo +nightly fuzz run -s "$san" -a "$t" "corpus/$t" -- "${flags[@]}")
    fi
    if [ "${FUZZ_PREBUILT:-0}" != 1 ]; then # build outside the address-space limit
        nice -n 19 cargo +nightly fuzz build -s "$san" -a "$t" 2>&1 | grep -E '^(error|warning: unused)' || true
    fi
    (if [ "$san" = none ]; then ulimit -v $(((mem + 1024) * 1024)); fi && nice -n 19 "${run[@]}") \
        2>&1 | tee "$log" | grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE)|Done [0-9]+ runs|==[0-9]+== ERROR|SUMMARY|stat::|artifact_prefix|Test unit written|INFO: fuzzed for)' || true
    set -e
    after=$(find "artifacts/$t" -type f \( -name "crash-*" -o -name "timeout-*" -o -name "oom-*" -o -name "leak-*" \) | wc -l)
    crashes=$((after - before))
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    # fork mode prints no final stats: its last status line `#N: cov: ... time: Ss` has the total
    if [ -z "$execs" ]; then execs=$(sed -n 's/^#\([0-9]*\): cov:.*/\1/p' "$log" | tail -1); fi
    execs="${execs:-0}"
    # seconds of fuzzing as libFuzzer counts them (not the build); after a crash, from its rate
    secs=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
    if [ -z "$secs" ]; then secs=$(sed -n 's/^#[0-9]*: cov:.* time: \([0-9]*\)s.*/\1/p' "$log" | tail -1); fi
    avg=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    if [ -z "$secs" ]; then secs=$(echo "if (${avg:-0} > 0) $execs / ${avg:-0} else 0" | bc -l); fi
    rate=$(echo "if ($secs > 0) $execs / $secs else ${avg:-0}" | bc -l)
    summary+=("$(printf '%-16s %12s %9.0f %9.0f %8s' "$t" "$execs" "$secs" "$rate" "$crashes")")
    [ "$crashes" = 0 ] || failed=1
    rm -f "$log"
done
echo
printf '%-16s %12s %9s %9s %8s\n' target executions seconds "exec/s" crashes
printf '%s\n' "${summary[@]}"
exit "$failed"
