#!/usr/bin/env bash
# docs/config-reference.md against `pretouch plugins --markdown`. WITHOUT names plugins this
# build does not have (the pr2 plugin needs ROS 1): their sections are left out of the reference.
set -u
ref=$(cat "$REF")
for name in ${WITHOUT:-}; do
  ref=$(awk -v head="### \`$name\` " 'index($0, head) == 1 { skip = 1; next } skip && /^##/ { skip = 0 } !skip' <<<"$ref")
done
"$PRETOUCH" plugins --markdown 2>/dev/null | diff -u <(printf '%s\n' "$ref") - && echo 'config reference is current'
