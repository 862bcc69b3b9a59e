"""Reading the solver's HDF5 run files into pandas, for every figure script."""
import re
from pathlib import Path

import h5py
import pandas as pd
import yaml

# The paper's stages A-D of case 1 (Figs. 3-5): snapshot labels written by the solver.
STAGE_POINTS = {
    "A": "compact_0.525",
    "B": "compact_0.648",
    "C": "compact_end",
    "D": "unload_end",
}


def _text(value):
    if isinstance(value, bytes):
        return value.decode()
    if hasattr(value, "item"):  # numpy scalar, e.g. a fixed-length string attribute
        value = value.item()
        return value.decode() if isinstance(value, bytes) else value
    return value


def case_from_path(path):
    """Case id from a results/<profile>/case<N>/run.h5 path, or None."""
    m = re.search(r"case(\d+)", Path(path).parent.name)
    return m.group(1) if m else None


class Run:
    def __init__(self, path, case=None):
        self.path = Path(path)
        self.case = str(case) if case is not None else case_from_path(path)
        with h5py.File(self.path, "r") as f:
            self.attrs = {k: _text(v) for k, v in f.attrs.items()}
            self.stages = [s for s in str(self.attrs.get("stages", "")).split(",") if s]
            self.timeseries = {
                name: pd.DataFrame({k: ds[()] for k, ds in group.items()})
                for name, group in f.get("timeseries", {}).items()
            }
            # Stage attributes: dt, mass_scaling, steps, wall_time_s, stop_reason, ...
            self.timeseries_attrs = {
                name: {k: _text(v) for k, v in group.attrs.items()}
                for name, group in f.get("timeseries", {}).items()
            }
            self.snapshot_attrs = {
                label: {k: _text(v) for k, v in group.attrs.items()}
                for label, group in f.get("snapshots", {}).items()
            }
        self.scene = yaml.safe_load(self.attrs["scene"]) if "scene" in self.attrs else {}

    def stage_attrs(self, stage_name):
        """Attributes the solver wrote for a stage (by its group name, e.g. "compact")."""
        return self.timeseries_attrs.get(stage_name, {})

    def stage_settings(self, stage_type):
        for stage in self.scene.get("stages", []):
            if stage.get("type") == stage_type:
                return stage
        return {}

    @property
    def target_packing(self):
        return self.stage_settings("compact").get("target_packing")


def single_run_script(build_figure, doc, sm=None, argv=None):
    """Entry point of a figure drawn from one run of case 1: a Snakemake `script:` rule
    (input.run, params.case, output.pdf/csv, log) or `SCRIPT OUT.pdf RUN.h5`."""
    import style  # noqa: PLC0415 (figure scripts import style first; it picks the backend)

    if sm is not None:
        fig, table = build_figure(Run(sm.input.run, case=sm.params.case))
        with open(sm.log[0], "w") as log:
            for path in style.write(fig, table, sm.output.pdf, sm.output.csv):
                log.write(f"wrote {path}\n")
        return
    if len(argv) != 2:
        raise SystemExit(doc)
    fig, table = build_figure(Run(argv[1], case="1"))
    for path in style.write(fig, table, argv[0]):
        print(path)
