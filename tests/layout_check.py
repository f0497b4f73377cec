#!/usr/bin/env python3
"""Checks the layout rules that no compiler checks:

* no Rust source file over 500 lines;
* no import circle between the modules of a crate (edges: `use crate::x`,
  `use super::x` and inline `crate::x::` / `super::x::` paths, resolved to the sibling
  module they name);
* plotters stays out of the daemon: in the autopilot crate's tree it is reached
  only through the `report` crate (`cargo tree -i plotters`), which only the
  binary's `report` subcommand uses: the daemon's library modules (`autopilot/src`
  outside `bin/`) name neither `report` nor `plotters`, and `report` does not depend
  on the daemon (`autopilot`) or its async stack (`tokio`).

`python3 tests/layout_check.py` prints the crate graph and each crate's module graph,
and exits 1 on a violation. README's test command runs it.
"""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_LINES = 500
CRATES = ["model", "guidance", "control", "navigation", "mission", "link", "plant-sim", "autopilot", "research", "report"]
# The workspace crates `report` may use: mission files and items (and what they use).
REPORT_MAY_USE = {"mission", "model", "guidance"}


def module_of(src: Path, f: Path) -> tuple:
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def edges(src: Path) -> dict:
    """Module -> the sibling-or-other modules of the same crate it names."""
    graph = {}
    files = [f for f in src.rglob("*.rs") if "bin" not in f.relative_to(src).parts]
    mods = {module_of(src, f): f for f in files}
    for m, f in mods.items():
        text = f.read_text()
        # Only the code before the unit tests, without comments.
        text = text.split("#[cfg(test)]")[0]
        text = "\n".join(line.split("//")[0] for line in text.splitlines())
        targets = set()
        for kind, path in re.findall(r"\b(crate|super)((?:::(?:super|[a-z_][a-z0-9_]*))+)", text):
            segs = path.strip(":").split("::")
            if kind == "crate":
                base = []
            else:
                # `super` names the parent module (of `a/b.rs` and of `a/b/mod.rs`: `a`).
                base = list(m[:-1])
                while segs and segs[0] == "super":
                    base = base[:-1]
                    segs = segs[1:]
            cand = base + segs
            # The longest prefix that is a module of the crate.
            for n in range(len(cand), 0, -1):
                t = tuple(cand[:n])
                if t in mods and t != m and not (len(t) < len(m) and m[: len(t)] == t):
                    targets.add(t)
                    break
        graph[m] = targets
    return graph


def cycles(graph: dict) -> list:
    found, state, stack = [], {}, []

    def visit(v):
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                found.append(stack[stack.index(w):] + [w])
            elif w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v)
    return found


def cargo_tree(*args):
    """`cargo tree` lines (normal dependencies, no prefix unless asked), or None."""
    tree = subprocess.run(["cargo", "tree", "-e", "normal", *args], cwd=ROOT, capture_output=True, text=True)
    return tree.stdout.splitlines() if tree.returncode == 0 else None


def daemon_names_report_or_plotters() -> list:
    """Files of the autopilot library (not its binaries) that name `report` or
    `plotters` as a crate (`use report`, `report::x`, but not `plant_sim::report::x`)."""
    src = ROOT / "autopilot" / "src"
    found = []
    for f in sorted(src.rglob("*.rs")):
        if "bin" in f.relative_to(src).parts:
            continue
        text = "\n".join(line.split("//")[0] for line in f.read_text().splitlines())
        if re.search(r"(?<![\w:])(report|plotters)::|\b(use|crate)\s+(report|plotters)\b", text):
            found.append(str(f.relative_to(ROOT)))
    return found


def plotters_only_through_report() -> int:
    bad = 0
    for f in daemon_names_report_or_plotters():
        print(f"{f}: the daemon's library names `report` or `plotters` (only src/bin may)")
        bad = 1
    # Who depends on plotters directly, within the autopilot crate's graph: only report.
    inverted = cargo_tree("-p", "autopilot", "-i", "plotters", "--prefix", "depth")
    if inverted is None:
        print("cargo tree -p autopilot -i plotters failed")
        return 1
    direct = {re.match(r"1(\S+)", line).group(1) for line in inverted if line.startswith("1")}
    if direct - {"report"}:
        print(f"plotters reaches the autopilot crate through {sorted(direct - {'report'})}, not only report")
        bad = 1
    report = cargo_tree("-p", "report", "--prefix", "none")
    if report is None:
        print("cargo tree -p report failed")
        return 1
    names = {line.split()[0] for line in report if line.strip()}
    local = (names & set(CRATES)) - {"report"}
    for forbidden in sorted((local - REPORT_MAY_USE) | (names & {"tokio"})):
        print(f"the report crate depends on {forbidden} (allowed: {sorted(REPORT_MAY_USE)}, mavlink, plotters, ...)")
        bad = 1
    return bad


def main() -> int:
    bad = 0
    for f in sorted(ROOT.glob("*/**/*.rs")):
        if "target" in f.parts:
            continue
        n = sum(1 for _ in f.open())
        if n > MAX_LINES:
            print(f"{f.relative_to(ROOT)}: {n} lines (at most {MAX_LINES})")
            bad = 1
    print("crate graph (normal dependencies):")
    for c in CRATES:
        toml = (ROOT / c / "Cargo.toml").read_text()
        deps = toml.split("[dependencies]")[1].split("\n[")[0]
        local = [d for d in CRATES if re.search(rf"^{re.escape(d)}(\.workspace| =)", deps, re.M)]
        print(f"  {c} -> {', '.join(local) or '(none)'}")
    for c in CRATES:
        g = edges(ROOT / c / "src")
        for cyc in cycles(g):
            print(f"{c}: import circle " + " -> ".join("::".join(m) or "lib" for m in cyc))
            bad = 1
    bad |= plotters_only_through_report()
    print("layout: " + ("VIOLATIONS" if bad else "ok"))
    return bad


if __name__ == "__main__":
    sys.exit(main())
