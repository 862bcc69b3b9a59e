# Helpers shared by all the .smk files: where outputs go and what the config tables hold.
# Functions live here only; Snakemake's linter objects to functions mixed with rules.

import os
import sys

sys.path.insert(0, os.path.join(workflow.basedir, "studies"))
from make_scene import STAGE_ORDER, build_scene, first_stage_touched, get_key, resolve_profiles  # noqa: E402

# A profile with `based_on: <profile>` is that profile with its own keys changed (null removes
# one): resolved once here, so every rule sees whole profiles.
config["profiles"] = resolve_profiles(config["profiles"])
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
    seed="[0-9]+",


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


def brazilian_runs_in_all(wildcards):
    """The Brazilian test of every case in `all` (studies/brazilian.smk)."""
    return [f"{RESULTS}/{wildcards.profile}/brazilian/case{c}/run.h5" for c in CASES_IN_ALL]


def run_threads(wildcards):
    """OpenMP threads of one solver run: the profile's `threads`, else 2."""
    return int(config["profiles"][wildcards.profile].get("threads", 2))


def table_file(profile, name):
    return f"{RESULTS}/{profile}/tables/{name}"


# ---- saved states: one fill per seed, one compaction per case and seed ----------------------------
# A run continues (--start-from) the latest saved state its changes leave alone: the fill of its
# seed (fill/seed<S>/, the stages up to the fill) unless it changes the particles, the physics or
# the fill; its case's compaction (compacted/case<N>/seed<S>/, the stages before bonding) unless
# it changes a stage before bonding. The solver refuses a state that does not fit the scene, and
# the continued run has the bits of the run that does every stage itself.

def case_shares_fill(case):
    """A case's fill is the profile's fill of its seed unless the case row overlays the scene
    or the fill stage."""
    row = CASES[str(case)]
    return not row.get("scene") and not (row.get("stages") or {}).get("fill")


def fill_state_file(profile, seed):
    return f"{RESULTS}/{profile}/fill/seed{seed}/state.h5"


def compacted_state_file(profile, case, seed):
    return f"{RESULTS}/{profile}/compacted/case{case}/seed{seed}/state.h5"


def compaction_state_file(profile, case, seed):
    return f"{RESULTS}/{profile}/compaction/case{case}/seed{seed}/state.h5"


def compaction_before(profile, case):
    """The case whose compaction this case's continues (None: it compacts from the fill). The
    cases whose row is their target_packing alone share the fill and compact alike up to the
    lowest target: each continues the one with the next lower target, saved at that target
    (--save-state-open), with the bits of a compaction from the fill. Not where the profile's
    compaction stops at a punch pressure."""
    row = CASES[str(case)]
    compact = {**(config["stages"].get("compact") or {}),
               **((config["profiles"][profile].get("stages") or {}).get("compact") or {})}
    if set(row) != {"target_packing"} or compact.get("target_pressure"):
        return None
    mine = float(row["target_packing"])
    lower = [(float(r["target_packing"]), c) for c, r in CASES.items()
             if set(r) == {"target_packing"} and float(r["target_packing"]) < mine]
    return max(lower)[1] if lower else None


def compaction_chain(profile, case, seed):
    """The compaction states behind a case's, first to last (compaction_before), its own last."""
    chain = [str(case)]
    while (prev := compaction_before(profile, chain[0])) is not None:
        chain.insert(0, prev)
    return [compaction_state_file(profile, c, seed) for c in chain]


def state_chain(profile, case, seed, paths=()):
    """The saved states a run of `case` with `seed` continues, first to last, when it changes
    the scene keys at `paths` (key paths as in the config; none for the case itself). Each
    state's run continues the one before it; the run itself starts from the last."""
    first = min((first_stage_touched(p) for p in paths), default=len(STAGE_ORDER))
    chain = []
    if first > 0 and case_shares_fill(case):
        chain.append(fill_state_file(profile, seed))
    if first > STAGE_ORDER.index("relax"):
        chain.append(compacted_state_file(profile, case, seed))
    return chain


def start_option(wildcards, input):
    """--start-from for a rule whose input `state` is the state it continues (or empty)."""
    return f"--start-from {input.state}" if len(input.state) else ""


def case_seed(profile, case):
    """The seed of a case's scene: the case row's own, else the profile's."""
    own = (CASES[str(case)].get("scene") or {}).get("seed")
    return int(own) if own is not None else profile_seed(profile)


def case_state(wildcards):
    return state_chain(wildcards.profile, wildcards.case,
                       case_seed(wildcards.profile, wildcards.case))[-1:]


def compaction_start(wildcards):
    """The state a case's compaction continues: the compaction of the case before it
    (compaction_before), else the fill of its seed (none when the case has a fill of its own)."""
    prev = compaction_before(wildcards.profile, wildcards.case)
    if prev is not None:
        return [compaction_state_file(wildcards.profile, prev, wildcards.seed)]
    if not case_shares_fill(wildcards.case):
        return []
    return [fill_state_file(wildcards.profile, wildcards.seed)]


def compacted_start(wildcards):
    """The compaction a case's unloading and relaxation continue."""
    return [compaction_state_file(wildcards.profile, wildcards.case, wildcards.seed)]


def seed_sets(wildcards):
    return [(["seed"], int(wildcards.seed))]


def first_case(wildcards):
    """A case row for a scene of the fill only (a fill does not depend on the case)."""
    return CASES[sorted(c for c in CASES if case_shares_fill(c))[0]]


def state_manifests(wildcards):
    """Manifests of the runs that saved the states of every case and sweep point in `all`: the
    states each continues (state_chain) and, behind a case's stages before bonding, the
    compactions that one continues (compaction_chain)."""
    p = wildcards.profile
    wanted = [(c, case_seed(p, c), ()) for c in CASES_IN_ALL]
    wanted += [(str(SWEEPS[s]["case"]), case_seed(p, SWEEPS[s]["case"]), [SWEEPS[s]["key"]])
               for s in SWEEPS_IN_ALL]
    files = set()
    for case, seed, paths in wanted:
        chain = state_chain(p, case, seed, paths)
        files.update(chain)
        if compacted_state_file(p, case, seed) in chain:
            files.update(compaction_chain(p, case, seed))
    return sorted(f.replace("state.h5", "run.manifest.json") for f in files)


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


def sweep_state(wildcards):
    """The saved state a sweep point continues (see state_chain), or none."""
    sw = SWEEPS[wildcards.sweep]
    chain = state_chain(wildcards.profile, str(sw["case"]),
                        case_seed(wildcards.profile, sw["case"]), [sw["key"]])
    return chain[-1:]


def case_scene_value(profile, case, path):
    """The value the case's own scene has at key `path` (None if it sets none)."""
    scene = build_scene({"scene": config["scene"], "stages": config["stages"]},
                        config["profiles"][profile], CASES[str(case)])
    try:
        return get_key(scene, path)
    except ValueError:
        return None


def sweep_run_files(profile, sweep):
    """Run files of a sweep's points; a point at the case's own value is the case run itself
    (results/<profile>/case<N>/run.h5), not run twice."""
    sw = SWEEPS[sweep]
    own = case_scene_value(profile, sw["case"], sw["key"])
    out = []
    for v in sw["values"]:
        same = isinstance(own, (int, float)) and float(own) == float(v)
        out.append(run_file(profile, str(sw["case"])) if same
                   else f"{RESULTS}/{profile}/sweeps/{sweep}/{point_name(v)}/run.h5")
    return out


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


# The study at scale: some controls of the same study on another (larger) profile itself, with
# their own factors and seeds (`fidelity.at_scale`); its tables are that profile's.
AT_SCALE = FIDELITY.get("at_scale", {}) or {}
AT_SCALE_CONTROLS = {}
if AT_SCALE:
    if str(AT_SCALE.get("profile")) not in config["profiles"]:
        raise ValueError(f"fidelity.at_scale.profile {AT_SCALE.get('profile')!r} is not a profile; "
                         f"defined: {sorted(config['profiles'])}")
    for _name, _own in (AT_SCALE.get("controls") or {}).items():
        if _name not in (FIDELITY.get("controls") or {}):
            raise ValueError(f"fidelity.at_scale.controls names {_name!r}, which "
                             f"fidelity.controls does not define; defined: "
                             f"{sorted(FIDELITY.get('controls') or {})}")
        _c = {**FIDELITY["controls"][_name], **(_own or {})}
        if float(_c.get("reference", 1.0)) not in [float(f) for f in _c["factors"]]:
            raise ValueError(f"fidelity.at_scale control {_name!r}: reference "
                             f"{_c.get('reference')!r} is not one of its factors {_c['factors']}")
        AT_SCALE_CONTROLS[_name] = _c
    if not AT_SCALE_CONTROLS:
        raise ValueError("fidelity.at_scale needs `controls` (control: {factors, reference}, "
                         "or {} for the study's own)")
AT_SCALE_PROFILE = str(AT_SCALE["profile"]) if AT_SCALE else None
AT_SCALE_SEEDS = [int(s) for s in AT_SCALE.get("seeds", [1])] if AT_SCALE else []


def at_scale(profile):
    """Whether the study on `profile` is the at-scale one (not the study's own profile, where
    the whole study runs)."""
    return profile == AT_SCALE_PROFILE and profile != fidelity_profile(PROFILE)


def reported_scatter_profile(profile):
    """The profile whose accuracy-cost table gives `profile`'s seed scatter: the profile itself
    where the study at scale runs on it (its own compacts, several seeds), else the study's."""
    return profile if at_scale(profile) else fidelity_profile(profile)


def study_controls(profile):
    """The controls the study runs on `profile`: the at-scale ones on the at-scale profile."""
    return AT_SCALE_CONTROLS if at_scale(profile) else FIDELITY_CONTROLS


def study_seeds(profile):
    return AT_SCALE_SEEDS if at_scale(profile) else FIDELITY_SEEDS


def fidelity_settings(profile):
    """Every (control, factor, seed) of the study, the shared factor-1 runs once per control."""
    out = []
    seeds_all = study_seeds(profile)
    for name, c in study_controls(profile).items():
        one_seed = {float(f) for f in c.get("one_seed", [])}
        for f in c["factors"]:
            seeds = seeds_all[:1] if float(f) in one_seed else seeds_all
            out += [(name, float(f), s) for s in seeds]
    return out


def profile_seed(profile):
    """The seed of a profile's scenes (its own, else the config scene's)."""
    own = (config["profiles"][profile].get("scene") or {}).get("seed")
    return int(own if own is not None else config["scene"].get("seed", 1))


def study_post_peak(profile):
    """The post_peak_fraction of the study's compressions on `profile` (0: to final_strain).
    Every output the study reads is taken at the peak, so a run that stops once the stress has
    fallen past it reads the same bits as one to final_strain."""
    own = AT_SCALE.get("post_peak_fraction") if at_scale(profile) else None
    return float(own if own is not None else FIDELITY.get("post_peak_fraction", 0.0) or 0.0)


def study_stop_sets(profile):
    """The (key path, value) that makes a study run's compression stop after its peak."""
    f = study_post_peak(profile)
    return [(["stages", "compress", "post_peak_fraction"], f)] if f > 0 else []


def fidelity_run_path(profile, control, factor, seed):
    """A setting's run; the profile's own setting with the profile's seed is the case run
    itself (results/<profile>/case<N>/run.h5), not run twice, unless the study's compressions
    stop after their peak (the case run goes on to final_strain: its cost would not compare)."""
    c, p = fidelity_point(control, factor)
    if c == "base" and int(seed) == profile_seed(profile) and not study_post_peak(profile):
        return run_file(profile, str(FIDELITY["case"]))
    return f"{RESULTS}/{profile}/fidelity/{c}/{p}/seed{seed}/run.h5"


def fidelity_runs(wildcards):
    """Run files of the study, each once (in the order of fidelity_settings)."""
    seen = []
    for c, f, s in fidelity_settings(wildcards.profile):
        path = fidelity_run_path(wildcards.profile, c, f, s)
        if path not in seen:
            seen.append(path)
    return seen


def fidelity_rows(wildcards):
    """What each row of the study table is: control, factor, seed and its run file."""
    return [
        {"control": c, "factor": f, "seed": s,
         "run": fidelity_run_path(wildcards.profile, c, f, s),
         "reference": float(study_controls(wildcards.profile)[c].get("reference", 1.0)),
         "label": study_controls(wildcards.profile)[c].get("label", c)}
        for c, f, s in fidelity_settings(wildcards.profile)
    ]


def fidelity_case(wildcards):
    return CASES[str(FIDELITY["case"])]


def fidelity_sets(wildcards):
    return [(["seed"], int(wildcards.seed))] + study_stop_sets(wildcards.profile)


def fidelity_state(wildcards):
    """The saved state a setting continues: the fill or compaction of its seed that the
    control's keys leave alone (state_chain)."""
    paths = ([] if wildcards.control == "base"
             else study_controls(wildcards.profile)[wildcards.control]["keys"])
    return state_chain(wildcards.profile, str(FIDELITY["case"]), int(wildcards.seed), paths)[-1:]


def fidelity_scales(wildcards):
    if wildcards.control == "base":
        return []
    c = study_controls(wildcards.profile)[wildcards.control]
    keys = c["keys"]
    powers = c.get("powers", [1] * len(keys))
    integer = c.get("integer", [False] * len(keys))
    return [{"path": list(k), "factor": float(wildcards.point), "power": float(pw),
             "integer": bool(it)} for k, pw, it in zip(keys, powers, integer)]


# ---- ablation of a fidelity control ------------------------------------------------------------

ABLATION = config.get("ablation", {}) or {}
ABLATION_VARIANTS = ABLATION.get("variants", {}) or {}
if "variants_in_study" in ABLATION:
    for _v in ABLATION["variants_in_study"]:
        if _v not in ABLATION_VARIANTS:
            raise ValueError(f"ablation.variants_in_study names {_v!r}, which `variants` does not "
                             f"define; defined: {sorted(ABLATION_VARIANTS)}")
    ABLATION_VARIANTS = {v: ABLATION_VARIANTS[v] for v in ABLATION["variants_in_study"]}
ABLATION_SEEDS = [int(s) for s in ABLATION.get("seeds", [1])]
if ABLATION_VARIANTS:
    _all_controls = (config.get("fidelity", {}) or {}).get("controls", {}) or {}
    if ABLATION.get("control") not in _all_controls:
        raise ValueError(f"ablation.control {ABLATION.get('control')!r} is not a fidelity control; "
                         f"defined: {sorted(_all_controls)}")
    if not ABLATION.get("factors"):
        raise ValueError("ablation needs `factors` (of the control's setting)")
    for _name, _v in ABLATION_VARIANTS.items():
        if not isinstance(_v, dict):
            raise ValueError(f"ablation variant {_name!r} must map dotted scene key paths to values")


def ablation_control():
    return config["fidelity"]["controls"][ABLATION["control"]]


def ablation_paths(variant):
    """The key paths a variant changes, as lists ([stages, <type>, key] for a stage key)."""
    return [k.split(".") for k in ABLATION_VARIANTS[variant]]


def ablation_run_path(profile, variant, factor, seed):
    """A variant's run at a factor; the variant without changes is the accuracy-cost study's own
    run of the control at that factor (fidelity_run_path), not run twice."""
    if not ABLATION_VARIANTS[variant]:
        return fidelity_run_path(profile, ABLATION["control"], factor, seed)
    return f"{RESULTS}/{profile}/ablation/{variant}/{point_name(factor)}/seed{seed}/run.h5"


def ablation_settings():
    return [(v, float(f), s) for v in ABLATION_VARIANTS for f in ABLATION["factors"]
            for s in ABLATION_SEEDS]


def ablation_runs(wildcards):
    seen = []
    for v, f, s in ablation_settings():
        path = ablation_run_path(wildcards.profile, v, f, s)
        if path not in seen:
            seen.append(path)
    return seen


def ablation_rows(wildcards):
    return [{"variant": v, "factor": f, "seed": s,
             "run": ablation_run_path(wildcards.profile, v, f, s),
             "changes": {k: val for k, val in ABLATION_VARIANTS[v].items()}}
            for v, f, s in ablation_settings()]


def ablation_sets(wildcards):
    return [(["seed"], int(wildcards.seed))] + study_stop_sets(wildcards.profile) + [
        (k.split("."), val) for k, val in ABLATION_VARIANTS[wildcards.variant].items()]


def ablation_scales(wildcards):
    c = ablation_control()
    keys = c["keys"]
    powers = c.get("powers", [1] * len(keys))
    integer = c.get("integer", [False] * len(keys))
    return [{"path": list(k), "factor": float(wildcards.point), "power": float(pw),
             "integer": bool(it)} for k, pw, it in zip(keys, powers, integer)]


def ablation_state(wildcards):
    """The saved state a variant's run continues (state_chain of the control's and the
    variant's keys): none when either touches the fill."""
    paths = [list(k) for k in ablation_control()["keys"]] + ablation_paths(wildcards.variant)
    return state_chain(wildcards.profile, str(FIDELITY["case"]), int(wildcards.seed), paths)[-1:]
