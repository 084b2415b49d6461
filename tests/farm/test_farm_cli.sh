#!/bin/bash
# pbls farm without a cluster: --dry-run scripts, plan, status, and bad
# input (no sbatch on the PATH, frames outside the sequence, an output
# folder that cannot be made or written, a scene with an error, sbatch
# refusing the second job): a clear error, a non-zero exit, nothing
# written and nothing submitted. A fake sbatch (a script on the PATH that
# logs its arguments) stands in for Slurm. Also pbls render --from-caches
# with a missing or foreign point cache.
#   test_farm_cli.sh PBLS SOURCE_DIR
set -u
pbls="$1"
src="$2"
tmp="$(mktemp -d /tmp/pbls-farm-cli-test.XXXXXX)"
trap 'rc=$?; [ "$rc" = 0 ] && rm -rf "$tmp" || echo "kept $tmp"; exit $rc' EXIT
fail() { echo "FAIL: $*"; exit 1; }
scene="$src/scenes/csg_sequence.json"

# expect_error WHAT MESSAGE-PART COMMAND...: exit 1, MESSAGE-PART on stderr.
expect_error() {
  local what="$1" part="$2"
  shift 2
  "$@" >"$tmp/out.txt" 2>"$tmp/err.txt"
  local rc=$?
  [ "$rc" = 1 ] || { cat "$tmp/err.txt"; fail "$what: exit $rc, expected 1"; }
  grep -qF -- "$part" "$tmp/err.txt" || { cat "$tmp/err.txt"; fail "$what: the error does not say '$part'"; }
  echo "ok: $what -> $(head -c 200 "$tmp/err.txt")"
}

# A fake Slurm: sbatch logs its arguments and prints a job id (or fails
# when $tmp/sbatch.fail-at names its call number); scancel logs.
mkdir -p "$tmp/bin"
cat >"$tmp/bin/sbatch" <<FAKE
#!/bin/sh
n=\$(( \$(cat "$tmp/sbatch.count" 2>/dev/null || echo 0) + 1 ))
echo \$n >"$tmp/sbatch.count"
[ "\$n" = "\$(cat "$tmp/sbatch.fail-at" 2>/dev/null)" ] && { echo "sbatch: error: refused" >&2; exit 1; }
echo "sbatch \$*" >>"$tmp/sbatch.log"
echo \$(( 100 + n ))
FAKE
cat >"$tmp/bin/scancel" <<FAKE
#!/bin/sh
echo "scancel \$*" >>"$tmp/sbatch.log"
FAKE
chmod +x "$tmp/bin/sbatch" "$tmp/bin/scancel"
submitted() { [ -s "$tmp/sbatch.log" ]; }

# --- bad input: nothing written, nothing submitted
expect_error "no sbatch on the PATH" "sbatch is not on the PATH" \
  /usr/bin/env PATH=/nonexistent "$pbls" farm submit "$scene" --out "$tmp/o1"
[ ! -e "$tmp/o1" ] || fail "no sbatch: $tmp/o1 was created"
expect_error "frames outside the sequence" "outside the sequence: it has 32 frames" \
  /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$scene" --out "$tmp/o2" --frames 30-40
[ ! -e "$tmp/o2" ] && ! submitted || fail "bad frames: something was written or submitted"
touch "$tmp/a-file"
expect_error "an output folder that cannot be made" "cannot create the output folder $tmp/a-file/out" \
  /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$scene" --out "$tmp/a-file/out"
! submitted || fail "unmakeable folder: submitted"
if [ "$(id -u)" != 0 ]; then
  mkdir "$tmp/ro" && chmod 0555 "$tmp/ro"
  expect_error "an unwritable output folder" "is not writable" \
    /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$scene" --out "$tmp/ro"
  [ -z "$(ls -A "$tmp/ro")" ] && ! submitted || fail "unwritable folder: written or submitted"
else
  echo "(root writes everywhere: the unwritable-folder case is the unmakeable one above)"
fi
bad="$src/tests/render/bad_scenes/sequence_unknown_operation.json"
expect_error "a scene with an error" "sequence_unknown_operation.json" \
  /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$bad" --out "$tmp/o3"
[ ! -e "$tmp/o3" ] && ! submitted || fail "bad scene: something was written or submitted"
expect_error "a still" "has no 'sequence' key" \
  /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$src/scenes/default.json" --out "$tmp/o4"
[ ! -e "$tmp/o4" ] && ! submitted || fail "still: something was written or submitted"
expect_error "plan with frames outside the sequence" "outside the sequence" \
  "$pbls" farm plan "$scene" --out "$tmp/o5" --frames 40
[ ! -e "$tmp/o5" ] || fail "plan: $tmp/o5 was created"
expect_error "status of a folder that is no farm" "farm.json does not exist" "$pbls" farm status "$tmp"
# sbatch refusing the render array: the simulation job is cancelled.
echo 2 >"$tmp/sbatch.fail-at"
expect_error "sbatch refusing the render array" "the simulation job 101 was cancelled" \
  /usr/bin/env PATH="$tmp/bin:$PATH" "$pbls" farm submit "$scene" --out "$tmp/o6"
grep -q "^scancel 101$" "$tmp/sbatch.log" || fail "the simulation job was not cancelled"
[ -z "$(ls -A "$tmp/o6/.pbls-farm/slurm")" ] && [ ! -e "$tmp/o6/.pbls-farm/farm.json" ] ||
  fail "scripts or farm.json left by a failed submission"
rm -f "$tmp/sbatch.log" "$tmp/sbatch.count" "$tmp/sbatch.fail-at"

# --- a submission through the fake sbatch
PATH="$tmp/bin:$PATH" "$pbls" farm submit "$scene" --out "$tmp/f" --frames 2-9 --tasks 3 --cpus-per-task 2 \
  --partition short --time 1:00:00 --sbatch-arg=--exclusive --sbatch-arg --qos=low --spp 2 >"$tmp/out.txt" ||
  fail "submit through the fake sbatch"
cat "$tmp/out.txt"
grep -q "^sbatch --parsable $tmp/f/.pbls-farm/slurm/simulate.sh$" "$tmp/sbatch.log" || fail "simulation not submitted first"
grep -q "^sbatch --parsable --dependency=afterok:101 $tmp/f/.pbls-farm/slurm/render.sh$" "$tmp/sbatch.log" ||
  { cat "$tmp/sbatch.log"; fail "render array not submitted after the simulation"; }
r="$tmp/f/.pbls-farm/slurm/render.sh"
for line in "#SBATCH --array=0-2" "#SBATCH --requeue" "#SBATCH --partition=short" "#SBATCH --time=1:00:00" \
            "#SBATCH --cpus-per-task=2" "#SBATCH --exclusive" "#SBATCH --qos=low"; do
  grep -qxF -- "$line" "$r" || fail "render.sh lacks '$line'"
done
grep -q -- '--frames 2-9 --from-caches .*--worker "$SLURM_ARRAY_TASK_ID/3" --spp 2 --threads 2$' "$r" || { cat "$r"; fail "render.sh's command"; }
grep -q -- "--frames 2-9 --simulate-only --spp 2 --threads 2$" "$tmp/f/.pbls-farm/slurm/simulate.sh" || fail "simulate.sh's command"
grep -q '"render": "102"' "$tmp/f/.pbls-farm/farm.json" || fail "farm.json lacks the job ids"

# --- dry run: the scripts, nothing submitted (no sbatch needed)
rm -f "$tmp/sbatch.log"
PATH="/nonexistent" "$pbls" farm submit "$scene" --out "$tmp/d" --frames 0-5 --chunk 4 --dry-run >"$tmp/dry.txt" ||
  fail "--dry-run"
grep -qxF "#SBATCH --array=0-1" "$tmp/dry.txt" || fail "--dry-run: 6 frames in chunks of 4 are not 2 tasks"
grep -qF "would run: sbatch --parsable $tmp/d/.pbls-farm/slurm/simulate.sh" "$tmp/dry.txt" || fail "--dry-run: commands"
[ -x "$tmp/d/.pbls-farm/slurm/render.sh" ] && [ -x "$tmp/d/.pbls-farm/slurm/simulate.sh" ] || fail "--dry-run: scripts"
! submitted || fail "--dry-run submitted"

# --- plan: the simulation, then one command per chunk; running them works
"$pbls" farm plan "$scene" --out "$tmp/p" --frames 0-4 --tasks 2 --spp 1 --resolution 24x18 >"$tmp/plan.txt" || fail "plan"
cat "$tmp/plan.txt"
[ "$(wc -l <"$tmp/plan.txt")" = 3 ] || fail "plan: expected 3 lines"
head -n 1 "$tmp/plan.txt" | grep -q -- "--frames 0-4 --simulate-only" || fail "plan: the simulation first"
sed -n 2p "$tmp/plan.txt" | grep -q -- "--frames 0-1 --from-caches" || fail "plan: first chunk"
sed -n 3p "$tmp/plan.txt" | grep -q -- "--frames 2-4 --from-caches" || fail "plan: second chunk"
"$pbls" farm status "$tmp/p" --json >"$tmp/s0.json" || fail "status before"
grep -q '"missing": \[\s*0,\s*1,\s*2,\s*3,\s*4\s*\]' <(tr -d '\n' <"$tmp/s0.json") || { cat "$tmp/s0.json"; fail "status: all missing"; }
# The simulation, then the first chunk only.
sh -c "$(sed -n 1p "$tmp/plan.txt") --quiet" && sh -c "$(sed -n 2p "$tmp/plan.txt") --quiet" || fail "running the plan"
"$pbls" farm status "$tmp/p" --json >"$tmp/s1.json" || fail "status after"
flat=$(tr -d ' \n' <"$tmp/s1.json")
case "$flat" in *'"done":[0,1]'*'"missing":[2,3,4]'*'"point_caches":5'*) ;; *) cat "$tmp/s1.json"; fail "status after the first chunk";; esac
"$pbls" farm status "$tmp/p" >"$tmp/s1.txt" || fail "status text"
grep -q "done        2  0-1" "$tmp/s1.txt" && grep -q "time per frame" "$tmp/s1.txt" || { cat "$tmp/s1.txt"; fail "status text"; }
# A claim held by another host shows as claimed, with who.
mkdir -p "$tmp/p/.pbls-farm/claims/csg_sequence.0003"
printf 'host render-07\npid 4242\nstart %s\njob 77_3\n' "$(date +%s)" >"$tmp/p/.pbls-farm/claims/csg_sequence.0003/0"
"$pbls" farm status "$tmp/p" >"$tmp/s2.txt" || fail "status with a claim"
grep -q "frame 3 by render-07:4242 (job 77_3)" "$tmp/s2.txt" || { cat "$tmp/s2.txt"; fail "status: the claim"; }

# --- render --from-caches: a missing cache, a cache of another simulation
mkdir -p "$tmp/c"
expect_error "--from-caches without caches" "frame 0: no point cache $tmp/c/csg_sequence.0000.ply" \
  "$pbls" render "$scene" --out "$tmp/c" --frames 0-1 --from-caches --spp 1 --resolution 24x18
[ -z "$(ls -A "$tmp/c")" ] || fail "--from-caches without caches wrote something"
sed 's/"at": 0.5,/"at": 0.6,/' "$scene" >"$tmp/c/other.json"
"$pbls" render "$tmp/c/other.json" --out "$tmp/c" --frames 0-1 --simulate-only --quiet || fail "other simulation"
cp "$tmp/c/other.0001.ply" "$tmp/p/csg_sequence.0003.ply"
rm -rf "$tmp/p/.pbls-farm/claims/csg_sequence.0003"
expect_error "--from-caches with another simulation's cache" "frame 3: the point cache $tmp/p/csg_sequence.0003.ply was made by another version" \
  "$pbls" render "$scene" --out "$tmp/p" --frames 3 --from-caches --spp 1 --resolution 24x18
[ ! -e "$tmp/p/csg_sequence.0003.png" ] || fail "a frame was rendered from a foreign cache"
grep -q "was made by another version" "$tmp/p/.pbls-farm/claims/csg_sequence.0003.failed" || fail "no .failed marker"
"$pbls" farm status "$tmp/p" >"$tmp/s3.txt"
grep -q "failed      1  3" "$tmp/s3.txt" || { cat "$tmp/s3.txt"; fail "status: the failed frame"; }
echo "all farm CLI checks passed"
exit 0
