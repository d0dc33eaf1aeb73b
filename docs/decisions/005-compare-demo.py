import json
a = json.load(open("/tmp/baseline_demo/summary.json"))
b = json.load(open("/tmp/h5demo/summary.json"))
key = lambda r: (r["sensor"], r["distance_m"], r["object"])
ra = {key(r): r for r in a["rows"]}; rb = {key(r): r for r in b["rows"]}
print("rows", len(ra), len(rb), "same keys", set(ra) == set(rb))
changed = 0; worst = {}
for k in ra:
    x, y = ra[k], rb[k]
    d = {f: abs((x[f] or 0) - (y[f] or 0)) for f in ("tpr_mean", "tpr_std", "fpr_mean", "fpr_std") if x[f] is not None or y[f] is not None}
    if any(v > 0 for v in d.values()):
        changed += 1
    for f, v in d.items():
        if v > worst.get(f, (0,))[0]:
            worst[f] = (v, k, x[f], y[f])
print("changed rows", changed)
for f, w in worst.items(): print(f, w)
# per sensor change
import collections
per = collections.defaultdict(list)
for k in ra:
    if ra[k]["tpr_mean"] is not None: per[k[0]].append(rb[k]["tpr_mean"] - ra[k]["tpr_mean"])
for s, v in per.items(): print(s, "mean dTPR %.4f, max |dTPR| %.4f, n=%d" % (sum(v)/len(v), max(map(abs, v)), len(v)))
print(set(a) - {"rows"}, {k: (a[k], b.get(k)) for k in a if k != "rows"})
