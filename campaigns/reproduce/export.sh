#!/usr/bin/env bash
# campaigns/reproduce/export.sh DB [OUT]: what the reproduction campaigns of
# database DB have computed, as files a later session or a reader rebuilds
# the tables from (docs/reproduction.md, section 5).  For every campaign of
# DB that has a done job, OUT/NAME/ (default docs/reproduction/data/) gets
#   points.csv   granpack export: per point and state, n, mean, SD and SE
#   jobs.csv     granpack export --per-job: one row per job and state
#   states.csv   what export leaves out, per job and state (states.py): the
#                pressure tensor, the cell, t_jam, the stage's time and steps,
#                a held stage's first jamming, the force-ratio histogram
#   approach.csv the approach to P_a of each method I job with a time series
#                (fluctuations.py); left out when there is none
#   status.txt   granpack status of the campaign, and the solver revisions
#                that made its results (from the results view)
# and docs/reproduction/figures/NAME.png (FIGURES) gets the paper's figure of
# the campaign as granpack report --style paper --paper-only draws it, for
# the campaigns that have one (gnuplot; skipped without it).
# Partial campaigns are exported too: n in points.csv says how many seeds
# are in each mean.  Uses the granpack next to this checkout's build
# (GRANPACK, default build/granpack).  Reads DB only.
set -euo pipefail
cd "$(dirname "$0")/../.."
db=${1:?usage: campaigns/reproduce/export.sh DB [OUT]}
out=${2:-docs/reproduction/data}
figures=${FIGURES:-docs/reproduction/figures}
gp=${GRANPACK:-build/granpack}
[ -r "$db" ] || { echo "export.sh: $db: no such database" >&2; exit 2; }
names=$(sqlite3 -readonly "$db" "SELECT DISTINCT c.name FROM campaigns c JOIN jobs j ON j.campaign = c.id
                                 WHERE j.state = 'done' ORDER BY c.id")
[ -n "$names" ] || { echo "export.sh: $db: no done job yet"; exit 0; }
for name in $names; do
    dir=$out/$name
    mkdir -p "$dir"
    "$gp" --db "$db" export --campaign "$name" --allow-mixed -o "$dir/points.csv"
    "$gp" --db "$db" export --campaign "$name" --per-job -o "$dir/jobs.csv"
    python3 campaigns/reproduce/states.py "$db" "$name" "$dir/states.csv"
    GRANPACK=$gp python3 campaigns/reproduce/fluctuations.py "$db" "$name" "$dir/approach.csv"
    [ "$(wc -l < "$dir/approach.csv")" -gt 1 ] || rm -f "$dir/approach.csv"
    {
        "$gp" --db "$db" status --campaign "$name"
        echo
        echo "solver revisions of the done jobs:"
        sqlite3 -readonly "$db" "SELECT DISTINCT a.solver_revision FROM attempts a JOIN jobs j ON j.id = a.job
                                 JOIN campaigns c ON c.id = j.campaign
                                 WHERE c.name = '$name' AND j.state = 'done' AND a.outcome = 'done'"
        echo "exported $(date -u +%Y-%m-%dT%H:%MZ)"
    } > "$dir/status.txt"
    drawn=""
    if command -v gnuplot >/dev/null; then
        tmp=$(mktemp -d)
        "$gp" --db "$db" report --campaign "$name" --style paper --paper-only --allow-mixed -o "$tmp" >/dev/null ||
            echo "export.sh: $name: granpack report failed; no figure" >&2
        for png in "$tmp"/*_paper.png; do
            [ -e "$png" ] || continue
            mkdir -p "$figures"
            fig=$figures/$(basename "$png" _paper.png).png
            cp "$png" "$fig"
            drawn="$drawn, figure $fig"
        done
        rm -rf "$tmp"
    fi
    echo "$dir: $(($(wc -l < "$dir/jobs.csv") - 1)) job rows$drawn"
done
