import sys
sys.path.insert(0, sys.argv[1])
from bumperlab import pipeline
from bumperlab.scenario import parse_scenario
for preset in ("corridor", "workshop", "basement", "open-hall"):
    for seed in (0, 1, 2):
        sc = parse_scenario({"version": 1, "name": f"empty-{preset}-{seed}", "seed": seed,
                             "environment": {"preset": preset}, "rig": {"model": "none"},
                             "sensors": [{"kind": "trinocular"}], "ground_truth": "exact"})
        res, _, _ = pipeline.evaluate(sc)
        b = res["sensors"]["trinocular"]
        print(preset, seed, res["bumper"]["decision"], b["points"], b["bumper"].get("reason", "")[:90], flush=True)
