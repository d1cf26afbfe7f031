#!/bin/bash
# Step 3 of run.sh: the study (ours, the ceiling, BC, GAIL on seeds 0-4, as the study's Acrobot rows; then AIRL seeds
# 0-2) on every candidate whose mean normalised ceiling over seeds 0-2 is >= 0.9, one folder per condition
# (results/transfer-acrobot-<key>-<value>/; peer cells cover every condition of a run, so they cannot share
# results/transfer's). The irl cells (the rewards: epoch_mean, seeds 0-4) and the nominal cells are results/transfer's,
# copied in, so ours retrains on the same θ as the study's other Acrobot rows; the probe's cells are copied in too.
cd "$(dirname "$0")/../.." || exit 1
probe=results/acrobot-condition-probe
qualifying=$(.venv/bin/python - "$probe" <<'PY'
import json, pathlib, sys
from feature4irl_ros.core.transfer import CEILING_FRACTION
for folder in sorted(pathlib.Path(sys.argv[1]).iterdir()):
    if not (folder / "results.json").is_file():
        continue
    table = json.loads((folder / "results.json").read_text())["summary"]["Acrobot-v1"]
    for condition, row in table.items():
        ceiling = row["methods"].get("ceiling", {}).get("normalised")
        if condition != "nominal" and ceiling is not None:
            print(f"{condition} ceiling {ceiling:.2f}", file=sys.stderr)
            if ceiling >= CEILING_FRACTION:
                print(condition)
PY
)
echo "qualifying: ${qualifying:-none}"
for c in $qualifying; do
  out=results/transfer-acrobot-${c/=/-}
  mkdir -p "$out/cells"
  cp -n results/transfer/cells/Acrobot-v1-irl-seed*.json "$out/cells/"
  cp -n results/transfer/cells/Acrobot-v1-{ours,ceiling,random,expert}-nominal-seed*.json "$out/cells/"
  cp -n "$probe/${c/=/-}"/cells/Acrobot-v1-*-"$c"-seed*.json "$out/cells/"
  nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --perturb "$c" --name "${out#results/}" --workers 1 \
      --methods random expert ours ceiling bc gail --seeds 0 1 2 3 4
done
for c in $qualifying; do
  out=results/transfer-acrobot-${c/=/-}
  nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --perturb "$c" --name "${out#results/}" --workers 1 \
      --methods airl --seeds 0 1 2
done
# Outcome (2026-12-25: started in the twenty-fifth session, cut off by its machine's shutdown after seed 3's BC and
# GAIL cells; rerun 13:35-13:53 UTC, every finished cell reused, load ~2-3 beside the CartPole study and a test run):
# qualifying LINK_MASS_1=2 only. Normalised, seeds 0-4 (AIRL 0-2): ours 0.74, ceiling 0.93, BC 0.93, GAIL 0.87,
# AIRL 0.93; ours -500.0 on seed 3, -95.5 to -113.5 on the others.
# Table and per-seed returns: results/transfer-acrobot-LINK_MASS_1-2/, docs/transfer.md.
