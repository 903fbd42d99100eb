#!/bin/sh
# The range checks of the decks' variables (issue 12): a deck's header calls
#   shell sh ${libdir}/check_vars.sh INCLUDE DECK NAME=${NAME} RULES [NAME=${NAME} RULES ...]
#   include INCLUDE
# and stops, before any run, with one ERROR line per variable out of range, naming the deck,
# the variable, its value and the allowed range.  (LIGGGHTS 3.8's `if` cannot test whether a
# value is a number: "inf", "nan" or "0.1x" stop it with "Invalid Boolean syntax in if command",
# which names nothing.  So the values are judged here, by awk, and the verdict comes back as an
# include file: empty when every value is fine, else print 'ERROR: ...' lines and quit.)
# The engine runs `shell` on rank 0 only and reads include files on rank 0 only: every rank
# stops together (quit), at any rank count.  The include file removes itself when read.
# RULES: one or more of, joined by commas (no spaces; words safe in a shell command line):
#   num          a finite number (implied by every rule below but oneof, file)
#   int          an integer within 32 bits (-2147483648 .. 2147483647: no wrap)
#   gt:X ge:X lt:X le:X   > >= < <= X; X a number or NAME=VALUE (another variable, named in
#                the message: B gt:H=0.1)
#   divides:X    a whole number that divides X (output intervals of a deck that runs blocks)
#   multiple:X   a whole multiple of X
#   oneof:A/B/C  one of these words (tension_only yes/no)
#   file         an existing, readable file
# Costs one awk process per call, in the header only.
set -f
out=$1
deck=$2
shift 2
mkdir -p "$(dirname "$out")"
awk -v out="$out" -v deck="$deck" '
function isnum(s) { return s ~ /^[+-]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][+-]?[0-9]+)?$/ && finite(s + 0) }
function finite(x) { return sprintf("%g", x) !~ /inf|nan/ }   # (mawk: nan == 0 is true)
function isint(s) { return s ~ /^[+-]?[0-9]+$/ && s + 0 >= -2147483648 && s + 0 <= 2147483647 }
function clean(s) { gsub(/["$&]/, "?", s); gsub(/\047/, "?", s); return s }
# the bound of a comparison: a number, or NAME=VALUE of another variable (its text in the message)
function bound(x,   eq) {
    eq = index(x, "=")
    bval = eq ? substr(x, eq + 1) : x
    btxt = isnum(bval) ? sprintf("%.10g", bval + 0) : bval      # (a value computed by $(...): 15 digits)
    if (eq) btxt = substr(x, 1, eq - 1) " = " btxt
    return isnum(bval)
}
# the allowed range in words, and whether value v obeys rules r
function judge(v, r,   n, k, p, word, arg, ok, desc, isn, kind, ws, m, j) {
    n = split(r, p, ","); ok = 1; desc = ""; kind = "a finite number"
    for (k = 1; k <= n; k++) if (p[k] == "int") kind = "an integer"
    for (k = 1; k <= n; k++) {
        word = p[k]; arg = ""
        if (index(word, ":")) { arg = substr(word, index(word, ":") + 1); word = substr(word, 1, index(word, ":") - 1) }
        if (word == "oneof") {
            m = split(arg, ws, "/"); kind = "one of"; ok = 0
            for (j = 1; j <= m; j++) { kind = kind (j > 1 ? "," : "") " " ws[j]; if (v == ws[j]) ok = 1 }
            continue
        }
        if (word == "file") { kind = "an existing, readable file"; ok = ((getline line < v) >= 0); close(v); continue }
        if (word == "num" || word == "int") continue
        if (word !~ /^(gt|ge|lt|le|divides|multiple)$/ || !bound(arg)) { rule_error = word (arg != "" ? ":" arg : ""); return 0 }
        if (word == "gt") { desc = desc (desc != "" ? " and" : "") " > " btxt; if (isnum(v) && !(v + 0 > bval + 0)) ok = 0 }
        if (word == "ge") { desc = desc (desc != "" ? " and" : "") " >= " btxt; if (isnum(v) && !(v + 0 >= bval + 0)) ok = 0 }
        if (word == "lt") { desc = desc (desc != "" ? " and" : "") " < " btxt; if (isnum(v) && !(v + 0 < bval + 0)) ok = 0 }
        if (word == "le") { desc = desc (desc != "" ? " and" : "") " <= " btxt; if (isnum(v) && !(v + 0 <= bval + 0)) ok = 0 }
        if (word == "divides") {
            desc = desc (desc != "" ? " and" : "") " a divisor of " btxt
            if (isnum(v) && (v + 0 <= 0 || (bval + 0) % (v + 0) != 0)) ok = 0
        }
        if (word == "multiple") {
            desc = desc (desc != "" ? " and" : "") " a multiple of " btxt
            if (isnum(v) && (bval + 0 <= 0 || (v + 0) % (bval + 0) != 0)) ok = 0
        }
    }
    if (kind == "an integer") {
        if (!isint(v)) ok = 0
        if (v ~ /^[+-]?[0-9]+$/ && !isint(v)) desc = desc (desc != "" ? " and" : "") " within 32 bits (-2147483648 .. 2147483647)"
    }
    else if (kind == "a finite number") { if (!isnum(v)) ok = 0 }
    gsub(/^ /, "", desc)
    if (desc ~ /^a /) desc = "and " desc
    allowed = kind (desc != "" ? " " desc : "")
    return ok
}
BEGIN {
    nbad = 0; k = 1
    while (k < ARGC) {
        pair = ARGV[k]; rules = ARGV[k + 1]; k += 2
        eq = index(pair, "=")
        if (eq < 2 || rules == "") { msg[++nbad] = "cannot check the argument(s) " pair " " rules " (a value with spaces?)"; break }
        name = substr(pair, 1, eq - 1); value = substr(pair, eq + 1)
        rule_error = ""
        if (!judge(value, rules)) {
            if (rule_error != "") msg[++nbad] = "variable " name ": unknown check " rule_error " (decks/lib/check_vars.sh)"
            else msg[++nbad] = "variable " name " = " (value == "" ? "(empty)" : value) ", but it must be " allowed
        }
    }
    printf "" > out
    if (nbad > 0) {
        print "shell rm " out > out
        for (i = 1; i <= nbad; i++) printf "print \"ERROR: %s: %s\"\n", clean(deck), clean(msg[i]) > out
        print "${quit_error}" > out
    } else print "shell rm " out > out
    close(out)
    exit 0
}' "$@"
