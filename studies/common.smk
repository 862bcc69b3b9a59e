# Helpers shared by all the .smk files: where outputs go and what the config tables hold.
# Functions live here only; Snakemake's linter objects to functions mixed with rules.

RESULTS = str(config.get("results", "results")).rstrip("/")
PROFILE = str(config["profile"])
# --config passes values as strings; YAML keys of `cases` are ints. Key everything by str.
CASES = {str(k): v for k, v in config["cases"].items()}
CASES_IN_ALL = [str(c) for c in config["cases_in_all"]]

if PROFILE not in config["profiles"]:
    raise ValueError(f"profile {PROFILE!r} is not defined; profiles: {sorted(config['profiles'])}")
for _c in CASES_IN_ALL:
    if _c not in CASES:
        raise ValueError(f"cases_in_all names case {_c!r}, which `cases` does not define")

wildcard_constraints:
    profile="[A-Za-z0-9_-]+",
    case="[0-9]+",


def case_dir(profile, case):
    return f"{RESULTS}/{profile}/case{case}"


def run_file(profile, case):
    return f"{case_dir(profile, case)}/run.h5"


def figure_file(profile, name):
    return f"{RESULTS}/{profile}/figures/{name}"


def profile_settings(wildcards):
    return config["profiles"][wildcards.profile]


def case_settings(wildcards):
    return CASES[wildcards.case]


def scene_base(wildcards):
    return {"scene": config["scene"], "stages": config["stages"]}


def runs_in_all(wildcards):
    return [run_file(wildcards.profile, c) for c in CASES_IN_ALL]


def run_threads(wildcards):
    """OpenMP threads of one solver run: the profile's `threads`, else 2."""
    return int(config["profiles"][wildcards.profile].get("threads", 2))


def table_file(profile, name):
    return f"{RESULTS}/{profile}/tables/{name}"


# ---- sweeps ----------------------------------------------------------------------------------

SWEEPS = config.get("sweeps", {}) or {}
SWEEPS_IN_ALL = [str(x) for x in config.get("sweeps_in_all", [])]
for _s in SWEEPS_IN_ALL:
    if _s not in SWEEPS:
        raise ValueError(f"sweeps_in_all names sweep {_s!r}, which `sweeps` does not define")
for _name, _sw in SWEEPS.items():
    if str(_sw.get("case")) not in CASES:
        raise ValueError(f"sweep {_name!r}: case {_sw.get('case')!r} is not in `cases`")
    if not _sw.get("key") or not _sw.get("values"):
        raise ValueError(f"sweep {_name!r} needs `key` (a path like [bonds, strength]) and `values`")


def point_name(value):
    """Directory name of a sweep point: its value, %g."""
    return format(float(value), "g")


def sweep_points(sweep):
    return [point_name(v) for v in SWEEPS[sweep]["values"]]


def sweep_value(wildcards):
    for v in SWEEPS[wildcards.sweep]["values"]:
        if point_name(v) == wildcards.point:
            return v
    raise ValueError(f"sweep {wildcards.sweep}: no point {wildcards.point}")


def sweep_case(wildcards):
    return CASES[str(SWEEPS[wildcards.sweep]["case"])]


def sweep_sets(wildcards):
    return [(list(SWEEPS[wildcards.sweep]["key"]), sweep_value(wildcards))]


def sweep_reuses_compaction(sweep):
    """A sweep over bond parameters continues its case's saved compaction; a sweep over anything
    else (friction, a punch speed, ...) changes the compaction and runs every stage per point."""
    return list(SWEEPS[sweep]["key"])[0] == "bonds"


def sweep_state(wildcards):
    if not sweep_reuses_compaction(wildcards.sweep):
        return []
    case = str(SWEEPS[wildcards.sweep]["case"])
    return f"{RESULTS}/{wildcards.profile}/compacted/case{case}/state.h5"


def sweep_start(wildcards, input):
    return f"--start-from {input.state}" if sweep_reuses_compaction(wildcards.sweep) else ""


def sweep_run_files(profile, sweep):
    return [f"{RESULTS}/{profile}/sweeps/{sweep}/{p}/run.h5" for p in sweep_points(sweep)]


def sweep_runs(wildcards):
    return sweep_run_files(wildcards.profile, wildcards.sweep)


def all_sweep_runs(wildcards):
    return [f for s in SWEEPS_IN_ALL for f in sweep_run_files(wildcards.profile, s)]


# ---- accuracy-cost study -----------------------------------------------------------------------

FIDELITY = config.get("fidelity", {}) or {}
FIDELITY_CONTROLS = FIDELITY.get("controls", {}) or {}
if "controls_in_study" in FIDELITY:
    for _c in FIDELITY["controls_in_study"]:
        if _c not in FIDELITY_CONTROLS:
            raise ValueError(f"fidelity.controls_in_study names {_c!r}, which `controls` does "
                             f"not define; defined: {sorted(FIDELITY_CONTROLS)}")
    FIDELITY_CONTROLS = {c: FIDELITY_CONTROLS[c] for c in FIDELITY["controls_in_study"]}
FIDELITY_SEEDS = [int(s) for s in FIDELITY.get("seeds", [1])]
for _name, _c in FIDELITY_CONTROLS.items():
    _keys = _c.get("keys") or []
    if not _keys or not _c.get("factors"):
        raise ValueError(f"fidelity control {_name!r} needs `keys` (scene key paths) and `factors`")
    for _extra in ("powers", "integer"):
        if _extra in _c and len(_c[_extra]) != len(_keys):
            raise ValueError(f"fidelity control {_name!r}: `{_extra}` needs one entry per key")
    if float(_c.get("reference", 1.0)) not in [float(f) for f in _c["factors"]]:
        raise ValueError(f"fidelity control {_name!r}: reference {_c.get('reference')!r} "
                         f"is not one of its factors {_c['factors']}")
    if _name == "base":
        raise ValueError("fidelity control name 'base' is reserved (the runs at factor 1)")
if FIDELITY_CONTROLS and str(FIDELITY.get("case")) not in CASES:
    raise ValueError(f"fidelity: case {FIDELITY.get('case')!r} is not in `cases`")


def fidelity_profile(profile):
    """The profile the accuracy-cost study varies for the targets of `profile`."""
    return str(FIDELITY.get("profile") or profile)


def fidelity_point(control, factor):
    """(control, point) of a setting's runs: factor 1 of every control is the profile itself,
    run once as control `base`."""
    if float(factor) == 1.0:
        return "base", point_name(1.0)
    return control, point_name(factor)


def fidelity_settings():
    """Every (control, factor, seed) of the study, the shared factor-1 runs once per control."""
    out = []
    for name, c in FIDELITY_CONTROLS.items():
        one_seed = {float(f) for f in c.get("one_seed", [])}
        for f in c["factors"]:
            seeds = FIDELITY_SEEDS[:1] if float(f) in one_seed else FIDELITY_SEEDS
            out += [(name, float(f), s) for s in seeds]
    return out


def profile_seed(profile):
    """The seed of a profile's scenes (its own, else the config scene's)."""
    own = (config["profiles"][profile].get("scene") or {}).get("seed")
    return int(own if own is not None else config["scene"].get("seed", 1))


def fidelity_run_path(profile, control, factor, seed):
    """A setting's run; the profile's own setting with the profile's seed is the case run
    itself (results/<profile>/case<N>/run.h5), not run twice."""
    c, p = fidelity_point(control, factor)
    if c == "base" and int(seed) == profile_seed(profile):
        return run_file(profile, str(FIDELITY["case"]))
    return f"{RESULTS}/{profile}/fidelity/{c}/{p}/seed{seed}/run.h5"


def fidelity_runs(wildcards):
    """Run files of the study, each once (in the order of fidelity_settings)."""
    seen = []
    for c, f, s in fidelity_settings():
        path = fidelity_run_path(wildcards.profile, c, f, s)
        if path not in seen:
            seen.append(path)
    return seen


def fidelity_rows(wildcards):
    """What each row of the study table is: control, factor, seed and its run file."""
    return [
        {"control": c, "factor": f, "seed": s,
         "run": fidelity_run_path(wildcards.profile, c, f, s),
         "reference": float(FIDELITY_CONTROLS[c].get("reference", 1.0)),
         "label": FIDELITY_CONTROLS[c].get("label", c)}
        for c, f, s in fidelity_settings()
    ]


def fidelity_case(wildcards):
    return CASES[str(FIDELITY["case"])]


def fidelity_sets(wildcards):
    return [(["seed"], int(wildcards.seed))]


def fidelity_scales(wildcards):
    if wildcards.control == "base":
        return []
    c = FIDELITY_CONTROLS[wildcards.control]
    keys = c["keys"]
    powers = c.get("powers", [1] * len(keys))
    integer = c.get("integer", [False] * len(keys))
    return [{"path": list(k), "factor": float(wildcards.point), "power": float(pw),
             "integer": bool(it)} for k, pw, it in zip(keys, powers, integer)]
