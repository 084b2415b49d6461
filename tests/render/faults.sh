#!/bin/bash
# Fault tests of the program (registered by tests/render/CMakeLists.txt),
# each a few seconds with tiny renders:
#   memory  a film, point budget, mesh conversion spacing, .vdb grid or
#           .vdb export voxel size too large for the available memory is
#           refused before anything is built, naming the key (or option)
#           and the estimated size; nothing is written;
#   disk    a write that hits the file-size limit (ulimit -f, SIGXFSZ
#           ignored, as a full disk: the write fails with EFBIG instead of
#           ENOSPC) fails with a message naming the file, leaves the earlier
#           outputs intact and no temporary behind;
#   kill    SIGKILL at random moments (TRIALS of them, seeded), mid-image
#           and mid-sequence: every file at an output's name is complete
#           (reads back), and the next run finishes the sequence, resuming,
#           and removes the temporaries the killed runs left;
#   sigint  SIGINT mid-render: exit 130, a message, no output, no temporary.
#   faults.sh PBLS SCENES_DIR WORK_DIR memory|disk|kill|sigint [TRIALS]
set -u
pbls=$1 scenes=$2 work=$3 what=$4 trials=${5:-12}
rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
# Every output at its final name is complete: EXRs and PNGs read back
# (`pbls diff` of a file with itself), point caches read (export to .vdb).
# A file is checked once per inode (an atomic replace makes a new one).
checked=" "
check_complete() {
  local f id
  for f in "$1"/*.exr "$1"/*.png "$1"/*.ply; do
    [ -e "$f" ] || continue
    id="$f:$(stat -c %i "$f")"
    case "$checked" in *" $id "*) continue ;; esac
    checked="$checked$id "
    case "$f" in
    *.ply) "$pbls" export "$f" -o "$work/check.vdb" --voxel 0.05 --quiet >/dev/null 2>&1 || fail "$f is not a complete point cache" ;;
    *) "$pbls" diff "$f" "$f" --quiet >/dev/null 2>&1 || fail "$f is not a complete image" ;;
    esac
  done
}
no_temporaries() {
  if ls -a "$1" | grep -q 'pbls-tmp'; then fail "$2: temporary files left in $1: $(ls -a "$1" | grep pbls-tmp | tr '\n' ' ')"; fi
}
expect_error() {  # expect_error LABEL FRAGMENT -- command...
  local label=$1 fragment=$2
  shift 3
  "$@" >out.txt 2>err.txt
  local rc=$?
  [ "$rc" -eq 1 ] || fail "$label: exit code $rc, expected 1"
  grep -qF -- "$fragment" err.txt || fail "$label: expected '$fragment' in: $(cat err.txt)"
  echo "$label: $(head -n 1 err.txt)"
}

case "$what" in
memory)
  PBLS_MEMORY_LIMIT=16G expect_error "film from the command line" "--resolution 65536x65536: the film needs an estimated 252 GiB" -- \
    "$pbls" render "$scenes/default.json" --resolution 65536x65536 --out "$work/out1"
  grep -q "GiB" err.txt || fail "the estimate is not in GiB: $(cat err.txt)"
  sed 's/"resolution": *\[[0-9]*, *[0-9]*\]/"resolution": [4096, 4096]/' "$scenes/default.json" >big_film.json
  PBLS_MEMORY_LIMIT=64M expect_error "film from the scene" "big_film.json:" -- \
    "$pbls" render big_film.json --out "$work/out2"
  grep -q "/film/resolution: the film of 4096x4096 pixels needs an estimated 1008 MiB" err.txt ||
    fail "the film's key and size are not named: $(cat err.txt)"
  grep -q "64 MiB available (\$PBLS_MEMORY_LIMIT)" err.txt || fail "the limit is not named: $(cat err.txt)"
  cat >budget.json <<'JSON'
{"camera": {"type": "pinhole", "eye": [0, 0, 5], "target": [0, 0, 0]},
 "materials": {"grey": {"type": "diffuse"}},
 "shapes": [{"type": "level_set", "mesh": "tet.obj", "points": 2000000000, "material": "grey"}]}
JSON
  printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' >tet.obj
  PBLS_MEMORY_LIMIT=1G expect_error "point budget" "/shapes/0/points: a point budget of 2000000000 needs an estimated 238 GiB" -- \
    "$pbls" render budget.json --out "$work/out3"
  # Grids: a mesh conversion at a spacing far too fine for its mesh (the
  # tetrahedron, area 2.37: about 2e11 points at 1e-5), from a scene and
  # from `pbls convert`; a .vdb whose grid has more active voxels than fit;
  # a .vdb export at a voxel size far too fine.
  sed 's/"points": 2000000000/"spacing": 1e-5/' budget.json >spacing.json
  PBLS_MEMORY_LIMIT=1G expect_error "mesh conversion spacing, scene" "/shapes/0/mesh: mesh conversion: a spacing of 1e-05 (about 2" -- \
    "$pbls" render spacing.json --out "$work/out4"
  grep -q "needs an estimated [0-9.]* TiB (128 bytes a point" err.txt || fail "the conversion's estimate is not given: $(cat err.txt)"
  PBLS_MEMORY_LIMIT=1G expect_error "mesh conversion spacing, pbls convert" "mesh conversion: a spacing of 1e-05" -- \
    "$pbls" convert tet.obj -o "$work/fine.ply" --spacing 1e-5
  "$pbls" convert tet.obj -o tet.ply --spacing 0.05 >/dev/null 2>&1 || fail "the tetrahedron's conversion failed"
  "$pbls" export tet.ply -o tet.vdb --voxel 0.01 --quiet >/dev/null 2>&1 || fail "the tetrahedron's export failed"
  PBLS_MEMORY_LIMIT=1G expect_error "vdb export voxel" "OpenVDB export: a voxel size of 1e-06 (" -- \
    "$pbls" export tet.ply -o "$work/fine.vdb" --voxel 1e-6 --quiet
  grep -q "needs an estimated .*(40 bytes a voxel" err.txt || fail "the export's estimate is not given: $(cat err.txt)"
  cat >vdb.json <<'JSON'
{"camera": {"type": "pinhole", "eye": [0, 0, 5], "target": [0, 0, 0]},
 "film": {"resolution": [8, 8]},
 "materials": {"grey": {"type": "diffuse"}},
 "shapes": [{"type": "level_set", "vdb": "tet.vdb", "material": "grey"}]}
JSON
  # The grid: about 1.4e5 active voxels, 20 MiB with its points; 8 MiB available.
  PBLS_MEMORY_LIMIT=8M expect_error "vdb import" "/shapes/0/vdb: " -- "$pbls" render vdb.json --out "$work/out5"
  grep -q "tet.vdb: a grid of [0-9]* active voxels needs an estimated [0-9.]* MiB" err.txt ||
    fail "the import's estimate is not given: $(cat err.txt)"
  "$pbls" render vdb.json --out "$work/out6" --quiet >/dev/null 2>&1 || fail "the .vdb scene fails without the limit"
  for d in out1 out2 out3 out4 out5 fine.ply fine.vdb; do [ -e "$work/$d" ] && fail "$d was created for a refused input"; done
  ;;
disk)
  # A good render first; then the same outputs again under a file-size
  # limit too small for the EXR.
  "$pbls" render "$scenes/default.json" --resolution 64x48 --spp 2 --quiet --out out || fail "the first render failed"
  cp out/default.exr before.exr
  cp out/default.png before.png
  (
    trap '' XFSZ
    ulimit -f 16  # blocks of 1024 bytes in bash: 16 KiB, the EXR needs about 70
    exec "$pbls" render "$scenes/default.json" --resolution 64x48 --spp 2 --seed 9 --quiet --out out
  ) >out.txt 2>err.txt
  rc=$?
  [ "$rc" -eq 1 ] || fail "exit code $rc under the file-size limit, expected 1"
  grep -q "default.exr" err.txt || fail "the failed file is not named: $(cat err.txt)"
  grep -qi "too large\|no space\|cannot write\|failed" err.txt || fail "no reason given: $(cat err.txt)"
  echo "file-size limit: $(head -n 1 err.txt)"
  cmp -s out/default.exr before.exr || fail "the earlier EXR was changed"
  cmp -s out/default.png before.png || fail "the earlier PNG was changed"
  no_temporaries out "file-size limit"
  # A point cache too: a sequence under the limit.
  (
    trap '' XFSZ
    ulimit -f 4
    exec "$pbls" render "$scenes/csg_sequence.json" --resolution 8x6 --spp 1 --frames 0-1 --quiet --out seq
  ) >out.txt 2>err.txt
  rc=$?
  [ "$rc" -eq 1 ] || fail "sequence: exit code $rc under the file-size limit, expected 1"
  echo "file-size limit, sequence: $(head -n 1 err.txt)"
  check_complete seq
  no_temporaries seq "file-size limit, sequence"
  ;;
kill)
  # Seeded delays (awk's generator), printed, so a failure can be replayed.
  delays=$(awk -v n="$trials" 'BEGIN { srand(14); for (i = 0; i < n; ++i) printf "%.2f ", 0.05 + 1.5 * rand() }')
  echo "kill delays (s): $delays"
  i=0
  for d in $delays; do
    i=$((i + 1))
    if [ $((i % 3)) -eq 0 ]; then
      # Mid-image: a still.
      "$pbls" render "$scenes/default.json" --resolution 48x32 --spp 64 --quiet --out still >/dev/null 2>&1 &
      dir=still
    else
      # Mid-sequence: a simulated sequence, eight frames, resumed each time.
      "$pbls" render "$scenes/csg_sequence.json" --resolution 16x12 --spp 2 --frames 0-7 --quiet --out seq >/dev/null 2>&1 &
      dir=seq
    fi
    pid=$!
    sleep "$d"
    kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    check_complete "$dir"
    echo "trial $i ($dir, killed after $d s): $(ls "$dir" 2>/dev/null | grep -c . ) files, all complete"
  done
  # A killed process leaves its temporaries (.NAME.pbls-tmp.HOST.PID.N);
  # the next run into the folder removes them, so they never accumulate.
  # One is planted too, of a process known to be gone, so that the check
  # does not depend on a kill landing mid-write.
  left=$(ls -a still seq 2>/dev/null | grep -c 'pbls-tmp')
  echo "temporaries left by the kills: $left"
  sh -c 'exit 0' &
  gone=$!
  wait "$gone"
  host=$(uname -n | tr './' '__')
  mkdir -p seq
  echo partial >"seq/.csg_sequence.0000.exr.pbls-tmp.$host.$gone.0"
  echo other >"seq/.csg_sequence.0000.exr.pbls-tmp.other-host.$gone.0"
  # The next run finishes the sequence from where the kills left it.
  "$pbls" render "$scenes/csg_sequence.json" --resolution 16x12 --spp 2 --frames 0-7 --quiet --out seq \
    --stats resumed.json || fail "the run after the kills failed"
  "$pbls" render "$scenes/default.json" --resolution 48x32 --spp 4 --quiet --out still || fail "the still after the kills failed"
  [ -e "seq/.csg_sequence.0000.exr.pbls-tmp.other-host.$gone.0" ] || fail "another host's temporary was removed"
  rm -f "seq/.csg_sequence.0000.exr.pbls-tmp.other-host.$gone.0"
  no_temporaries seq "the run after the kills"
  no_temporaries still "the still after the kills"
  # Once more with every frame done, so that the run writes nothing into the
  # folder: it must still clear a dead process's temporary (whether the
  # run above had frames left depends on where the kills landed).
  echo partial >"seq/.csg_sequence.0003.exr.pbls-tmp.$host.$gone.0"
  "$pbls" render "$scenes/csg_sequence.json" --resolution 16x12 --spp 2 --frames 0-7 --quiet --out seq \
    || fail "the run over a finished sequence failed"
  no_temporaries seq "the run over a finished sequence"
  for k in 0 1 2 3 4 5 6 7; do
    for ext in exr png ply; do
      ls seq/csg_sequence.*"$k.$ext" >/dev/null 2>&1 || fail "frame $k: no .$ext after the resumed run"
    done
  done
  check_complete seq
  echo "after the kills: $(grep -o '"resumed_from": *-\?[0-9]*' resumed.json), $(grep -c '"rendered": false' resumed.json) frames found done"
  # The resumed frames equal an uninterrupted run's (Z-test, the variance
  # layers are in the EXRs by default).
  "$pbls" render "$scenes/csg_sequence.json" --resolution 16x12 --spp 2 --frames 0-7 --quiet --out clean ||
    fail "the uninterrupted run failed"
  for k in 0 7; do
    a=$(ls seq/csg_sequence.*"$k".exr) b=$(ls clean/csg_sequence.*"$k".exr)
    "$pbls" diff "$a" "$b" || fail "frame $k after the kills differs from an uninterrupted run"
  done
  ;;
sigint)
  "$pbls" render "$scenes/default.json" --resolution 64x48 --spp 100000 --quiet --out out >out.txt 2>err.txt &
  pid=$!
  sleep 2
  kill -INT "$pid"
  # Stopping takes one tile; a render still running 20 s later ignored the
  # signal (a non-interactive shell starts background jobs with SIGINT
  # ignored, so only the program's own handler can stop it).
  for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid"
    fail "the render was still running 20 s after SIGINT"
  fi
  wait "$pid"
  rc=$?
  [ "$rc" -eq 130 ] || fail "exit code $rc after SIGINT, expected 130"
  grep -q "interrupted by SIGINT" err.txt || fail "no message: $(cat err.txt)"
  echo "SIGINT: $(cat err.txt)"
  ls out/default.exr out/default.png >/dev/null 2>&1 && fail "an image was written after SIGINT"
  [ -d out ] && no_temporaries out "SIGINT"
  ;;
*)
  echo "faults.sh: unknown test '$what'" >&2
  exit 2
  ;;
esac
[ "$failures" -eq 0 ] || { echo "$what: $failures failures" >&2; exit 1; }
echo "$what: passed"
