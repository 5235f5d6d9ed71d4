"""Backends side by side: success per configuration and simulator, the physics settings each result recorded, and
how often the same trial (same seed: same object, pose, camera) ended the same way on two backends. With
``by="protocol"`` the columns are trial protocols instead (a list ``protocol:`` executes one plan under each, so the
pairing is the same plan judged two ways); with ``by="generator"`` or ``by="ik_solver"`` the contact generators or IK
solvers a suite lists (each with its options), the same trials planned by each.

Every pair of columns is also tested for a difference: of the paired trials that ended differently, how many only
the one and only the other lifted, and the exact two-sided McNemar p-value of that split (a binomial test on the
discordant pairs), so that "B won 9 and lost 7 of the same trials" reads as the noise it is."""

from __future__ import annotations

import collections
import dataclasses
import itertools
import json
from collections.abc import Iterable
from typing import Any

CONFIGURATION = ("gripper", "arm", "generator", "ik_solver")
TRIAL = ("suite", "gripper", "arm", "generator", "ik_solver", "object_set", "object_name", "trial_index")
BY = ("simulator", "protocol", "generator", "ik_solver")  # what the columns can be
_COLUMN_NAME = {"simulator": "backend", "protocol": "protocol", "generator": "generator", "ik_solver": "IK solver"}
# Per-result backend fields that are bookkeeping, not physics.
_NOT_SETTINGS = {"backend", "object_friction"}


@dataclasses.dataclass
class BackendComparison:
    simulators: list[str]  # column labels: the simulator's name, ``name@hash`` where it ran with several options
    success: dict[tuple[str, ...], dict[str, tuple[int, int]]]  # configuration → simulator → (successes, trials)
    settings: dict[str, dict[str, Any]]  # simulator → physics settings (values seen; several joined by " | ")
    failures: dict[str, collections.Counter]  # simulator → failure reason counts (errors included, by their type)
    errors: dict[str, int] = dataclasses.field(default_factory=dict)  # simulator → trials that ended in an error
    configs: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)  # config hash → what it holds
    by: str = "simulator"  # what the columns are: simulators (backends) or protocols
    protocol_column: bool = False  # not by protocol, of a store holding several protocols: rows named by protocol too
    # (column a, column b, protocol) → (same outcome, paired, only a lifted, only b lifted), split by protocol where
    # the store holds several (protocol None otherwise): a protocol list executes one plan under each protocol, so
    # the pairs of two protocols are not independent samples and are tested apart
    paired: dict[tuple[str, str, str | None], tuple[int, int, int, int]] = dataclasses.field(default_factory=dict)
    columns: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)  # name@hash column → its options

    @property
    def agreement(self) -> dict[tuple[str, str], tuple[int, int]]:
        """(column a, column b) → (same outcome, paired trials), over every protocol's pairs."""
        pooled: dict[tuple[str, str], tuple[int, int]] = {}
        for (a, b, _), (same, n, _, _) in self.paired.items():
            before = pooled.get((a, b), (0, 0))
            pooled[(a, b)] = (before[0] + same, before[1] + n)
        return pooled

    @property
    def names(self) -> tuple[str, ...]:
        """The plugin names (and the protocol's) a row of the success table is keyed by."""
        names = CONFIGURATION if self.by == "simulator" else _row_names(self.by)
        return (*names, "protocol") if self.protocol_column else names

    @property
    def mixed(self) -> bool:
        """Whether one name combination appears in several configurations (the key's last part tells them apart)."""
        names = [key[:-1] for key in self.success]
        return len(names) != len(set(names))

    def notes(self, hidden: int = 0) -> list[str]:
        from egbench.results.report import differences

        lines = []
        by_names: dict[tuple[str, ...], list[str]] = collections.defaultdict(list)
        for key in self.success:
            by_names[key[:-1]].append(key[-1])
        for names, hashes in by_names.items():
            if len(hashes) > 1:
                lines.append(
                    f"mixed configurations: {' × '.join(names)} in {len(hashes)} configurations "
                    f"({', '.join(hashes)}); they differ in {differences([self.configs[h] for h in hashes])}"
                )
        for column, differing in _column_differences(self.columns).items():
            lines.append(f"{column}: {differing}")
        if hidden:
            lines.append(
                f"{hidden} stored trials of configurations the last run did not have are not shown (--all shows them)"
            )
        return lines


def protocol_name(spec: dict[str, Any]) -> str:
    return str(spec.get("protocol", {}).get("name", "efficientgrasp-v1"))


def _row_names(by: str) -> tuple[str, ...]:
    """What names a success row when the columns are ``by`` (not simulator): the simulator and the other plugins."""
    return ("simulator", *(name for name in CONFIGURATION if name != by))


def _column_differences(columns: dict[str, dict[str, Any]]) -> dict[str, str]:
    """Per ``name@hash`` column, the options in which it differs from the other columns of its name (``-``: not
    set), e.g. ``rank=epsilon``: what tells two variants of one plugin or protocol apart."""
    from egbench.results.report import flatten

    by_name: dict[str, list[str]] = collections.defaultdict(list)
    for column in columns:
        by_name[column.split("@")[0]].append(column)
    out = {}
    for group in by_name.values():
        flats = {column: flatten(columns[column]) for column in group}
        keys = sorted({k for f in flats.values() for k in f if len({g.get(k, "-") for g in flats.values()}) > 1})
        for column in group:
            out[column] = ", ".join(f"{k}={flats[column].get(k, '-')}" for k in keys) or "(no difference)"
    return out


def mcnemar_p(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value: the binomial test at 1/2 of the discordant pairs (1 when there are none)."""
    if only_a + only_b == 0:
        return 1.0
    from scipy.stats import binomtest

    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


def compare_backends(rows: Iterable[dict[str, Any]], by: str = "simulator") -> BackendComparison:
    """Success per configuration and simulator (``by="protocol"``, ``"generator"``, ``"ik_solver"``: per
    configuration, simulator included, and protocol, generator or IK solver). The success rates count trials with an
    outcome, as ``egbench results`` does; trials that ended in an error are counted apart."""
    from egbench.results.report import config_hash, configuration, is_error

    if by not in BY:
        raise ValueError(f"compare by {by!r}: one of {', '.join(BY)}")
    rows = list(rows)
    specs = [json.loads(r["spec_json"]) for r in rows]

    def column_options(spec: dict[str, Any]) -> Any:
        if by == "protocol":
            return spec.get("protocol", {})
        return spec.get("plugin_options", {}).get(by, {})

    def column(r: dict[str, Any], spec: dict[str, Any]) -> tuple[str, str]:
        name = protocol_name(spec) if by == "protocol" else r[by]
        return name, config_hash(column_options(spec))

    sim_options = collections.defaultdict(set)
    for r, spec in zip(rows, specs, strict=True):
        name, variant = column(r, spec)
        sim_options[name].add(variant)

    def label(r: dict[str, Any], spec: dict[str, Any]) -> str:
        name, variant = column(r, spec)
        return name if len(sim_options[name]) == 1 else f"{name}@{variant[:6]}"

    def config_of(spec: dict[str, Any]) -> dict[str, Any]:
        if by == "simulator":
            return configuration(spec, simulator=False)
        config = configuration(spec)
        config.pop(by)
        return config

    keys = CONFIGURATION if by == "simulator" else _row_names(by)
    protocol_column = by != "protocol" and len({protocol_name(spec) for spec in specs}) > 1

    def row_key(r: dict[str, Any], spec: dict[str, Any]) -> tuple[str, ...]:
        return (*(r[k] for k in keys), *([protocol_name(spec)] if protocol_column else []))

    # a trial is the same sample in every column: its coordinates but the column's own (the seed derives from the
    # suite's seed, the object and the trial index alone, so each generator or IK solver sees the same placement)
    trial = TRIAL if by == "simulator" else ("simulator", *(k for k in TRIAL if k != by))
    columns: dict[str, dict[str, Any]] = {}

    success: dict[tuple[str, ...], dict[str, list[int]]] = collections.defaultdict(
        lambda: collections.defaultdict(lambda: [0, 0])
    )
    seen_settings: dict[str, dict[str, set[str]]] = collections.defaultdict(lambda: collections.defaultdict(set))
    outcome: dict[tuple, dict[str, bool]] = collections.defaultdict(dict)
    protocol_of: dict[tuple, str | None] = {}
    failures: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    errors: dict[str, int] = collections.Counter()
    configs: dict[str, dict[str, Any]] = {}
    labels = set()
    for r, spec in zip(rows, specs, strict=True):
        sim = label(r, spec)
        labels.add(sim)
        if "@" in sim and by != "simulator":
            columns[sim] = column_options(spec)
        config = config_of(spec)
        digest = config_hash(config)
        configs[digest] = config
        if r["failure"]:
            failures[sim][r["failure"]] += 1
        if is_error(r["failure"]):
            errors[sim] += 1
            continue
        cell = success[(*row_key(r, spec), digest)][sim]
        cell[0] += int(r["success"])
        cell[1] += 1
        backend = json.loads(r["payload_json"]).get("backend", {})
        for key, value in backend.items():
            if key not in _NOT_SETTINGS:
                seen_settings[sim][key].add(str(value))
        key = (*(r[k] for k in trial), digest)
        outcome[key][sim] = bool(r["success"])
        protocol_of[key] = protocol_name(spec) if protocol_column else None
    simulators = sorted(labels)
    paired = {}
    for a, b in itertools.combinations(simulators, 2):
        both = {key: o for key, o in outcome.items() if a in o and b in o}
        for protocol in sorted({protocol_of[key] for key in both}, key=str):
            group = [o for key, o in both.items() if protocol_of[key] == protocol]
            only_a, only_b = sum(o[a] and not o[b] for o in group), sum(o[b] and not o[a] for o in group)
            paired[(a, b, protocol)] = (sum(o[a] == o[b] for o in group), len(group), only_a, only_b)
    return BackendComparison(
        simulators=simulators,
        success={key: {sim: (s, n) for sim, (s, n) in cells.items()} for key, cells in sorted(success.items())},
        settings={
            sim: {k: " | ".join(sorted(v)) for k, v in sorted(fields.items())} for sim, fields in seen_settings.items()
        },
        failures=dict(failures),
        errors=dict(errors),
        configs=configs,
        by=by,
        protocol_column=protocol_column,
        paired=paired,
        columns=dict(sorted(columns.items())),
    )


def _rate(cell: tuple[int, int] | None) -> str:
    if cell is None or not cell[1]:
        return "-"
    successes, trials = cell
    return f"{100 * successes / trials:.0f}% ({successes}/{trials})"


def _totals(c: BackendComparison) -> dict[str, tuple[int, int]]:
    totals = {sim: [0, 0] for sim in c.simulators}
    for cells in c.success.values():
        for sim, (s, n) in cells.items():
            totals[sim][0] += s
            totals[sim][1] += n
    return {sim: (s, n) for sim, (s, n) in totals.items()}


def success_rows(c: BackendComparison) -> tuple[list[str], list[list[str]]]:
    names = [*c.names, "config"] if c.mixed else list(c.names)
    header = [*names, *c.simulators]
    rows = [[*key[: len(names)], *(_rate(cells.get(sim)) for sim in c.simulators)] for key, cells in c.success.items()]
    totals = _totals(c)
    rows.append(["all", *[""] * (len(names) - 1), *(_rate(totals.get(sim)) for sim in c.simulators)])
    if c.errors:
        rows.append(["errors", *[""] * (len(names) - 1), *(str(c.errors.get(sim, 0)) for sim in c.simulators)])
    return header, rows


def settings_rows(c: BackendComparison) -> tuple[list[str], list[list[str]]]:
    keys = sorted({k for fields in c.settings.values() for k in fields})
    rows = [[k, *(c.settings.get(sim, {}).get(k, "-") for sim in c.simulators)] for k in keys]
    return ["setting", *c.simulators], rows


def agreement_rows(c: BackendComparison) -> tuple[list[str], list[list[str]]]:
    rows = []
    for (a, b, protocol), (same, n, only_a, only_b) in c.paired.items():
        rate = "-" if not n else f"{100 * same / n:.0f}%"
        split = [str(protocol)] if c.protocol_column else []
        rows.append([a, b, *split, str(n), rate, str(only_a), str(only_b), f"{mcnemar_p(only_a, only_b):.2g}"])
    what = _COLUMN_NAME[c.by]
    split = ["protocol"] if c.protocol_column else []
    header = [what, what, *split, "paired trials", "same outcome", "only the first lifted", "only the second", "p"]
    return header, rows


def failure_table_rows(c: BackendComparison) -> tuple[list[str], list[list[str]]]:
    reasons = sorted({k for counts in c.failures.values() for k in counts})
    return ["failure", *c.simulators], [
        [reason, *(str(c.failures.get(sim, {}).get(reason, 0)) for sim in c.simulators)] for reason in reasons
    ]


SECTIONS = (
    ("success rate per backend", success_rows),
    ("failures per backend", failure_table_rows),
    ("same trial, same outcome", agreement_rows),
    ("physics settings recorded with the results", settings_rows),
)


def _sections(c: BackendComparison):
    if c.by == "simulator":
        return SECTIONS
    what = _COLUMN_NAME[c.by]
    return (
        (f"success rate per {what}", success_rows),
        (f"failures per {what}", failure_table_rows),
        ("same plan, same outcome" if c.by == "protocol" else "same trial, same outcome", agreement_rows),
    )


def to_markdown(c: BackendComparison) -> str:
    parts = []
    for title, make in _sections(c):
        header, rows = make(c)
        lines = [f"**{title}**", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


def render_tables(c: BackendComparison) -> list:
    from rich.table import Table

    tables = []
    for title, make in _sections(c):
        header, rows = make(c)
        table = Table(title=title)
        for col in header:
            table.add_column(col)
        for row in rows:
            table.add_row(*row)
        tables.append(table)
    return tables
