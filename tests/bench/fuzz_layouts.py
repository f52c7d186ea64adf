"""A long fuzz campaign on the layout and session readers, and the analysis on what loads.

The mutator and the contract are those of ``tests/io/test_layout_fuzz.py`` (the suite runs a
few hundred derandomized examples); this runs N seeded cases and prints a table of the
outcome classes (the first problem's message with its numbers and quoted values blanked),
their counts and an example message each. A contract broken (an exception other than
LayoutFileError, a loaded file that does not save and reload equal, an unprintable message)
is its own class, "BROKEN: ...", and makes the exit status 1.

With ``--analyze K``, K of the layouts that load are analysed (``workbench.core.analysis``
as ``workbench analyze`` runs it, with the sample's meshes loaded once and reused, up to two
points each): any exception there is "ANALYSIS CRASH: ..." (exit status 1).

    python tests/bench/fuzz_layouts.py 100000 --analyze 300 [--seed 1] [--meshes 0.2]
        [--keep DIR]

Ctrl+C or SIGTERM (or ``--max-seconds``) stops it and prints the table of the cases done.
"""

from __future__ import annotations

import argparse
import random
import re
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "io"))
sys.path.insert(0, str(ROOT))

from test_layout_fuzz import (  # noqa: E402
    Chooser,
    check_one,
    mutate_tree,
    sample_documents,
    seed_documents,
    to_bytes,
)

from workbench.io.layout_file import Session  # noqa: E402


def outcome_class(message: str) -> str:
    """A problem with its specifics blanked: field indexes, quoted values, numbers."""
    text = re.sub(r"\[\d+\]", "[i]", message)
    text = re.sub(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"", "'…'", text)
    text = re.sub(r", got .*$", ", got …", text)
    text = re.sub(r"\d+(\.\d+)?(e[+-]?\d+)?", "N", text)
    return text[:110]


def _geometries(folder: Path) -> dict[str, dict]:
    """Each sample's part geometry (product frame), loaded once, by layout name."""
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import layout_from_dict

    out = {}
    for name, doc in sample_documents():
        layout = layout_from_dict(doc, folder, source=name, check_meshes=True)
        out[layout.name] = load_layout_geometry(layout)
    return out


def analyse(layout, geometries: dict, ch: Chooser) -> None:
    """Analyse up to two points of ``layout`` with the meshes of the sample it came from."""
    from workbench.core.analysis import analyze

    if not layout.points:
        return
    geometry = None
    for g in geometries.values():
        if set(layout.part_ids) & set(g):
            geometry = {pid: g[pid] for pid in layout.part_ids if pid in g}
            break
    ids = list(dict.fromkeys(ch.pick(layout.points).id for _ in range(2)))
    result = analyze(layout, geometry or None, points=ids)
    result.to_dict()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("cases", type=int, help="how many mutated files to read")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--analyze", type=int, default=0, metavar="K",
                        help="analyse K of the layouts that load")
    parser.add_argument("--meshes", type=float, default=0.2, metavar="P",
                        help="share of the cases read with the mesh checks on")
    parser.add_argument("--examples", type=int, default=40, help="table rows shown")
    parser.add_argument("--keep", metavar="DIR", help="write the files that broke it here")
    parser.add_argument("--max-seconds", type=float, default=None,
                        help="stop after this long and print the table of the cases done")
    args = parser.parse_args(argv)

    signal.signal(signal.SIGTERM, _interrupt)  # a background job ignores SIGINT
    ch = Chooser(random.Random(args.seed))
    counts: Counter[str] = Counter()
    examples: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="fuzz_layouts_") as tmp:
        folder = Path(tmp)
        seeds = seed_documents(folder)
        geometries = _geometries(folder) if args.analyze else {}
        path, again = folder / "case.json", folder / "again.json"
        t0 = time.perf_counter()
        try:
            _campaign(args, ch, seeds, geometries, path, again, counts, examples, t0)
        except KeyboardInterrupt:  # Ctrl+C: the table of the cases done so far
            pass
        done, analysed = counts.pop("CASES", 0), counts.pop("ANALYSED", 0)
        crashed = counts.pop("CRASHED", 0)
        layouts, sessions = counts.pop("LAYOUTS", 0), counts.pop("SESSIONS", 0)
        elapsed = time.perf_counter() - t0
    broken = sum(n for k, n in counts.items() if k.startswith(("BROKEN", "ANALYSIS")))
    print(f"{done} cases of {args.cases} (seed {args.seed}: {layouts} mutated layouts, "
          f"{sessions} mutated sessions) in {elapsed:.0f} s; {len(counts)} "
          f"outcome classes; {analysed} loaded layouts analysed, {crashed} crashed; contract "
          f"broken {broken} times\n")
    print("| outcome class | cases | example message |")
    print("|---|---:|---|")
    shown = sorted(counts.items(), key=lambda kv: (not kv[0].startswith(("BROKEN", "ANAL",
                                                                           "loaded")), -kv[1]))
    for key, n in shown[: args.examples]:
        example = examples.get(key, "").replace("|", "\\|")
        print(f"| {key.replace('|', '/')} | {n} | {example} |")
    if len(shown) > args.examples:
        rest = sum(n for _, n in shown[args.examples:])
        print(f"| ({len(shown) - args.examples} more classes) | {rest} | |")
    return 1 if broken else 0


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def _campaign(args, ch, seeds, geometries, path, again, counts, examples, t0) -> None:
    """Run the cases, counting outcomes into ``counts`` (and CASES, ANALYSED, CRASHED)."""
    for i in range(args.cases):
        if args.max_seconds is not None and time.perf_counter() - t0 > args.max_seconds:
            break
        if i and i % 5000 == 0:
            print(f"  {i} cases, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        counts["CASES"] += 1
        name, doc = ch.pick(seeds)
        # which reader the case is for: the mutants of a session or of a layout
        counts["SESSIONS" if name.endswith(" session") else "LAYOUTS"] += 1
        path.write_bytes(to_bytes(mutate_tree(doc, ch), ch))
        try:
            outcome, what = check_one(path, again, check_meshes=ch.chance(args.meshes),
                                      every_reader=False)
        except Exception as exc:  # the contract broken: counted and shown, not raised
            key = f"BROKEN: {type(exc).__name__}"
            counts[key] += 1
            examples.setdefault(key, "".join(
                traceback.format_exception_only(type(exc), exc)).strip()[:300])
            if args.keep:
                Path(args.keep).mkdir(parents=True, exist_ok=True)
                (Path(args.keep) / f"broken_{i}.json").write_bytes(path.read_bytes())
            continue
        if outcome == "loaded":
            key = f"loaded ({'session' if isinstance(what, Session) else 'layout'})"
            counts[key] += 1
            layout = what.layout if isinstance(what, Session) else what
            if counts["ANALYSED"] < args.analyze * (i + 1) / args.cases + 1:  # spread out
                counts["ANALYSED"] += 1
                try:
                    analyse(layout, geometries, ch)
                except Exception as exc:
                    counts["CRASHED"] += 1
                    key = f"ANALYSIS CRASH: {type(exc).__name__}"
                    counts[key] += 1
                    examples.setdefault(key, f"{exc}"[:300])
            continue
        key = outcome_class(what)
        counts[key] += 1
        examples.setdefault(key, what[:160])


if __name__ == "__main__":
    sys.exit(main())
