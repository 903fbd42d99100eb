#!/bin/sh
# Restart points of decks/soilbag_cyclic (issue 12, item 9; docs/check_restart.md, "Resuming
# the cyclic test"): the deck's tables beside the engine's restart file, so that a test stopped
# at any moment continues from its last restart point with no row lost or doubled.
#   restart_point.sh begin INCLUDE OUT RESUME
#       RESUME none: writes INCLUDE with `variable resuming equal 0`.  Else RESUME is a restart
#       point file OUT/resume.in written by `write`: INCLUDE sets resuming 1 and includes it
#       (resume_restart resume_step resume_step0 resume_blk resume_snap resume_dt and the byte
#       sizes of the tables then), and the tables are cut back to those sizes: cyclic.txt and
#       leaks.txt into OUT/.cyclic_before.txt and OUT/.leaks_before.txt (the fixes of a resumed
#       test write OUT/.cyclic_part.txt and OUT/.leaks_part.txt, each with its own title lines;
#       soil_strips.txt likewise, with cyclic.txt's rule),
#       snapshots.txt in place.  An ERROR line and quit if RESUME is not such a file.
#   restart_point.sh assemble OUT [done]
#       a resumed test's tables (done: at the test's end, the parts then removed): cyclic.txt = before + the part's rows; leaks.txt = before + the
#       part's events of particles and bonds not reported before (fix bag/chain reports each
#       once; its record of the reported ones is not in the restart file).
#   restart_point.sh write OUT STEP BLK SNAP STEP0 DT RESUMING
#       after `write_restart OUT/resume_*.restart` at the end of block BLK: (assembles a
#       resumed test's tables,) records the tables' sizes and the deck's state in
#       OUT/resume.in (a temporary file renamed: a kill leaves the previous point whole), and
#       removes the older restart files of this test.
# The engine runs `shell` on rank 0 only and reads include files on rank 0 only (every rank
# stops together at a quit).  The include file removes itself when read.
set -e
cmd=$1
shift
size() { if [ -f "$1" ]; then wc -c < "$1" | tr -d ' '; else echo 0; fi; }
assemble() {
  out=$1
  for t in cyclic soil_strips; do
    if [ -f "$out/.${t}_part.txt" ]; then
      { cat "$out/.${t}_before.txt"; grep -v '^#' "$out/.${t}_part.txt" || true; } > "$out/$t.txt.tmp"
      mv "$out/$t.txt.tmp" "$out/$t.txt"
    fi
  done
  if [ -f "$out/.leaks_part.txt" ]; then
    awk 'FNR == NR { print; if ($1 !~ /^#/) seen[$2 " " $3] = 1; next }
         $1 !~ /^#/ && !(($2 " " $3) in seen) { print }' "$out/.leaks_before.txt" "$out/.leaks_part.txt" \
        > "$out/leaks.txt.tmp"
    mv "$out/leaks.txt.tmp" "$out/leaks.txt"
  fi
}
case "$cmd" in
begin)
  inc=$1 out=$2 resume=$3
  if [ "$resume" = none ]; then
    { echo "shell rm $inc"; echo "variable resuming equal 0"; } > "$inc"
    exit 0
  fi
  if [ ! -r "$resume" ] || ! grep -q '^# soilbag_cyclic restart point 1$' "$resume"; then
    { echo "shell rm $inc"
      echo "print 'ERROR: soilbag_cyclic: resume = $resume: not a restart point of this deck (the file resume.in that a test with restart_every > 0 writes in its folder out)'"
      echo '${quit_error}'; } > "$inc"
    exit 0
  fi
  rdir=$(dirname "$resume")
  if [ "$(cd "$rdir" && pwd)" != "$(cd "$out" && pwd)" ]; then
    { echo "shell rm $inc"
      echo "print 'ERROR: soilbag_cyclic: resume = $resume: a restart point continues the test in its own folder ($rdir), not in out = $out'"
      echo '${quit_error}'; } > "$inc"
    exit 0
  fi
  eval "$(sed -n 's/^variable \(resume_[a-z0-9_]*\) equal \([0-9.eE+-]*\)$/\1=\2/p' "$resume")"
  head -c "$resume_cyclic_bytes" "$out/cyclic.txt" > "$out/.cyclic_before.txt"
  if [ -f "$out/soil_strips.txt" ]; then
    head -c "${resume_strips_bytes:-0}" "$out/soil_strips.txt" > "$out/.soil_strips_before.txt"
  fi
  head -c "$resume_leaks_bytes" "$out/leaks.txt" > "$out/.leaks_before.txt"
  if [ -f "$out/snapshots.txt" ]; then
    head -c "$resume_snapshots_bytes" "$out/snapshots.txt" > "$out/snapshots.txt.tmp"
    mv "$out/snapshots.txt.tmp" "$out/snapshots.txt"
  fi
  rm -f "$out/.cyclic_part.txt" "$out/.leaks_part.txt" "$out/.soil_strips_part.txt"
  assemble "$out"
  { echo "shell rm $inc"; echo "variable resuming equal 1"; echo "include $resume"; } > "$inc"
  ;;
assemble)
  assemble "$1"
  [ "$2" = done ] && rm -f "$1/.cyclic_part.txt" "$1/.leaks_part.txt" "$1/.cyclic_before.txt" "$1/.leaks_before.txt" \
    "$1/.soil_strips_part.txt" "$1/.soil_strips_before.txt"
  ;;
write)
  out=$1 step=$2 blk=$3 snap=$4 step0=$5 dt=$6 resuming=$7
  [ "$resuming" = 1 ] && assemble "$out"
  {
    echo "# soilbag_cyclic restart point 1"
    echo "# written at the end of block $blk (step $step); continue the test with -var resume $out/resume.in"
    echo "variable resume_restart string $out/resume_$step.restart"
    echo "variable resume_step equal $step"
    echo "variable resume_step0 equal $step0"
    echo "variable resume_blk equal $blk"
    echo "variable resume_snap equal $snap"
    echo "variable resume_dt equal $dt"
    echo "variable resume_cyclic_bytes equal $(size "$out/cyclic.txt")"
    echo "variable resume_leaks_bytes equal $(size "$out/leaks.txt")"
    echo "variable resume_snapshots_bytes equal $(size "$out/snapshots.txt")"
    echo "variable resume_strips_bytes equal $(size "$out/soil_strips.txt")"
  } > "$out/resume.in.tmp"
  mv "$out/resume.in.tmp" "$out/resume.in"
  for f in "$out"/resume_*.restart; do
    [ "$f" = "$out/resume_$step.restart" ] || rm -f "$f"
  done
  ;;
*)
  echo "restart_point.sh: unknown command $cmd" >&2
  exit 2
  ;;
esac
