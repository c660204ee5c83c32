#!/usr/bin/env bash
# `pretouch report` as a user meets it: a small bench with recorded failures, the report, and the
# page opened in headless Chromium (the DOM as the browser parsed it and a screenshot), checked by
# check_report.py; then bad input, which must fail cleanly without writing anything.
# Needs PRETOUCH (the command) and SRC (the source tree). Exit 77 (skipped) without Chromium.
set -euo pipefail
: "${PRETOUCH:?}" "${SRC:?}"
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$CHROMIUM" ]; then
  echo "skipped: no Chromium at $CHROMIUM (Debian package chromium)"
  exit 77
fi
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d /tmp/pretouch_report_XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  exit 1
}

# Two scenes (one with the paper's row) x two variants (one that cannot probe) x two trials;
# with seeds 1 and 2 the default probes on the coffee press in the first, which the variant that
# cannot probe ends without a stable grasp, and neither variant grasps the box in the second.
cat >"$tmp/small.yaml" <<EOF
name: report_test
seed: 1
trials: 2
scenes:
  - file: $SRC/configs/scenes/coffee_press.yaml
    reference: {source: "Jiang & Smith, Table I", trials: 12, successes: 12, probes_per_grasp: 1.54}
  - $SRC/configs/scenes/box.yaml
variants:
  - name: default
    config: $SRC/configs/default.yaml
  - name: no_probes
    config: $SRC/configs/default.yaml
    set: [loop.max_probes=0]
EOF
"$PRETOUCH" bench "$tmp/small.yaml" --jobs 2 --out "$tmp/r.db" --record-failures "$tmp/failures" \
  >"$tmp/bench.log" 2>&1 || { cat "$tmp/bench.log"; fail "bench"; }

# The report in a directory of its own, the records elsewhere: the links must be relative.
"$PRETOUCH" report "$tmp/r.db" -o "$tmp/out/report" --records "$tmp/failures" | tee "$tmp/report.log"
for f in index.html summary.csv trials.csv; do
  [ -s "$tmp/out/report/$f" ] || fail "no $f"
done
if ls -a "$tmp/out/report" | grep -q partial; then fail "temporary files left behind"; fi
# The same database gives the same page (at the same depth, so with the same relative links).
"$PRETOUCH" report "$tmp/r.db" -o "$tmp/out2/report" --records "$tmp/failures" >/dev/null
cmp -s "$tmp/out/report/index.html" "$tmp/out2/report/index.html" || fail "two reports differ"

chrome=("$CHROMIUM" --headless --no-sandbox --disable-gpu --hide-scrollbars
  --force-color-profile=srgb --user-data-dir="$tmp/profile" --window-size=1200,3000)
url="file://$tmp/out/report/index.html"
timeout 120 "${chrome[@]}" --dump-dom "$url" >"$tmp/dom.html" 2>"$tmp/chromium.log" ||
  { cat "$tmp/chromium.log"; fail "chromium --dump-dom"; }
timeout 120 "${chrome[@]}" --screenshot="$tmp/shot.png" "$url" >>"$tmp/chromium.log" 2>&1 ||
  { cat "$tmp/chromium.log"; fail "chromium --screenshot"; }
[ -s "$tmp/shot.png" ] || { cat "$tmp/chromium.log"; fail "no screenshot"; }
if [ -n "${REPORT_SCREENSHOT:-}" ]; then cp "$tmp/shot.png" "$REPORT_SCREENSHOT"; fi
python3 "$here/check_report.py" "$tmp/out/report" "$tmp/dom.html" "$tmp/shot.png"

# Bad input: exit 2 for a file that is not ours, 1 for an output that cannot be written; never a
# file written, never the input changed.
expect() {  # expect CODE MESSAGE ARGS...
  local code=$1 msg=$2 rc=0
  shift 2
  "$PRETOUCH" report "$@" >"$tmp/bad.log" 2>&1 || rc=$?
  [ "$rc" = "$code" ] || { cat "$tmp/bad.log"; fail "report $*: exit $rc, expected $code"; }
  grep -qF -- "$msg" "$tmp/bad.log" || { cat "$tmp/bad.log"; fail "report $*: no '$msg'"; }
}
expect 2 "no such results file" "$tmp/missing.db" -o "$tmp/bad1"
printf 'not a database\n' >"$tmp/junk.db"
expect 2 "not a pretouch results file" "$tmp/junk.db" -o "$tmp/bad2"
[ "$(cat "$tmp/junk.db")" = "not a database" ] || fail "junk.db was changed"
python3 -c "import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('CREATE TABLE t(x)');
c.commit()" "$tmp/other.db"
sum_before=$(cksum <"$tmp/other.db")
expect 2 "an SQLite database, but not a pretouch results file" "$tmp/other.db" -o "$tmp/bad3"
[ "$(cksum <"$tmp/other.db")" = "$sum_before" ] || fail "other.db was changed"
expect 2 "--records $tmp/nowhere: no such directory" "$tmp/r.db" -o "$tmp/bad4" --records "$tmp/nowhere"
for d in bad1 bad2 bad3 bad4; do [ ! -e "$tmp/$d" ] || fail "$d was created"; done
expect 1 "cannot create the report's directory" "$tmp/r.db" -o /dev/null/report
touch "$tmp/a_file"
expect 1 "exists and is not a directory" "$tmp/r.db" -o "$tmp/a_file"
[ ! -s "$tmp/a_file" ] || fail "a_file was written"
# An index.html that cannot be replaced stops the report before any file of it is written.
mkdir -p "$tmp/blocked/index.html"
expect 1 "is a directory" "$tmp/r.db" -o "$tmp/blocked"
[ -z "$(ls -A "$tmp/blocked" | grep -v '^index.html$')" ] || fail "files written beside the block"
echo "report test passed"
