"""Do the labels mean something? Stored positives and negatives executed through the trial protocol: a suite per
dataset with the ``dataset`` contact generator, which replays the stored set for the view each trial observes."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from egbench.dataset.shards import read_index, read_manifest
from egbench.errors import ConfigError

KINDS = ("positive", "negative", "reachable_negative")


def sample_views(directory: Path, samples: int, grippers: list[str] | None = None) -> dict[str, list[dict[str, Any]]]:
    """Up to ``samples`` views with a stored positive per gripper, objects round-robin so the sample spans them."""
    entries = [e for e in read_index(directory) if e["counts"].get("positives", 0) > 0]
    if grippers:
        entries = [e for e in entries if e["gripper"] in grippers]
    if not entries:
        raise ConfigError(f"{directory}: no stored view with a positive set for these grippers")
    chosen: dict[str, list[dict[str, Any]]] = {}
    for gripper in dict.fromkeys(e["gripper"] for e in entries):
        by_object: dict[tuple[str, str], list[dict[str, Any]]] = {}
        for e in entries:
            if e["gripper"] == gripper:
                by_object.setdefault((e["object_set"], e["object_name"]), []).append(e)
        picked: list[dict[str, Any]] = []
        while len(picked) < samples and any(by_object.values()):
            for views in by_object.values():
                if views and len(picked) < samples:
                    picked.append(views.pop(0))
        chosen[gripper] = picked
    return chosen


def planner_ik_solvers(registry: Any) -> list[str]:
    """The registered IK solvers that take the labels' planner settings (their options are ``PlanSettings``)."""
    from egbench.grasp.planning import PlanSettings

    def takes_plan_settings(name: str) -> bool:
        try:
            return issubclass(getattr(registry.get("ik_solvers", name), "Config", object), PlanSettings)
        except Exception:  # a plugin that does not load (`egbench plugins` says why) is not one to offer
            return False

    return [name for name in registry.names("ik_solvers") if takes_plan_settings(name)]


def validation_suite(
    directory: Path, gripper: str, views: list[dict[str, Any]], ik_solver: str = "analytic", ik_only: bool = False
) -> dict[str, Any]:
    """A suite (as data) that executes the first stored positive, negative and reachable negative of each view,
    through ``ik_solver`` given the planner settings the labels accepted with; ``ik_only``: without the labels'
    own workspace rows competing (``rigid_candidates`` off), so the solver's solutions alone are executed.

    A trial's seed is the view's (dataset seed, object set, object, trial index = view index), so it observes the
    stored view; trials_per_object covers the highest view index, and trials of views outside the sample are left
    out of the rates.
    """
    directory = Path(directory).resolve()
    spec = read_manifest(directory)["spec"]
    options = {s["name"]: s.get("options", {}) for split in spec["splits"].values() for s in split["object_sets"]}
    # A dataset spec's relative paths are the working folder's; the suite written here resolves against its own
    # folder, so they go in absolute.
    from egbench.config.suite import absolute_paths
    from egbench.registry import Registry

    registry = Registry.default()
    options = {
        name: absolute_paths(getattr(registry.get("object_sets", name), "Config", None), value, Path.cwd())
        for name, value in options.items()
    }
    set_refs: dict[str, dict[str, Any]] = {}
    for e in views:
        ref = set_refs.setdefault(
            e["object_set"], {"name": e["object_set"], "include": [], "options": options.get(e["object_set"], {})}
        )
        if e["object_name"] not in ref["include"]:
            ref["include"].append(e["object_name"])
    plan = dict(spec.get("labels", {}).get("plan", {}))
    if ik_only:
        plan["rigid_candidates"] = False
    return {
        "name": f"validate-{spec['name']}-{gripper}",
        "seed": spec["seed"],
        "simulators": [spec["simulator"]],
        "grippers": [g for g in spec["grippers"] if g["name"] == gripper],
        "generators": [
            {"name": "dataset", "options": {"directory": str(directory), "kind": kind, "pick": 0}} for kind in KINDS
        ],
        # The planner settings the labels accepted with: a positive the analytic IK refuses is a labelling bug. With
        # the labels' rows competing every solver reaches what the labels call reachable; ik_only compares solvers.
        "ik_solvers": [{"name": ik_solver, "options": plan}],
        "object_sets": list(set_refs.values()),
        "trials_per_object": 1 + max(e["view"] for e in views),
        "protocol": spec["protocol"],
        "overrides": spec["overrides"],
    }


@dataclasses.dataclass
class ValidationRates:
    rows: list[dict[str, Any]]  # per gripper and kind: executed, lifted, rate, failures
    out_dir: Path


def run_validation(
    directory: Path,
    samples: int,
    out_dir: Path,
    grippers: list[str] | None = None,
    workers: int = 1,
    ik_solver: str = "analytic",
    ik_only: bool = False,
) -> ValidationRates:
    """Run each gripper's validation suite into ``out_dir/<gripper>`` (resumable) and collect the lift rates."""
    import yaml

    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    registry = Registry.default()
    if ik_solver not in (solvers := planner_ik_solvers(registry)):
        raise ConfigError(f"--ik {ik_solver}: one of {', '.join(solvers)} (the IK solvers that take planner settings)")
    out_dir = Path(out_dir)
    rows, specs = [], {}
    for gripper, views in sample_views(directory, samples, grippers).items():
        run_dir = out_dir / gripper
        run_dir.mkdir(parents=True, exist_ok=True)
        suite_path = run_dir / "suite.yaml"
        suite_path.write_text(
            yaml.safe_dump(validation_suite(directory, gripper, views, ik_solver, ik_only), sort_keys=False)
        )
        loaded = load_suite(suite_path)
        run_suite(loaded, run_dir, registry, workers=workers, record=False)
        this_suite = {spec.trial_id for spec in expand(loaded, registry)}  # not another solver's rows in run_dir
        store = ResultStore(run_dir, create=False)
        try:
            sampled = {(e["object_set"], e["object_name"], e["view"]) for e in views}
            for row in store.rows():
                spec = store.spec(row["trial_id"])
                if row["trial_id"] in this_suite and (spec.object_set, spec.object_name, spec.trial_index) in sampled:
                    rows.append(row)
                    specs[row["trial_id"]] = spec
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
        g["reached"] = g["trials"] - g.get("outcomes", {}).get("ik_unreachable", 0)
        g["rate_reached"] = g["lifted"] / max(1, g["reached"])
    return [groups[k] for k in sorted(groups)]


def render_validation(rates: ValidationRates):
    from rich.table import Table

    table = Table(title=f"stored sets executed in the trial protocol ({rates.out_dir})")
    for col in ("gripper", "kind", "trials", "lifted", "lift rate", "IK reached", "lift rate | reached", "outcomes"):
        table.add_column(col)
    for r in rates.rows:
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(r.get("outcomes", {}).items()))
        table.add_row(
            r["gripper"],
            r["kind"],
            str(r["trials"]),
            str(r["lifted"]),
            f"{r['rate']:.0%}",
            str(r["reached"]),
            f"{r['rate_reached']:.0%}",
            outcomes,
        )
    return table
