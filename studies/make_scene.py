"""Writes the scene file of one (profile, case) run from studies/config.yaml.

As a Snakemake script it takes the config slices from snakemake.params; from the command line:
    /usr/bin/python3 studies/make_scene.py PROFILE CASE OUT.yaml [--config studies/config.yaml]
"""
import argparse
import copy
import re
import sys

import yaml

STAGE_ORDER = ("fill", "compact", "unload", "relax", "bond", "compress", "brazilian")
# The test a run of the bonded compact ends with: one of these (the others are left out).
TESTS = ("compress", "brazilian")

# YAML 1.1 (PyYAML, hence Snakemake's config) reads 9.0e9 as a string; yaml-cpp would read it as
# a number, so the mistake would otherwise only show up as a type error deep in the solver.
_NUMBER_LIKE = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def merge(base, override, drop_null=True):
    """Recursive dict overlay; lists and scalars of `override` replace those of `base`, and a
    null (None) removes the key (with drop_null=False it is kept as null: a profile based on
    another keeps it until the scene is built)."""
    out = copy.deepcopy(base)
    for key, value in (override or {}).items():
        if value is None and drop_null:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value, drop_null)
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve_profiles(profiles):
    """The profiles with every `based_on: <profile>` resolved: that profile's settings overlaid
    with the profile's own, chains followed; a null stays null, so that building the scene
    removes the key from it (build_scene). ValueError naming the profile where it names an
    unknown profile or a chain loops."""
    out = {}

    def resolve(name, seen):
        if name in out:
            return out[name]
        own = dict(profiles[name] or {})
        parent = own.pop("based_on", None)
        if parent is not None:
            if parent not in profiles:
                raise ValueError(f"profiles.{name}.based_on: {parent!r} is not a profile; "
                                 f"profiles: {sorted(profiles)}")
            if parent in seen:
                raise ValueError(f"profiles.{name}.based_on: {parent!r} leads back to {name!r}")
            own = merge(resolve(parent, seen | {name}), own, drop_null=False)
        out[name] = own
        return own

    for name in profiles:
        resolve(name, {name})
    return out


def check_numbers(node, where="scene"):
    if isinstance(node, dict):
        for key, value in node.items():
            check_numbers(value, f"{where}.{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            check_numbers(value, f"{where}[{i}]")
    elif isinstance(node, str) and _NUMBER_LIKE.match(node):
        raise ValueError(
            f"{where} = {node!r} was read as a string: YAML 1.1 needs a sign in the exponent "
            f"(write e.g. 9.0e+9)"
        )


# The stages a saved compaction state covers: everything before the bonds are made.
PREFIX_STAGES = ("fill", "compact", "unload", "relax")


def first_stage_touched(path):
    """Index in STAGE_ORDER of the first stage a change of the scene key at `path` alters:
    [stages, <type>, key] its stage, [bonds, ...] the bond stage, any other key (the particles,
    the physics, the seed, the time step ...) the fill. A run with such a change can continue a
    saved state of the stages before it (the solver checks that the state fits)."""
    path = list(path)
    if path and path[0] == "stages" and len(path) == 3 and path[1] in STAGE_ORDER:
        return STAGE_ORDER.index(path[1])
    if path and path[0] == "bonds":
        return STAGE_ORDER.index("bond")
    return 0


def _parent(scene, path, create):
    """The mapping that holds path[-1]. [stages, <type>, key] names a key of the stage of that
    type in the scene's stage list (every stage of that type)."""
    path = list(path)
    if path and path[0] == "stages":
        if len(path) != 3:
            raise ValueError(f"stage key path {path} must be [stages, <stage type>, <key>]")
        found = [st for st in scene.get("stages", []) if st.get("type") == path[1]]
        if not found:
            types = [st.get("type") for st in scene.get("stages", [])]
            raise ValueError(f"key path {path}: the scene has no {path[1]!r} stage (stages: {types})")
        return found
    node = scene
    for key in path[:-1]:
        if create:
            node = node.setdefault(key, {})
        elif not isinstance(node, dict) or key not in node:
            raise ValueError(f"key path {path}: {key!r} is not set in the scene")
        else:
            node = node[key]
    return [node]


def get_key(scene, path):
    """The value at key path `path` ([stages, <type>, key]: of the first stage of that type);
    ValueError naming the path if the scene does not set it."""
    node = _parent(scene, path, create=False)[0]
    key = list(path)[-1]
    if not isinstance(node, dict) or key not in node:
        raise ValueError(f"key path {list(path)}: {key!r} is not set in the scene")
    return node[key]


def set_key(scene, path, value):
    """scene[path[0]][path[1]]... = value, creating sections as needed; None removes the key."""
    for node in _parent(scene, path, create=True):
        if value is None:
            node.pop(list(path)[-1], None)
        else:
            node[list(path)[-1]] = value


def stage_step_default(scene, path):
    """What a stage's time_step_fraction is when the stage leaves it out: the scene's
    time_step.fraction, as the solver reads it (None for any other key, or without one). The
    scene's setting of a study (summarise_fidelity) reads it so too."""
    path = list(path)
    if len(path) == 3 and path[0] == "stages" and path[2] == "time_step_fraction":
        return (scene.get("time_step") or {}).get("fraction")
    return None


def scale_key(scene, path, factor, power=1, integer=False):
    """Multiplies the value at path by factor**power (rounded if integer): a fidelity control
    relative to the profile's own setting."""
    for node in _parent(scene, path, create=False):
        key = list(path)[-1]
        if key not in node and stage_step_default(scene, path) is not None:
            node[key] = stage_step_default(scene, path)
        if key not in node:
            raise ValueError(f"key path {list(path)}: {key!r} is not set in the scene, so it "
                             f"cannot be scaled; set it in the config's scene or profile")
        value = float(node[key]) * float(factor) ** float(power)
        node[key] = int(round(value)) if integer else value


def build_scene(base, profile, case, prefix=False, sets=(), scales=(), test="compress"):
    """base: {'scene', 'stages'} of the config; profile: one entry of `profiles`;
    case: one row of `cases` (target_packing, optionally its own scene/stages overlays).
    prefix: only the stages before bonding, without bonds (a run whose end state the points of a
    sweep continue), or the name of the last stage to keep ("fill": the shared fill);
    sets: (key path, value) pairs applied last (a sweep point); scales: dicts {path, factor,
    power (1), integer (false)} applied after them (a fidelity setting); test: the stage of TESTS
    the run ends with (unconfined compression, or diametral compression: the Brazilian test)."""
    scene = merge(merge(base["scene"], profile.get("scene")), case.get("scene"))
    stage_settings = merge(merge(base["stages"], profile.get("stages")), case.get("stages"))
    unknown = set(stage_settings) - set(STAGE_ORDER)
    if unknown:
        raise ValueError(f"unknown stage(s) {sorted(unknown)}; known: {list(STAGE_ORDER)}")
    if test not in TESTS:
        raise ValueError(f"test {test!r} is not one of {list(TESTS)}")
    stage_settings["compact"]["target_packing"] = case["target_packing"]
    if isinstance(prefix, str):
        if prefix not in STAGE_ORDER:
            raise ValueError(f"prefix {prefix!r} is not a stage; stages: {list(STAGE_ORDER)}")
        order = STAGE_ORDER[: STAGE_ORDER.index(prefix) + 1]
    else:
        order = PREFIX_STAGES if prefix else STAGE_ORDER
    order = [name for name in order if name not in TESTS or name == test]
    scene["stages"] = [
        {"type": name, **(stage_settings[name] or {})}
        for name in order
        if name in stage_settings
    ]
    if prefix and "bond" not in order:
        scene.pop("bonds", None)
    for path, value in sets:
        set_key(scene, list(path), value)
    for sc in scales:
        scale_key(scene, sc["path"], sc["factor"], sc.get("power", 1), sc.get("integer", False))
    check_numbers(scene)
    return scene


def write_scene(scene, path, header):
    with open(path, "w") as f:
        f.write(f"# {header}\n")
        yaml.safe_dump(scene, f, sort_keys=False, default_flow_style=False)


def from_config(config, profile_name, case_id):
    profiles = resolve_profiles(config["profiles"])
    cases = {str(k): v for k, v in config["cases"].items()}
    if profile_name not in profiles:
        raise ValueError(f"unknown profile {profile_name!r}; defined: {sorted(profiles)}")
    if str(case_id) not in cases:
        raise ValueError(f"unknown case {case_id!r}; defined: {sorted(cases)}")
    base = {"scene": config["scene"], "stages": config["stages"]}
    return build_scene(base, profiles[profile_name], cases[str(case_id)])


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("profile")
    parser.add_argument("case")
    parser.add_argument("out")
    parser.add_argument("--config", default="studies/config.yaml")
    args = parser.parse_args(argv)
    with open(args.config) as f:
        config = yaml.safe_load(f)
    scene = from_config(config, args.profile, args.case)
    write_scene(scene, args.out, f"generated by make_scene.py: profile {args.profile}, case {args.case}")


def run_from_snakemake(sm):
    with open(sm.log[0], "w") as log:
        try:
            scene = build_scene(
                sm.params.base,
                sm.params.profile,
                sm.params.case,
                prefix=getattr(sm.params, "prefix", False),
                sets=getattr(sm.params, "sets", ()),
                scales=getattr(sm.params, "scales", ()),
                test=getattr(sm.params, "test", "compress"),
            )
        except Exception as e:
            log.write(f"{type(e).__name__}: {e}\n")
            raise
        header = f"generated from studies/config.yaml: {getattr(sm.params, 'what', 'a case')}"
        write_scene(scene, sm.output.scene, header)
        log.write(f"wrote {sm.output.scene}\n")


if "snakemake" in globals():
    run_from_snakemake(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
elif __name__ == "__main__":
    main(sys.argv[1:])
