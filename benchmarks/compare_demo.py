"""Compare two demos' summary.json rows: how many changed, and by how much at most.

    python benchmarks/compare_demo.py BEFORE/summary.json AFTER/summary.json
"""
import json
import sys

a, b = (json.load(open(p)) for p in sys.argv[1:3])
key = lambda r: (r["sensor"], r["distance_m"], r["object"])  # noqa: E731
ra = {key(r): r for r in a["rows"]}
rb = {key(r): r for r in b["rows"]}
print("rows", len(ra), len(rb), "same keys", set(ra) == set(rb))
changed, worst = 0, {}
for k in set(ra) & set(rb):
    x, y = ra[k], rb[k]
    d = {f: abs((x[f] or 0) - (y[f] or 0)) for f in ("tpr_mean", "tpr_std", "fpr_mean", "fpr_std")
         if x[f] is not None or y[f] is not None}
    changed += any(v > 0 for v in d.values())
    for f, v in d.items():
        if v > worst.get(f, (0,))[0]:
            worst[f] = (v, k, x[f], y[f])
print("rows changed", changed)
for f, (v, k, x, y) in sorted(worst.items()):
    print(f"largest change of {f}: {v:.3f} at {k} ({x} -> {y})")
