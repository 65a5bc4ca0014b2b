#!/usr/bin/env bash
# How low can a split design's torque-curve fit go? Re-fits every shipped 10-muscle design
# (`pedalopt split-model`, curve postures, 8 starts) with its bounds loosened step by step and
# prints, per design and bound setting, the fit RMS of the joint actions the split touches
# beside the seed's RMS (Study Two, issue "Study Two faithfully": "or the floor shown").
#
#   scripts/split-floor.sh [path/to/pedalopt] > table.md
#
# Bound settings (each re-fit starts from the same start values; the shipped designs are the
# first row):
#   shipped : neighbours' volume within ±20 %, new muscles' fibre limits [0.4, 1.5] L_opt
#   vol 50  : ±50 %, [0.4, 1.5]
#   vol 90  : ±90 %, fibre limits [0.2, 2.0] L_opt (far outside physiology: the floor of the
#             three-parameter Hill muscles on these paths, not a design one would use)
# Nothing is written outside a temporary directory, which is removed at the end.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-$here/target/release/pedalopt}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

actions_of() {
    case "$1" in
        RECT) echo "hip flexion|knee extension" ;;
        HAMS) echo "hip extension|knee flexion" ;;
        GAST) echo "knee flexion|ankle plantarflexion" ;;
    esac
}

echo "| base model | design | bounds | action | fit RMS [N m] | seed RMS [N m] | bound active in the fit |"
echo "|---|---|---|---|---|---|---|"
for base in standard park2022; do
    for muscle in RECT HAMS GAST; do
        for setting in "shipped:0.2:0.4,1.5" "vol 50:0.5:0.4,1.5" "vol 90:0.9:0.2,2.0"; do
            IFS=: read -r label vol fibre <<< "$setting"
            report="$tmp/fit.md"
            "$bin" split-model "$here/models/$base.toml" --muscle "$muscle" \
                --neighbour-volume-change "$vol" --fibre-range "$fibre" --no-curves-comparison \
                --out "$tmp/design.toml" --report "$report" --force > /dev/null
            # Which parameters ended on a bound (the report marks them "(lower bound)",
            # "(upper bound)" or "(active)").
            active="$(awk -F'|' '/^## Fitted parameters/{on=1} on && /^\| [A-Z]/ && /bound\)|active\)/ {gsub(/ /,"",$2); printf "%s%s", sep, $2; sep=", "}' "$report")"
            IFS='|' read -r -a acts <<< "$(actions_of "$muscle")"
            for act in "${acts[@]}"; do
                row="$(grep -E "^\| $act \|" "$report" | head -1)"
                rms="$(echo "$row" | cut -d'|' -f3 | tr -d ' ')"
                seed="$(echo "$row" | cut -d'|' -f4 | sed 's/^ *//;s/ *$//')"
                echo "| $base | ${muscle}-10 | $label | $act | $rms | $seed | ${active:-none} |"
            done
        done
    done
done
