#!/bin/sh
# decks/soilbag_structure's `settled` variable: load a structure settled by an earlier run of the
# same scene instead of settling it again (docs/structures.md).
#   settled.sh INCLUDE DECK SETTLED OUT
#     SETTLED none: INCLUDE sets `variable from_settled equal 0`.  Else SETTLED must be the
#     structure.restart an earlier run of this deck wrote at the end of its settling, beside its
#     structure.txt (the settling's rows the post-processing reads), and not in OUT (that run's
#     tables would be overwritten): INCLUDE sets from_settled 1 and settled_dir (the settling
#     run's folder, absolute: the deck notes it in OUT/scene_used.txt); otherwise an ERROR line naming the variable and the value,
#     and the driver's quit_error.
# The engine runs `shell` on rank 0 only and reads include files on rank 0 only (every rank
# stops together at a quit).  The include file removes itself when read.
set -e
inc=$1 deck=$2 settled=$3 out=$4
if [ "$settled" = none ]; then
  { echo "shell rm $inc"; echo "variable from_settled equal 0"; } > "$inc"
  exit 0
fi
fail() {
  { echo "shell rm $inc"; echo "print 'ERROR: $deck: settled = $settled: $1'"; echo '${quit_error}'; } > "$inc"
  exit 0
}
[ -r "$settled" ] || fail "no such readable file (the structure.restart of an earlier run of this scene)"
sdir=$(cd "$(dirname "$settled")" && pwd)
[ -f "$sdir/structure.txt" ] || fail "no structure.txt beside it (the settling run's table, which the post-processing reads)"
mkdir -p "$out"
[ "$sdir" != "$(cd "$out" && pwd)" ] || fail "it is in out = $out, whose tables this run would overwrite: load into another folder"
{ echo "shell rm $inc"; echo "variable from_settled equal 1"; echo "variable settled_dir string $sdir"; } > "$inc"
