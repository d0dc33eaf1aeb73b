"""Decisions of the demo's 9 scenes and the 12 empty scenes (the code on PYTHONPATH)."""
import json, sys
from bumperlab.campaign.demo import demo_scenarios
from bumperlab.pipeline import simulate_and_detect
from bumperlab.scenario import parse_scenario
from bumperlab.bumper.decision import fuse_decisions

out = {}
which = sys.argv[2]
if which == "empty":
    for preset in ("corridor", "workshop", "basement", "open-hall"):
        for seed in range(3):
            sc = parse_scenario({"version": 1, "name": f"empty-{preset}-{seed}", "seed": seed,
                                 "environment": {"preset": preset}, "rig": {"model": "none"},
                                 "sensors": [{"kind": "trinocular"}], "ground_truth": "exact"},
                                source="check")
            _, outs = simulate_and_detect(sc)
            out[sc.name] = {n: [o.decision.decision.value, o.decision.reason] for n, o in outs.items()}
            print(sc.name, out[sc.name], flush=True)
else:
    for sc in demo_scenarios():
        _, outs = simulate_and_detect(sc)
        d = {n: [o.decision.decision.value, o.decision.reason] for n, o in outs.items()}
        d["fused"] = fuse_decisions({n: o.decision for n, o in outs.items()}).decision.value
        out[sc.name] = d
        print(sc.name, d, flush=True)
json.dump(out, open(sys.argv[1], "w"), indent=1)
