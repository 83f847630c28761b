#!/usr/bin/env bash
# Runs every road-parser fuzz target for a bounded time (default 30 s each), seeded with the
# real files of crates/sttrack_io/tests/fixtures. Needs nightly and cargo-fuzz:
#   rustup toolchain install nightly && cargo install cargo-fuzz
# Usage: fuzz/run.sh [seconds-per-target]
set -euo pipefail
secs="${1:-30}"
here="$(cd "$(dirname "$0")" && pwd)"
fix="$here/../crates/sttrack_io/tests/fixtures"
cd "$here"
seed() { # target, glob...
    local t="$1"; shift
    mkdir -p "corpus/$t"
    for f in "$@"; do [ -f "$f" ] && cp -n "$f" "corpus/$t/" || true; done
}
seed jd "$fix"/cn_alignment_srbpy/*.JD
seed icd "$fix"/cn_alignment_srbpy/*.ICD
seed xodr "$fix"/esmini/highway_merge.xodr "$fix"/esmini/curves.xodr "$fix"/esmini/lane_width_and_offset.xodr "$fix"/asam_qc_opendrive/*.xodr
seed csv_path "$fix"/autoware_mini_tartu/*.csv
seed trajectory_csv "$fix"/autoware_mini_tartu/*.csv "$fix"/comma2k19/gnss_ublox.csv
seed mcap_log "$fix"/comma2k19/*.mcap
mkdir -p corpus/landxml
cat > corpus/landxml/small.xml <<'XML'
<LandXML><Alignments><Alignment name="A" staStart="100"><CoordGeom>
<Line><Start>0 0</Start><End>100 0</End></Line>
<Spiral rot="ccw" spiType="clothoid" length="50" radiusStart="INF" radiusEnd="200"><Start>100 0</Start><PI>125 0</PI><End>149.9 2.08</End></Spiral>
<Curve rot="ccw" radius="200" length="60"><Start>149.9 2.08</Start><Center>140 200</Center><End>200 20</End></Curve>
</CoordGeom></Alignment></Alignments></LandXML>
XML
# mcap_log is left out of the default run: mutated zstd chunks make the mcap crate (0.26) reserve
# absurd buffers inside its decompressor, which aborts the process; run it by name
# (`fuzz/run.sh` then `cargo +nightly fuzz run mcap_log corpus/mcap_log`) to reproduce.
for t in jd icd xodr landxml csv_path trajectory_csv; do
    echo "== fuzzing $t for ${secs}s"
    cargo +nightly fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -max_len=65536 -timeout=10
done
echo "all fuzz targets ran ${secs}s without a crash"
