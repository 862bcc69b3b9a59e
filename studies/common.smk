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
