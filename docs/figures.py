"""Rerun every command whose output the README and the docs pages quote, and rewrite the quoted blocks.

A quoted block sits between ``<!-- figures:NAME -->`` and ``<!-- /figures:NAME -->`` in ``README.md`` or a
page under ``docs/``; NAME is one of :data:`BLOCKS`, each a function that runs what it quotes and returns
the block's Markdown. Nothing in a block is typed by hand, so a figure cannot drift from what the code does.

    python docs/figures.py                 # rewrite every block (atomically, file by file)
    python docs/figures.py --check         # exit 1, naming each stale block; change nothing
    python docs/figures.py --only dynamics # only these blocks
    python docs/figures.py --only learned-ablation  # a long block (LONG_BLOCKS), which the others leave out

A block is stale when it differs from the rerun in anything but rounding noise (:data:`NOISE`: an exact
solver's sub-nanometre residuals, which change with the floating-point library, the table padding that
follows their width, and which of two coinciding links a clearance line names). Every command runs as a user would run it (``python -m pdmission …`` in the
repository root); missions that a block varies (``branch_rule: energy`` added, detours switched) are written
to a temporary folder.
"""

from __future__ import annotations

import argparse
import ast
import functools
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from statistics import mean

import yaml

from pdmission.storage.atomic import write_atomic

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"(<!-- figures:([\w-]+) -->\n)(.*?)(<!-- /figures:\2 -->)", re.S)
COLUMNS = "250"
"""The terminal width the quoted tables are printed at: wide enough for Table 12 on one line."""
KEEP_LINES = 2
"""Of each kind of listed line (``HITS``, ``SLOW``, ``FAIL``, ``STRETCHED``), the sample report keeps this many."""
TMP = Path(tempfile.mkdtemp(prefix="pdmission-figures-"))
UNSAFE = ("kyn28a-paper", "substation-20")
"""The missions that are the paper's plan as published: not safe to run, they exit 1."""
WORKERS = 2
"""Blocks computed at once, each running its commands in turn: two processes, a core each."""


def once(function: Callable) -> Callable:
    """``functools.cache`` that threads share: the first caller of a key runs it, the others wait for it."""
    results: dict[tuple, Future] = {}
    lock = threading.Lock()

    @functools.wraps(function)
    def shared(*args: object, **kwargs: object) -> object:
        key = (args, tuple(sorted(kwargs.items())))
        with lock:
            first = key not in results
            future = results.setdefault(key, Future())
        if first:
            try:
                future.set_result(function(*args, **kwargs))
            except BaseException as error:  # SystemExit too: every waiter sees why
                future.set_exception(error)
        return future.result()

    return shared


def pdmission(*args: str, expect: tuple[int, ...] | None = None) -> str:
    """``pdmission ARGS`` in the repository root, its stdout with trailing blanks stripped from each line; it must
    exit as ``expect`` says (default: 0, and 1 for the paper's unsafe plans, :data:`UNSAFE`, and their variants)."""
    expect = expect or ((1,) if any(name in arg for arg in args for name in UNSAFE) else (0,))
    env = {**os.environ, "COLUMNS": COLUMNS, "NO_COLOR": "1", "TERM": "dumb"}
    done = subprocess.run(
        [sys.executable, "-m", "pdmission", *args], cwd=ROOT, env=env, capture_output=True, text=True
    )
    if done.returncode not in expect:
        raise SystemExit(f"pdmission {' '.join(args)}: exit {done.returncode}\n{done.stderr}")
    return "\n".join(line.rstrip() for line in done.stdout.splitlines())


@once
def report(mission: str, *args: str, expect: tuple[int, ...] | None = None) -> dict:
    """The JSON report of ``pdmission run MISSION ARGS``, run once per distinct command."""
    return json.loads(pdmission("run", mission, *args, "--format", "json", expect=expect))


@once
def variant(mission: str, **changes: object) -> str:
    """A copy of ``mission`` with top-level keys changed, in a temporary folder; its path."""
    data = yaml.safe_load((ROOT / mission).read_text())
    data.update(changes)
    name = Path(mission).stem + "".join(f"-{k}-{v}" for k, v in sorted(changes.items())) + ".yaml"
    path = TMP / name
    path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    return str(path)


def energy(result: dict) -> float:
    """The Table 12 total: every method's moves, the return moves excluded."""
    return sum(m["energy_j"] for m in result["methods"])


def returns(result: dict) -> float:
    return sum(s["return_energy_j"] for s in result["summary"])


def code(text: str, language: str = "") -> str:
    """A fenced block, the text's own indentation kept (rich centres titles)."""
    body = text.strip("\n")
    return f"```{language}\n{body}\n```\n"


def kyn28a_report() -> str:
    """The sample report: the table and its summary, each kind of listed line cut to its first few."""
    lines, seen, counts = [], {}, {}
    out = pdmission("run", "missions/kyn28a.yaml").splitlines()
    for line in out:
        kind = line.split(" ", 1)[0]
        counts[kind] = counts.get(kind, 0) + 1
    for line in out:
        kind = line.split(" ", 1)[0]
        if kind in ("HITS", "SLOW", "FAIL", "STRETCHED") and counts[kind] > KEEP_LINES:
            seen[kind] = seen.get(kind, 0) + 1
            if seen[kind] <= KEEP_LINES:
                lines.append(line)
            if seen[kind] == KEEP_LINES:
                lines.append(f"… ({counts[kind]} {kind} lines in all)")
            continue
        lines.append(line)
    return code("\n".join(lines))


def free_axis() -> str:
    targets = report("missions/kyn28a-paper.yaml")["targets"]
    axis = [t["axis_error_deg"] for t in targets]
    return (
        f"on `missions/kyn28a-paper.yaml` the paper's position-only task leaves the sensors {min(axis):.1f}° to "
        f"{max(axis):.1f}° off the surface's normal.\n"
    )


def kyn28a_normal() -> str:
    normal = report("missions/kyn28a-normal.yaml")
    straight = report(variant("missions/kyn28a-normal.yaml", detours=False), expect=(0, 1))  # straight moves may collide
    free = report("missions/kyn28a-paper.yaml")
    targets = normal["targets"]
    clear = sum(1 for t in targets if not t["collision"])
    facing = sum(1 for t in targets if t["within_tolerance"])
    worst_mm = max(t["error_mm"] for t in targets)
    worst_deg = max(t["axis_error_deg"] for t in targets)
    return (
        f"From its stations {facing} of the {len(targets)} targets are reached facing the surface, "
        f"the lower window at z = 354.58 mm included (worst errors {worst_mm:.1e} mm and {worst_deg:.1e}°); "
        f"{clear} of them keep clear, their poses and the moves into them. The plan costs {energy(normal):.2f} J, "
        f"returns {returns(normal):.2f} J apart. With straight moves (`detours: false`, as "
        f"`missions/kyn28a-paper.yaml` plans), it costs {energy(straight):.2f} J (returns {returns(straight):.2f} J), "
        f"against {energy(free):.2f} J (returns {returns(free):.2f} J) for the position-only mission.\n"
    )


def branch_rule() -> str:
    normal = report("missions/kyn28a-normal.yaml")
    normal_energy = report(variant("missions/kyn28a-normal.yaml", branch_rule="energy"))
    analytic = report("missions/kyn28a-paper.yaml", "--solver", "analytic", "--solver", "spline")
    analytic_energy = report(
        variant("missions/kyn28a-paper.yaml", branch_rule="energy"), "--solver", "analytic", "--solver", "spline"
    )
    lm = report("missions/kyn28a-paper.yaml")
    return (
        f"`missions/kyn28a-normal.yaml` costs {energy(normal_energy):.2f} J (returns "
        f"{returns(normal_energy):.2f} J) by the energy rule against {energy(normal):.2f} J by motion; the "
        f"free `missions/kyn28a-paper.yaml` with `--solver analytic --solver spline` costs "
        f"{energy(analytic_energy):.2f} J (returns {returns(analytic_energy):.2f} J) by the energy rule and "
        f"{energy(analytic):.2f} J by motion, against {energy(lm):.2f} J for `lm`.\n"
    )


def dynamics() -> str:
    paper = report("missions/kyn28a-paper.yaml")
    result = report("missions/kyn28a-paper.yaml", "--energy", "dynamics")
    moves = result["targets"]
    totals = [t["energy_j"]["total"] for t in moves]
    watts = sorted(t["energy_j"]["total"] / t["duration_s"] for t in moves)
    parts = {name: mean(t["energy_j"][name] for t in moves) for name in result["energy_parts"]}
    lowering = [
        (after, index)
        for index, (before, after) in enumerate(zip(paper["targets"], paper["targets"][1:]), 1)
        if (before["method"], before["surface"]) == (after["method"], after["surface"])
        and after["target_base_mm"][2] < before["target_base_mm"][2]
    ]
    down, down_index = max(lowering, key=lambda pair: pair[0]["energy_j"]["pot"])
    level_index = max(
        (i for i, t in enumerate(paper["targets"]) if t["energy_j"]["pot"] < 0.01),  # a move along a gap: no height change
        key=lambda i: paper["targets"][i]["path_mm"],
    )
    level = paper["targets"][level_index]

    def where(t: dict) -> str:
        return f"{t['method'].upper()} {t['surface']}, {t['feature']} point {t['point']}"

    names = ", ".join(f"{value:.0f} J of {name}" for name, value in parts.items())
    return (
        f"- the same {len(moves)} moves, {mean(t['duration_s'] for t in moves):.2f} s each on average, cost "
        f"{min(totals):.0f}–{max(totals):.0f} J each, {mean(totals):.0f} J on average: {names};\n"
        f"- a move draws {watts[len(watts) // 2]:.0f} W on average over its duration (the median move; "
        f"{watts[0]:.0f}–{watts[-1]:.0f} W in all);\n"
        f"- the lowering move with the most E_pot under `paper` ({where(down)}, down "
        f"{paper['targets'][down_index - 1]['target_base_mm'][2] - down['target_base_mm'][2]:.0f} mm) costs "
        f"{down['energy_j']['pot']:.0f} J of E_pot there, as a lift would; under `dynamics` its motor work "
        f"is {moves[down_index]['energy_j']['work']:.0f} J and it costs {moves[down_index]['energy_j']['total']:.0f} J "
        f"in all;\n"
        f"- the longest level move ({where(level)}, {level['path_mm']:.0f} mm of tool path) costs "
        f"{level['energy_j']['total']:.0f} J under `paper` and {moves[level_index]['energy_j']['total']:.0f} J "
        f"under `dynamics`.\n"
    )


def workspace() -> str:
    return code(pdmission("workspace"))


def substation_20() -> str:
    out = pdmission("run", "missions/substation-20.yaml").splitlines()
    start = max(i for i, line in enumerate(out) if line.startswith("line-up "))
    return code("\n".join(out[start:]))


def _job(path: Path) -> str:
    """The first sentence of a module's docstring, in Markdown."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    paragraph = " ".join(doc.split("\n\n")[0].split())
    sentence = re.split(r"(?<=\.)\s(?=[A-Z`])", paragraph)[0]
    sentence = re.sub(r":\w+:`~?(?:[\w.]+\.)?(\w+)`", r"`\1`", sentence)
    return sentence.replace("``", "`").replace("|", "\\|")


def layout() -> str:
    """One row per module of the core, bottom layer first, each with its docstring's first sentence."""
    order = ["records", "errors", "storage", "kinematics", "model", "energy", "roles", "planner", "hookspecs", "plugins", "studies",
             "output", "cli", "__init__", "__main__"]
    core = ROOT / "pdmission"

    def rank(path: Path) -> tuple:
        parts = path.relative_to(core).with_suffix("").parts
        top = order.index(parts[0]) if parts[0] in order else len(order)
        return top, parts[-1] != "__init__", parts

    rows = ["| module | its job |", "| --- | --- |"]
    for path in sorted(core.rglob("*.py"), key=rank):
        rows.append(f"| `{path.relative_to(ROOT)}` | {_job(path)} |")
    return "\n".join(rows) + "\n"


def topp_timing() -> str:
    """The safe mission's tours timed by toppra against the paper's timing: their durations and energies."""
    timed = {timing: report("missions/kyn28a-normal.yaml", "--timing", timing) for timing in ("topp", "paper")}
    seconds = {k: sum(s["trajectory"]["duration_s"] for s in r["summary"]) for k, r in timed.items()}
    joules = {k: sum(s["energy_j"] for s in r["summary"]) for k, r in timed.items()}
    return (
        f"The {len(timed['topp']['summary'])} method × surface runs "
        f"({sum(len(s['stations']) for s in timed['topp']['summary'])} tours, one per station each serves) take "
        f"{seconds['topp']:.1f} s against {seconds['paper']:.1f} s "
        f"with the paper's timing stretched to the same limits, and their moves into the targets cost {joules['topp']:,.0f} J against "
        f"{joules['paper']:,.0f} J under the `paper` model: slower moves cost less under it (Section 5 charges "
        "nothing for time).\n"
    )


def paper_disagrees() -> str:
    """The paper's conflicting figures, each checked by arithmetic on its own figures."""
    from pdmission.studies.disagreements import markdown

    return markdown()


def potential_sign() -> str:
    """Eq. 19 read signed against |Δh|: the KYN28A report's lower-window moves (downhill) beside Table 12's."""
    from pdmission.studies.published import TABLE12_LOWER_WINDOW_J

    result = report("missions/kyn28a-paper.yaml", expect=(0, 1))  # the paper's plan: its hits exit 1
    rows = ["| method, surface | Δh / mm | ours, m g \\|Δh\\| / J | Eq. 19 signed / J | the paper's Table 12 / J |",
            "| --- | --- | --- | --- | --- |"]  # fmt: skip
    last: dict[tuple, float] = {}
    for t in result["targets"]:
        key = (t["method"], t["surface"], t["station"])
        rise = t["reached_base_mm"][2] - last.get(key, 1520.0)  # a tour starts at the home pose's height
        last[key] = t["reached_base_mm"][2]
        if t["feature"] != "lower observation window":
            continue
        total, pot = t["energy_j"]["total"], t["energy_j"]["pot"]
        signed = total - 2 * pot if rise < 0 else total
        paper = TABLE12_LOWER_WINDOW_J[t["method"]][("front", "lateral", "back").index(t["surface"])]
        rows.append(f"| {t['method'].upper()}, {t['surface']} | {rise:.0f} | {total:.1f} | {signed:.1f} | {paper:g} |")
    return "\n".join(rows) + "\n"


def contact_stages() -> str:
    """The flagship's contact stages as its report measures them: the sensor against the panel, the rest apart."""
    flagship = report("missions/kyn28a.yaml")
    targets = flagship["targets"]
    gaps = [t["contact_gap_mm"] for t in targets]
    straight = max(t["approach_straightness_mm"] for t in targets)
    nearest = min(t["clearance_mm"] for t in targets)
    returns = min(st["return_clearance_mm"] for s in flagship["summary"] for st in s["stations"])
    return (
        f"On `missions/kyn28a.yaml` each of the {len(targets)} sensors lies on the panel through its dwell (the "
        f"smallest distance between the housing and the cabinet in its contact stages is {min(gaps):.4f} mm, the "
        f"largest {max(gaps):.4f} mm), its approach strays at most {straight:.2f} mm from the straight line, and "
        f"nothing else comes closer than {nearest:.1f} mm to an obstacle ({returns:.1f} mm on the return moves).\n"
    )


def replay() -> str:
    """The MuJoCo replay of kyn28a-normal: its contacts per stage, its distances, the servos' error and torques."""
    done = json.loads(pdmission("replay", "missions/kyn28a-normal.yaml", "--format", "json"))
    tours = done["tours"]
    steps = sum(t["steps"] for t in tours)
    flagged = sum(t["flagged_steps"] for t in tours)

    def nearest(contact: bool) -> float:
        found = [s["nearest_mm"] for t in tours for s in t["stages"] if (s["stage"] != "transit") == contact]
        return min(v for v in found if v is not None)

    tracked = [t for t in tours if t["tracking"]]
    peaks = [max(column) for column in zip(*(t["tracking"]["peak_torque_nm"] for t in tracked))]
    top = max(tracked, key=lambda t: max(t["tracking"]["peak_torque_nm"]))
    return (
        f"On `missions/kyn28a-normal.yaml` MuJoCo replays {len(tours)} tours, {steps} steps at 1 kHz "
        f"({steps / done['rate_hz']:.1f} s of motion): no contact outside the contact stages and none but the housing "
        f"on the cabinet inside them ({flagged} flagged steps), the housing on the panel through "
        f"{sum(t['touched'] for t in tours)} of {sum(t['targets'] for t in tours)} dwells (its smallest distance to "
        f"the cabinet {min(t['gap_mm'] for t in tours):.4f} mm, nothing deeper than "
        f"{max(t['penetration_mm'] for t in tours):.4f} mm), the nearest other distance {nearest(False):.2f} mm in the "
        f"transits and {nearest(True):.2f} mm in the contact stages. Tracked by the servos, the largest error is "
        f"{max(t['tracking']['error_deg'] for t in tracked):.3f}° and the peak torques are "
        f"{', '.join(f'{v:.1f}' for v in peaks[:-1])} and {peaks[-1]:.1f} N·m (joints 1 to {len(peaks)}); the largest "
        f"comes from {top['method']} {top['surface']} #{top['station']}.\n"
    )



ABLATION_LEARNERS = ("bp", "pso-bp", "stpso-bp")
ABLATION = ("compare", "missions/kyn28a-paper.yaml", "--solvers",
            ",".join(f"{n},{n}:finetune_epochs=0" for n in ABLATION_LEARNERS),
            "--points", "50", "--repeats", "3", "--regions", "mission,workspace")  # fmt: skip


def learned_ablation() -> str:
    """Each learner with and without its fine-tune, three training seeds, both regions: Table 5's numbers.

    Its 36 trainings take long on a shared machine, so its units are kept in a fixed folder: an interrupted
    run resumes there (compare's own resuming), and the numbers do not depend on it."""
    folder = Path(tempfile.gettempdir()) / "pdmission-figures-learned-ablation"
    pdmission(*ABLATION, "--output", str(folder), expect=(0,))
    rows = {(r["region"], r["solver"]): r for r in json.loads((folder / "comparison.json").read_text())["table5"]}

    def cell(r: dict) -> str:
        return (f"{r['mean_error_mm']:.1f} ± {r['sd_over_repeats_mm']:.1f} | {r['median_error_mm']:.1f} | "
                f"{100 * r['within_paper_tolerance']:.0f} %")  # fmt: skip

    lines = [
        "```sh\npdmission " + " ".join(ABLATION) + "\n```\n",
        "| region | learner | its own phase alone: ΔL mean ± sd over the seeds / mm | median | ≤ 15 mm "
        "| with the fine-tune: ΔL mean ± sd / mm | median | ≤ 15 mm | the paper's ΔL (Table 5) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for region in ("mission", "workspace"):
        for name in ABLATION_LEARNERS:
            alone, tuned = rows[region, f"{name}:finetune_epochs=0"], rows[region, name]
            lines.append(f"| {region} | `{name}` | {cell(alone)} | {cell(tuned)} | {tuned['paper_error_mm'][0]} |")
    return "\n".join(lines) + "\n"


TABLE5 = ("compare", "missions/kyn28a-paper.yaml", "--regions", "workspace", "--points", "50", "--repeats", "10",
          "--workers", "2")  # fmt: skip


def table5_workspace() -> str:
    """Table 5 as Section 4.6 describes it: the three learners over the whole workspace, the paper's 10 repeats
    (30 trainings, kept in a fixed folder so that an interrupted run resumes, as the ablation's)."""
    folder = Path(tempfile.gettempdir()) / "pdmission-figures-table5"
    pdmission(*TABLE5, "--output", str(folder), expect=(0,))
    rows = json.loads((folder / "comparison.json").read_text())["table5"]
    lines = [
        "```sh\npdmission " + " ".join(TABLE5) + "\n```\n",
        "| learner | ΔL mean ± sd over the 10 repeats / mm | x / y / z mean / mm | median / mm | ≤ 15 mm "
        "| the paper's ΔL (x / y / z) / mm |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        axes, paper = " / ".join(f"{v:.1f}" for v in r["mean_axis_error_mm"]), r["paper_error_mm"]
        lines.append(f"| `{r['solver']}` | {r['mean_error_mm']:.1f} ± {r['sd_over_repeats_mm']:.1f} | {axes} | "
                     f"{r['median_error_mm']:.1f} | {100 * r['within_paper_tolerance']:.1f} % | {paper[0]} "
                     f"({' / '.join(str(v) for v in paper[1:])}) |")  # fmt: skip
    return "\n".join(lines) + "\n"


BLOCKS: dict[str, Callable[[], str]] = {
    "contact-stages": contact_stages,
    "replay": replay,
    "kyn28a-report": kyn28a_report,
    "free-axis": free_axis,
    "kyn28a-normal": kyn28a_normal,
    "branch-rule": branch_rule,
    "dynamics": dynamics,
    "workspace": workspace,
    "substation-20": substation_20,
    "topp-timing": topp_timing,
    "layout": layout,
    "paper-disagrees": paper_disagrees,
    "potential-sign": potential_sign,
    "learned-ablation": learned_ablation,
    "table5-workspace": table5_workspace,
}

LONG_BLOCKS = {"learned-ablation", "table5-workspace"}
"""Blocks whose commands take tens of minutes of CPU (36 and 30 trainings): a plain run and ``--check`` leave them out
(and say so); ``--only NAME`` reruns one."""


NOISE = [
    re.compile(r"\d+(?:\.\d+)?(?:e[-+]?\d+)?(?= nm\b)"),  # an error in nanometres
    re.compile(r"\d+(?:\.\d+)?e-(?:0?[7-9]|[1-9]\d)"),  # any other figure below 1e-6 (mm, degrees)
    re.compile(r"(?<=# nm )\([^)]*\)"),  # where the worst of such residuals falls
    re.compile(r"(?<=link )\d+(?= and the )"),  # which of links 4 and 5 (a5 = d5 = 0: one capsule) is named
    re.compile(r"[ ─━]+"),  # the padding and rules a table's column widths follow
]
"""What a block may differ in and still be true: an exact solver's sub-nanometre residuals, which move with
the floating-point library and the CPU, not with what the code does."""


def comparable(block: str) -> str:
    """The block with its rounding-noise figures masked."""
    for pattern in NOISE:
        block = pattern.sub("#", block)
    return block


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 naming each stale block; write nothing")
    parser.add_argument("--only", nargs="+", choices=sorted(BLOCKS), help="only these blocks")
    args = parser.parse_args(argv)
    wanted = set(args.only or set(BLOCKS) - LONG_BLOCKS)
    if not args.only:
        print(f"left out (rerun with --only): {', '.join(sorted(LONG_BLOCKS))}", file=sys.stderr)

    found = {page: list(BLOCK.finditer(page.read_text())) for page in PAGES}
    unknown = sorted({m.group(2) for ms in found.values() for m in ms} - set(BLOCKS))
    if unknown:
        print(f"unknown figures blocks: {', '.join(unknown)}", file=sys.stderr)
        return 2
    quoted = {m.group(2) for ms in found.values() for m in ms}
    names = sorted(wanted & quoted)
    with ThreadPoolExecutor(max_workers=WORKERS) as pool:
        text = dict(zip(names, pool.map(lambda name: BLOCKS[name](), names)))

    def fresh(m: re.Match) -> str:
        old, now = m.group(3), text.get(m.group(2))
        return m.group(1) + (old if now is None or comparable(old) == comparable(now) else now) + m.group(4)

    stale = []
    for page, matches in found.items():
        source = page.read_text()
        new = BLOCK.sub(fresh, source)
        for m in matches:
            if m.group(2) in text and comparable(m.group(3)) != comparable(text[m.group(2)]):
                stale.append(f"{page.relative_to(ROOT)}: figures:{m.group(2)}")
        if new != source and not args.check:
            write_atomic(page, new)
    if args.check:
        for line in stale:
            print(f"stale {line}")
        return 1 if stale else 0
    for line in stale:
        print(f"rewrote {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
