"""A campaign summary as Markdown tables (for notes and docs/).

    python benchmarks/campaign_table.py OUT/summary.json [--sensor NAME] [--rule item|thesis]

Per item (rows) and bin (columns): mean TPR, its 95 % interval and the share
of jobs below 0.5; then mean FPR; then the decisions.
"""

from __future__ import annotations

import argparse
import json


def _cell(row, rule):
    p = "" if rule == "item" else "thesis_"
    m, ci = row.get(f"{p}tpr_mean"), row.get(f"{p}tpr_ci")
    if m is None:
        return "—"
    share = row["share_tpr_below_0_5"] if rule == "item" else None
    text = f"{m:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"
    return text + (f" ({share:.0%} < 0.5)" if share is not None else "") + f" n={row['n_jobs']}"


def tables(summary: dict, sensor: str | None = None, rule: str = "item") -> str:
    rows = [r for r in summary["rows"] if sensor is None or r["sensor"] == sensor]
    bins = sorted({tuple(r["bin"]) for r in rows if r["bin"] is not None})
    items = sorted({r["object"] for r in rows})
    def label(r):
        sweep = ", ".join(f"{k}={v}" for k, v in r.get("sweep", {}).items())
        return r["sensor"] + (f" ({sweep})" if sweep else "")

    sensors = list(dict.fromkeys(label(r) for r in rows))
    out = []
    for s in sensors:
        mine = {(r["object"], None if r["bin"] is None else tuple(r["bin"])): r
                for r in rows if label(r) == s}
        head = [f"{lo:g}–{hi:g} m" for lo, hi in bins]
        out.append(f"**{s}**, TPR (mean [95 % interval] (share of jobs < 0.5)), "
                   f"occupancy rule `{rule}`\n")
        out.append("| item | " + " | ".join(head) + " |")
        out.append("|---" * (len(head) + 1) + "|")
        for it in items:
            out.append(f"| {it} | " + " | ".join(
                _cell(mine[(it, b)], rule) if (it, b) in mine else "—" for b in bins) + " |")
        out.append("")
        out.append(f"**{s}**, FPR mean [95 % interval]\n")
        out.append("| item | " + " | ".join(head) + " |")
        out.append("|---" * (len(head) + 1) + "|")
        p = "" if rule == "item" else "thesis_"
        for it in items:
            cells = []
            for b in bins:
                r = mine.get((it, b))
                m = None if r is None else r.get(f"{p}fpr_mean")
                cells.append("—" if m is None else
                             f"{m:.2f} [{r[f'{p}fpr_ci'][0]:.2f}, {r[f'{p}fpr_ci'][1]:.2f}]")
            out.append(f"| {it} | " + " | ".join(cells) + " |")
        out.append("")
    out.append("| sensor | stop | slow | clear | STOP rate [95 %] | empty scenes: STOP [95 %] |")
    out.append("|---|---|---|---|---|---|")
    for name, d in summary["decisions"].items():
        e = d["empty_scenes"]
        es = "—" if not e["n_jobs"] else (f"{e['stop']}/{e['n_jobs']} "
                                          f"[{e['stop_rate_ci'][0]:.3f}, {e['stop_rate_ci'][1]:.3f}]")
        ci = d["stop_rate_ci"]
        out.append(f"| {name} | {d['stop']} | {d['slow']} | {d['clear']} | "
                   f"{d['stop_rate']:.2f} [{ci[0]:.2f}, {ci[1]:.2f}] | {es} |")
    out.append(f"\njobs: {summary['jobs_done']} of {summary['jobs_total']} done, "
               f"{summary['jobs_failed']} failed")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("summary")
    ap.add_argument("--sensor")
    ap.add_argument("--rule", choices=("item", "thesis"), default="item")
    a = ap.parse_args()
    with open(a.summary) as fh:
        print(tables(json.load(fh), a.sensor, a.rule))


if __name__ == "__main__":
    main()
