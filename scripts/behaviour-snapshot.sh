#!/usr/bin/env bash
# Behaviour snapshot for refactors: solves every built-in criterion at N = 50 with the default
# settings and prints, per criterion, the objective, the iteration count and the SHA-256 of
# solution.json. Two snapshots taken before and after a behaviour-preserving change must be
# identical (diff them). Usage: scripts/behaviour-snapshot.sh [pedalopt binary] > snapshot.txt
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${1:-$here/target/release/pedalopt}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for c in TRACKING STRESS ACT ENERGY SMOOTH-ENERGY FDOT; do
    "$bin" solve "$here/models/standard.toml" --criterion "$c" --nodes 50 \
        --out "$work/$c" >/dev/null 2>&1
    python3 - "$work/$c" "$c" <<'PY'
import hashlib, json, sys
d, c = sys.argv[1], sys.argv[2]
s = json.load(open(f"{d}/summary.json"))
h = hashlib.sha256(open(f"{d}/solution.json", "rb").read()).hexdigest()
print(f"{c:14s} objective {s['objective']!r:24s} iterations {s['iterations']:4d} solution.json {h}")
PY
done
