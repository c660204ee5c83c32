#!/usr/bin/env bash
# Checks `pretouch --version`, `plugins` and `validate` as a user sees them.
set -u
fail=0
check() {  # check <description> <condition...>
  local what=$1; shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fail=1; fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT

out=$("$PRETOUCH" --version); check "--version names the ABI" grep -q "plugin ABI" <<<"$out"

"$PRETOUCH" plugins >"$tmp/plugins.txt" 2>"$tmp/plugins.err"
check "plugins exits 0" test $? -eq 0
check "plugins lists knn_mean with its k parameter" grep -q "stability_metric  knn_mean" "$tmp/plugins.txt"
check "plugins shows parameter k" grep -qE -- "- k +int" "$tmp/plugins.txt"
"$PRETOUCH" plugins --kind nonsense >/dev/null 2>&1; check "unknown --kind exits 2" test $? -eq 2

"$PRETOUCH" validate "$SRC/configs/default.yaml" >"$tmp/ok.txt" 2>&1
check "default.yaml validates" test $? -eq 0

cat >"$tmp/typo.yaml" <<'YAML'
stability:
  name: knn_mean
  params:
    kk: 40
planner:
  name: nonexistent_planner
YAML
"$PRETOUCH" validate "$tmp/typo.yaml" >"$tmp/out.txt" 2>"$tmp/err.txt"
rc=$?
check "validate of a typo'd config exits 2" test $rc -eq 2
check "the typo is reported at file:line:column with a suggestion" \
  grep -qF "$tmp/typo.yaml:4:5: stability.params.kk: unknown parameter of knn_mean; did you mean 'k'?" "$tmp/err.txt"
check "an unknown plugin is reported" grep -qF "$tmp/typo.yaml:6:9: planner.name: no grasp planner 'nonexistent_planner'" "$tmp/err.txt"

"$PRETOUCH" validate "$tmp/missing.yaml" >/dev/null 2>"$tmp/err2.txt"
check "a missing file exits 2" test $? -eq 2
check "a missing file is named" grep -q "cannot read config file" "$tmp/err2.txt"

cat "$tmp/err.txt"
exit $fail
