# Sourced by the bad-input scripts. expect2 "text" ... -- args...: runs "$bin" -q args, expects exit
# code 2 and every text in its stderr; otherwise prints FAIL and sets fail=1. Needs bin, dir, fail.
expect2() {
  local wants=()
  while [ "$1" != "--" ]; do wants+=("$1"); shift; done; shift
  "$bin" -q "$@" > "$dir/out.txt" 2> "$dir/err.txt"; local rc=$?
  if [ $rc -ne 2 ]; then echo "FAIL (rc=$rc, expected 2): $*"; cat "$dir/err.txt"; fail=1; return; fi
  for w in "${wants[@]}"; do
    if ! grep -qF -- "$w" "$dir/err.txt"; then echo "FAIL (message lacks '$w'): $*"; cat "$dir/err.txt"; fail=1; fi
  done
}
