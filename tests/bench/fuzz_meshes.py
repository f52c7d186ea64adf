"""A long fuzz campaign on the mesh loaders: N mutated real files per format.

The seeds, the mutator and the contract are those of ``tests/io/test_mesh_fuzz.py`` (the
suite runs a few derandomized examples per format). Here the cases are loaded by a separate
*loading process* (this script with ``--serve``), the stand-in for the workbench: it calls
``load_mesh`` on each case and reports the outcome, and this driver watches it. A case the
loading process does not answer within ``--hang`` seconds is a hang (the process is killed
and a new one started); a loading process that dies is a crash of the parent, which must
never happen: the native readers run in children of their own.

Per format the table counts the cases, those that loaded, clean MeshErrors (the message
starts with the file's path), other exceptions (contract broken), hangs, parent crashes,
and lists the distinct message classes (numbers and quoted values blanked) with counts.
The exit status is 1 when any case broke the contract, hung or crashed the loader.

    python tests/bench/fuzz_meshes.py 200 [--formats stl_ascii obj ...] [--seed 1]
        [--step 20] [--hang 120] [--keep DIR]

``--step`` sets the number of cases for the formats read in a child process (STEP, IGES
and pymeshlab's 3DS, COLLADA, VRML, X3D, OpenCTM: about 0.05 s a case, forked by the
standing worker, but 0.3 s for a STEP that loads); it defaults to a tenth
of N. The formats take turns, a case each; Ctrl+C or SIGTERM prints the table so far.
"""

from __future__ import annotations

import argparse
import json
import queue
import random
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "io"))
sys.path.insert(0, str(ROOT))

from test_mesh_fuzz import CHILD_FORMATS, check_one, mutate, seed_files  # noqa: E402

COLUMNS = ("cases", "loaded", "MeshError", "other exc", "hangs", "parent crashes")


def message_class(message: str) -> str:
    """A MeshError's problem with its specifics blanked (quoted values, numbers), cut short."""
    text = re.sub(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\"", "'…'", message)
    text = re.sub(r"(?<![A-Za-z])\d+(\.\d+)?(e[+-]?\d+)?(?![A-Za-z])", "N", text)
    text = re.sub(r"\s+", " ", text)
    return text[:75] + ("…" if len(text) > 75 else "")


# --------------------------------------------------------------------------------------
# The loading process


def serve() -> None:
    """Read case lines ``fmt<TAB>path`` from stdin; answer each with one JSON line."""
    for line in sys.stdin:
        fmt, path = line.rstrip("\n").split("\t")
        started = time.monotonic()
        try:
            outcome = {"kind": "ok" if (m := check_one(Path(path), fmt)) == "ok" else "error",
                       "message": m}  # fmt: skip
        except AssertionError as exc:
            kind = "hang" if "load_mesh ran past" in str(exc) else "broken"
            outcome = {"kind": kind, "message": str(exc)}
        outcome["s"] = round(time.monotonic() - started, 3)
        print(json.dumps(outcome), flush=True)


class Loader:
    """A loading process and a thread that queues its answers."""

    def __init__(self) -> None:
        self.process = subprocess.Popen(
            [sys.executable, __file__, "--serve"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            bufsize=1,
        )
        self.answers: queue.Queue = queue.Queue()
        #: Lines on the loading process's stdout that are no answer: a reader's chatter
        #: that reached the application's output.
        self.chatter: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.process.stdout:
            try:
                self.answers.put(json.loads(line))
            except ValueError:
                self.chatter.append(line.rstrip())
        self.answers.put(None)  # the process ended

    def ask(self, fmt: str, path: Path, hang_s: float) -> dict:
        try:
            self.process.stdin.write(f"{fmt}\t{path}\n")
            self.process.stdin.flush()
            answer = self.answers.get(timeout=hang_s)
        except queue.Empty:
            self.stop()
            return {"kind": "hang", "message": f"no answer within {hang_s:g} s"}
        except OSError:
            answer = None
        if answer is None:
            code = self.process.wait()
            return {"kind": "crash", "message": f"the loading process died (status {code})"}
        return answer

    def stop(self) -> None:
        self.process.kill()
        self.process.wait()


# --------------------------------------------------------------------------------------
# The campaign


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def campaign(args) -> int:
    signal.signal(signal.SIGTERM, _interrupt)  # kill -TERM prints the table so far, too
    rng = random.Random(args.seed)
    folder = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="fuzz-meshes-"))
    folder.mkdir(parents=True, exist_ok=True)
    seeds = seed_files(folder)
    formats = args.formats or list(seeds)
    counts: dict[str, Counter] = defaultdict(Counter)
    classes: dict[str, Counter] = defaultdict(Counter)
    broken: list[str] = []
    loader = Loader()
    chatter: list[str] = []
    started = time.monotonic()
    sources = {fmt: seeds[fmt].read_bytes() for fmt in formats}
    budget = {fmt: args.step if fmt in CHILD_FORMATS else args.n for fmt in formats}
    try:
        # Round by round, one case of each format, so a campaign stopped early (Ctrl+C,
        # SIGTERM) has covered every format alike.
        for i in range(max(budget.values(), default=0)):
            for fmt in (f for f in formats if i < budget[f]):
                how, data = mutate(rng, sources[fmt], fmt)
                path = folder / f"{fmt}_case{seeds[fmt].suffix}"
                path.write_bytes(data)
                answer = loader.ask(fmt, path, args.hang)
                kind = answer["kind"]
                counts[fmt]["cases"] += 1
                column = {"ok": "loaded", "error": "MeshError", "broken": "other exc",
                          "hang": "hangs", "crash": "parent crashes"}[kind]  # fmt: skip
                counts[fmt][column] += 1
                if kind == "error":
                    classes[fmt][message_class(answer["message"])] += 1
                elif kind != "ok":
                    kept = folder / f"{kind}_{fmt}_{i}{seeds[fmt].suffix}"
                    kept.write_bytes(data)
                    broken.append(f"{fmt} case {i} ({how}, kept as {kept}): {answer['message']}")
                    if kind in ("hang", "crash"):
                        chatter += loader.chatter
                        loader = Loader()
    except KeyboardInterrupt:
        print("interrupted; the cases so far:")
    finally:
        loader.stop()
        chatter += loader.chatter
    if chatter:
        broken.append(f"{len(chatter)} lines on the loading process's stdout, e.g. {chatter[0]!r}")
    print_table(counts, classes, time.monotonic() - started)
    for line in broken:
        print("BROKEN:", line)
    return 1 if broken else 0


def print_table(counts: dict[str, Counter], classes: dict[str, Counter], seconds: float) -> None:
    print(f"\n| format | {' | '.join(COLUMNS)} |")
    print("| --- |" + " ---: |" * len(COLUMNS))
    total: Counter = Counter()
    for fmt, row in counts.items():
        total.update(row)
        print(f"| {fmt} | " + " | ".join(str(row[c]) for c in COLUMNS) + " |")
    print("| **all** | " + " | ".join(str(total[c]) for c in COLUMNS) + " |")
    print(f"\n{total['cases']} cases in {seconds:.0f} s\n")
    print("| format | MeshError class | cases |")
    print("| --- | --- | ---: |")
    for fmt, found in classes.items():
        for text, k in found.most_common():
            print(f"| {fmt} | {text.replace('|', '/')} | {k} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("n", nargs="?", type=int, default=100, help="cases per format")
    parser.add_argument("--formats", nargs="*", help="formats to fuzz (default: all)")
    parser.add_argument("--step", type=int, help="cases per format read in a child process")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--hang", type=float, default=120.0, help="seconds before a hang")
    parser.add_argument("--keep", help="folder for the cases (kept afterwards)")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.serve:
        serve()
        return 0
    if args.step is None:
        args.step = max(1, args.n // 10)
    return campaign(args)


if __name__ == "__main__":
    sys.exit(main())
