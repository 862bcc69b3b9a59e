"""Per-point table of one bond-parameter sweep, read from the run files (nothing typed by hand).

Columns: sweep, key (the scene key swept, e.g. bonds.strength), value, then the columns of
studies/summarise_strength.py (strength, strain at the peak, broken bonds at the peak and at the
end, ...) of the point's run, and started_from_state (the saved compaction it continued).

Snakemake script (rule sweep_table), or:
    /usr/bin/python3 studies/summarise_sweep.py OUT.csv SWEEP KEY RUN1.h5 [RUN2.h5 ...]
where each run's value is read from its scene at KEY.
"""
import os
import sys
from pathlib import Path

import pandas as pd

if "snakemake" in globals():
    _HERE = Path(snakemake.scriptdir)  # noqa: F821 (the script runs from a copy elsewhere)
else:
    _HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE.parent / "figures"))
sys.path.insert(0, str(_HERE))

from runs import Run  # noqa: E402
import make_scene  # noqa: E402
from summarise_strength import summarise  # noqa: E402


def scene_value(run, key):
    """The value at dotted `key` of the run's scene; stages.<type>.<key> names a key of the stage
    of that type (the scene's stages are a list)."""
    return float(value_at(run.scene, key))


def value_at(scene, key):
    try:
        return make_scene.get_key(scene, key.split("."))
    except ValueError as e:
        raise KeyError(str(e)) from None


def table(sweep, key, paths):
    rows = []
    for path in paths:
        run = Run(path, case="1")
        row = {"sweep": sweep, "key": key, "value": scene_value(run, key)}
        row.update(summarise(run))
        row["started_from_state"] = run.attrs.get("started_from_state", "")
        rows.append(row)
    return pd.DataFrame(rows).sort_values("value").reset_index(drop=True)


def write(out_csv, sweep, key, paths):
    out = Path(out_csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    t = table(sweep, key, paths)
    tmp = out.with_name(out.name + ".tmp")  # renamed when complete
    t.to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, out)
    return out, t


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    out, t = write(argv[0], argv[1], argv[2], argv[3:])
    print(t.to_string(index=False))
    print(out)


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        out, t = write(sm.output.csv, sm.params.sweep, sm.params.key, list(sm.input))
        expected = sorted(sm.params.values)
        if sorted(t["value"]) != expected:
            raise ValueError(f"sweep values in the runs {sorted(t['value'])} != config {expected}")
        log.write(t.to_string(index=False) + "\n")
        log.write(f"wrote {out}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
