"""Do the labels mean something? Stored positives and negatives executed through the trial protocol: a suite per
dataset with the ``dataset`` contact generator, which replays the stored set for the view each trial observes."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from egbench.dataset.shards import read_index, read_manifest
from egbench.errors import ConfigError

KINDS = ("positive", "negative", "reachable_negative")


def validation_suite(directory: Path, samples: int, grippers: list[str] | None = None) -> dict[str, Any]:
    """A suite (as data) that runs up to ``samples`` stored positives and as many negatives per gripper.

    Views are taken in index order, objects round-robin so the sample spans objects; a trial's seed is the view's
    (dataset seed, object set, object, trial index = view index), so it observes the stored view.
    """
    directory = Path(directory).resolve()
    manifest = read_manifest(directory)
    spec = manifest["spec"]
    entries = [e for e in read_index(directory) if e["counts"].get("positives", 0) > 0]
    if grippers:
        entries = [e for e in entries if e["gripper"] in grippers]
    if not entries:
        raise ConfigError(f"{directory}: no stored view with a positive set for these grippers")
    chosen: dict[str, list[dict[str, Any]]] = {}
    for gripper in dict.fromkeys(e["gripper"] for e in entries):
        mine = [e for e in entries if e["gripper"] == gripper]
        by_object: dict[tuple[str, str], list[dict[str, Any]]] = {}
        for e in mine:
            by_object.setdefault((e["object_set"], e["object_name"]), []).append(e)
        picked: list[dict[str, Any]] = []
        while len(picked) < samples and any(by_object.values()):
            for views in by_object.values():
                if views and len(picked) < samples:
                    picked.append(views.pop(0))
        chosen[gripper] = picked
    # One trial per (gripper, object, view): trials_per_object covers the views, objects listed by name; views of
    # an object that were not picked run with a generator that finds no stored view and end generator_empty.
    views_needed = 1 + max(e["view"] for picked in chosen.values() for e in picked)
    set_refs: dict[str, dict[str, Any]] = {}
    for picked in chosen.values():
        for e in picked:
            ref = set_refs.setdefault(e["object_set"], {"name": e["object_set"], "include": []})
            if e["object_name"] not in ref["include"]:
                ref["include"].append(e["object_name"])
    options = {s["name"]: s.get("options", {}) for split in spec["splits"].values() for s in split["object_sets"]}
    for name, ref in set_refs.items():
        ref["options"] = options.get(name, {})
    gripper_refs = [g for g in spec["grippers"] if g["name"] in chosen]
    return {
        "name": f"validate-{spec['name']}",
        "seed": spec["seed"],
        "simulators": [spec["simulator"]],
        "grippers": gripper_refs,
        "generators": [
            {"name": "dataset", "options": {"directory": str(directory), "kind": kind, "pick": 0}} for kind in KINDS
        ],
        "ik_solvers": ["analytic"],
        "object_sets": list(set_refs.values()),
        "trials_per_object": views_needed,
        "protocol": spec["protocol"],
        "overrides": spec["overrides"],
    }


@dataclasses.dataclass
class ValidationRates:
    rows: list[dict[str, Any]]  # per gripper and kind: executed, lifted, rate, failures
    out_dir: Path


def run_validation(
    directory: Path, samples: int, out_dir: Path, grippers: list[str] | None = None, workers: int = 1
) -> ValidationRates:
    import yaml

    from egbench.registry import Registry
    from egbench.runner import run_suite
    from egbench.store import ResultStore
    from egbench.suite import load_suite

    data = validation_suite(directory, samples, grippers)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    suite_path = out_dir / "suite.yaml"
    suite_path.write_text(yaml.safe_dump(data, sort_keys=False))
    run_suite(load_suite(suite_path), out_dir, Registry.default(), workers=workers, record=False)
    store = ResultStore(out_dir, create=False)
    try:
        rows = list(store.rows())
        specs = {r["trial_id"]: store.spec(r["trial_id"]) for r in rows}
    finally:
        store.close()
    return ValidationRates(summarise_validation(rows, specs), out_dir)


def summarise_validation(rows: list[dict[str, Any]], specs: dict[str, Any]) -> list[dict[str, Any]]:
    """Lift rates per gripper and kind over the trials that executed a stored set (views without one excluded)."""
    groups: dict[tuple[str, str], dict[str, Any]] = {}
    for row in rows:
        spec = specs[row["trial_id"]]
        if row["failure"] == "generator_empty":
            continue  # no stored set of this kind for that view (or a view that was not sampled)
        kind = spec.plugin_options["generator"]["kind"]
        g = groups.setdefault((spec.gripper, kind), {"gripper": spec.gripper, "kind": kind, "trials": 0, "lifted": 0})
        g["trials"] += 1
        g["lifted"] += int(bool(row["success"]))
        failure = row["failure"] or "success"
        g.setdefault("outcomes", {})[failure] = g.get("outcomes", {}).get(failure, 0) + 1
    for g in groups.values():
        g["rate"] = g["lifted"] / max(1, g["trials"])
    return [groups[k] for k in sorted(groups)]


def render_validation(rates: ValidationRates):
    from rich.table import Table

    table = Table(title=f"stored sets executed in the trial protocol ({rates.out_dir})")
    for col in ("gripper", "kind", "trials", "lifted", "lift rate", "outcomes"):
        table.add_column(col)
    for r in rates.rows:
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(r.get("outcomes", {}).items()))
        table.add_row(r["gripper"], r["kind"], str(r["trials"]), str(r["lifted"]), f"{r['rate']:.0%}", outcomes)
    return table
