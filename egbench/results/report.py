"""Summaries of a results store: one row per configuration — simulator × gripper × arm × generator × IK solver,
and within those names the full configuration (protocol settings, plugin options, gripper and arm folder hashes).
Trials of two configurations never add up; trials that ended in an error are counted apart from those with an
outcome, which alone make the success rate (as in ``egbench compare``)."""

from __future__ import annotations

import collections
import dataclasses
import hashlib
import json
import math
from collections.abc import Iterable
from typing import Any

GROUP_BY = ("simulator", "gripper", "arm", "generator", "ik_solver")
FORCE_CLOSURE_GQS = 0.75  # the paper: executed contact sets with GQS above it are expected in force closure
META_CONFIGURATIONS = "configurations"  # store meta: the configuration hashes of the suite last run
# store meta: "field:name" -> fingerprint of each plugin the suite last run used (egbench.results.fingerprint);
# meta "plugins" lists every plugin installed then, and each row's payload names the plugin code that made it.
META_PLUGIN_FINGERPRINTS = "plugin_fingerprints"


def configuration(spec: dict[str, Any], simulator: bool = True) -> dict[str, Any]:
    """What besides the plugin names decides a trial's outcome: the protocol, the simulator's, generator's and IK
    solver's options, the gripper's (and arm's) folder hashes. Not the objects or the seed: those are the sample."""
    options = spec.get("plugin_options", {})
    config = {"protocol": spec.get("protocol"), **{k: options.get(k) for k in ("generator", "ik_solver", "gripper")}}
    if simulator:
        config["simulator"] = options.get("simulator")
    return config


def config_hash(config: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(config, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:8]


def row_config_hash(row: dict[str, Any]) -> str:
    return config_hash(configuration(json.loads(row["spec_json"])))


def last_run_rows(rows: Iterable[dict[str, Any]], meta: dict[str, Any]) -> tuple[list[dict[str, Any]], int]:
    """The rows of the configurations of the suite last run into the store, and how many others it holds (a store
    written before this was recorded: every row)."""
    rows = list(rows)
    last = meta.get(META_CONFIGURATIONS)
    if not last:
        return rows, 0
    last = set(last)
    kept = [r for r in rows if row_config_hash(r) in last]
    return kept, len(rows) - len(kept)


def other_plugin_code(rows: Iterable[dict[str, Any]], meta: dict[str, Any]) -> int:
    """How many rows were made by plugin code other than the last run's (an interrupted or ``--limit`` rerun)."""
    last = meta.get(META_PLUGIN_FINGERPRINTS) or {}
    count = 0
    for row in rows:
        plugins = json.loads(row["payload_json"]).get("plugins") or {}
        if any(last.get(f"{field}:{fp.get('name')}", fp) != fp for field, fp in plugins.items()):
            count += 1
    return count


def is_error(failure: str | None) -> bool:
    return bool(failure) and failure.startswith("error:")


@dataclasses.dataclass
class GroupSummary:
    key: tuple[str, ...]
    trials: int  # with an outcome (errors are not trials that ran to the end)
    successes: int
    mean_gqs: float
    mean_ik_error_mm: float
    failures: dict[str, int]
    errors: dict[str, int] = dataclasses.field(default_factory=dict)
    config: str = ""
    configuration: dict[str, Any] = dataclasses.field(default_factory=dict)
    executed: int = 0  # trials whose contact set was executed (reachable): the ones with a GQS
    force_closure: int = 0  # executed sets with GQS ≥ FORCE_CLOSURE_GQS

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0

    @property
    def protocol(self) -> str:
        """The protocol preset's name (e.g. efficientgrasp-v2); part of the configuration, so of the grouping."""
        protocol = self.configuration.get("protocol") or {}
        return str(protocol.get("name", "-")) if isinstance(protocol, dict) else str(protocol)


def _mean(values: list[float]) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return sum(values) / len(values) if values else math.nan


def group_rows(
    rows: Iterable[dict[str, Any]],
) -> tuple[dict[tuple[str, ...], list[dict[str, Any]]], dict[str, dict[str, Any]]]:
    """The one grouping of rows every summary uses: key = the ``GROUP_BY`` names + the configuration hash (protocol
    and plugin options), so trials of two configurations (two protocols, say) never add up. Also each hash's
    configuration."""
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = collections.defaultdict(list)
    configs: dict[str, dict[str, Any]] = {}
    for row in rows:
        config = configuration(json.loads(row["spec_json"]))
        digest = config_hash(config)
        configs[digest] = config
        groups[(*(row[k] for k in GROUP_BY), digest)].append(row)
    return dict(sorted(groups.items())), configs


def summarise(rows: Iterable[dict[str, Any]]) -> list[GroupSummary]:
    groups, configs = group_rows(rows)
    out = []
    for key, rs in groups.items():
        done = [r for r in rs if not is_error(r["failure"])]
        executed = [r["gqs"] for r in done if r["gqs"] is not None and not math.isnan(r["gqs"])]
        out.append(
            GroupSummary(
                key=key[:-1],
                trials=len(done),
                successes=sum(r["success"] for r in done),
                mean_gqs=_mean(executed),
                executed=len(executed),
                force_closure=sum(g >= FORCE_CLOSURE_GQS for g in executed),
                mean_ik_error_mm=_mean([r["ik_error_mm"] for r in done]),
                failures=dict(collections.Counter(r["failure"] for r in done if r["failure"])),
                errors=dict(collections.Counter(r["failure"] for r in rs if is_error(r["failure"]))),
                config=key[-1],
                configuration=configs[key[-1]],
            )
        )
    # protocols by name within a configuration's names, not by their configuration hash
    return sorted(out, key=lambda s: (s.key, s.protocol, s.config))


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested settings as ``{dotted key: JSON text of its value}``."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: json.dumps(value)}


def differences(configurations: list[dict[str, Any]], limit: int = 3) -> str:
    """The settings in which configurations differ, e.g. ``protocol.hold_s (1.0, 5.0)``."""
    flats = [flatten(c) for c in configurations]
    keys = sorted({k for f in flats for k in f if len({g.get(k, "-") for g in flats}) > 1})
    parts = [f"{k} ({', '.join(sorted({str(g.get(k, '-')) for g in flats}))})" for k in keys[:limit]]
    return "; ".join(parts) + (f"; and {len(keys) - limit} more" if len(keys) > limit else "")


def several_protocols(summaries: list[GroupSummary]) -> bool:
    """Whether the table needs a protocol column (a suite run under a list of protocols)."""
    return len({s.protocol for s in summaries}) > 1


def mixed(summaries: list[GroupSummary]) -> dict[tuple[str, ...], list[GroupSummary]]:
    """Plugin-name combinations that the store holds in more than one configuration under one protocol name (two
    protocols are told apart by the protocol column, not flagged as mixed)."""
    by_names: dict[tuple[str, ...], list[GroupSummary]] = collections.defaultdict(list)
    for s in summaries:
        by_names[(*s.key, s.protocol)].append(s)
    return {names: group for names, group in by_names.items() if len(group) > 1}


def notes(summaries: list[GroupSummary], hidden: int = 0) -> list[str]:
    """What a reader must know to read the table: mixed configurations, trials of other runs not shown."""
    lines = []
    for names, group in mixed(summaries).items():
        configs = ", ".join(f"{s.config}: {s.trials + sum(s.errors.values())} stored" for s in group)
        lines.append(
            f"mixed configurations: {' × '.join(names)} in {len(group)} configurations ({configs}), told apart by "
            f"the config column; they differ in {differences([s.configuration for s in group])}"
        )
    if hidden:
        lines.append(
            f"{hidden} stored trials of configurations the last run did not have are not shown (--all shows them)"
        )
    return lines


def recording_failures(rows: Iterable[dict[str, Any]]) -> list[tuple[str, str]]:
    """(trial id, why) of every trial whose outcome is stored but whose recording could not be written."""
    out = []
    for row in rows:
        error = json.loads(row["payload_json"]).get("details", {}).get("recording_error")
        if error:
            out.append((row["trial_id"], error))
    return out


def recording_notes(failures: list[tuple[str, str]]) -> list[str]:
    """One line for trials without a recording (their outcomes stand), naming the first and why."""
    if not failures:
        return []
    trial_id, error = failures[0]
    return [
        f"{len(failures)} trials have no recording (writing it failed; their outcomes are stored): "
        f"first {trial_id}: {error}"
    ]


def _columns(summaries: list[GroupSummary]) -> list[str]:
    protocol = ["protocol"] if several_protocols(summaries) else []
    config = ["config"] if mixed(summaries) else []
    return [*GROUP_BY, *protocol, *config, "trials", "success", "mean GQS", "IK err (mm)", "failures", "errors"]


UNSUPPORTED = "unsupported_gripper"


def success_cell(s: GroupSummary) -> str:
    """The success rate; "failed (0)" where the method cannot represent the gripper at all (every trial
    ``unsupported_gripper``), as the paper shows UniGrasp on RUTH."""
    if not s.trials:
        return "-"
    if s.failures.get(UNSUPPORTED, 0) == s.trials:
        return "failed (0)"
    return f"{100 * s.success_rate:.1f}%"


def _cells(s: GroupSummary, with_config: bool, with_protocol: bool) -> list[str]:
    failures = ", ".join(f"{k} {v}" for k, v in sorted(s.failures.items())) or "-"
    errors = ", ".join(f"{k.removeprefix('error:')} {v}" for k, v in sorted(s.errors.items())) or "-"
    return [
        *s.key,
        *([s.protocol] if with_protocol else []),
        *([s.config] if with_config else []),
        str(s.trials),
        success_cell(s),
        "-" if math.isnan(s.mean_gqs) else f"{s.mean_gqs:.3f}",
        "-" if math.isnan(s.mean_ik_error_mm) else f"{s.mean_ik_error_mm:.1f}",
        failures,
        errors,
    ]


def failure_rows(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if not r["success"]]


def _table(summaries: list[GroupSummary]) -> tuple[list[str], list[list[str]]]:
    """The header and the rows that ``render_table`` and ``to_markdown`` lay out."""
    with_config, with_protocol = bool(mixed(summaries)), several_protocols(summaries)
    return _columns(summaries), [_cells(s, with_config, with_protocol) for s in summaries]


def render_table(summaries: list[GroupSummary]):
    from rich.table import Table

    table = Table(title="egbench results", show_lines=False)
    numeric = ("trials", "success", "mean GQS", "IK err (mm)")
    header, rows = _table(summaries)
    for col in header:
        table.add_column(col, justify="right" if col in numeric else "left")
    for row in rows:
        table.add_row(*row)
    return table


def to_markdown(summaries: list[GroupSummary]) -> str:
    header, rows = _table(summaries)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)
