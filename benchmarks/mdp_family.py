"""Benchmark: the whole ``ltlplan mdp --json`` command on generated grids with walls, gaps and mazes, against
Storm's build + check of the same model ([PPFM §5]; [spec §6, §7]; docs/mdp.md §5).

Each grid is a Nav2 map (a PGM image and its YAML, resolution 1, origin (0, 0)) with a scenario YAML around
it: a goal zone ``goal`` of n/20 × n/20 cells in the corner opposite to the start cell (1, 1), and
``--cell 1`` gives one cell per pixel. The families, for a side n (default 1000 and 2000), seed ``--seed``:

``walls``
    ``walls-boxes`` without the boxes: three vertical walls, 2 cells thick, at x = n/4, n/2, 3n/4, each
    pierced by 3 gaps of one cell at random heights (numpy ``default_rng(seed)``).
``walls-boxes``
    The issue's grid: the three walls with their gaps, plus 1,000 random square boxes of side 2 to
    n/100 cells (uniform), kept off the start and the goal corner (3 cells around each).
``maze``
    A recursive-backtracker maze (depth-first search from the start, random neighbour order) on a lattice
    of n/10 × n/10 rooms: corridors 8 cells wide between walls 2 cells thick, the goal in the last room.
``maze-narrow``
    The same on n/4 × n/4 rooms: corridors 2 cells wide, where every step next to a wall risks a slip into
    it, so the values decay along the passages (about 1e-10 at the start).

The objective is ``!obstacle U goal`` with the default noise (0.8 intended, 0.1 to each side) and
epsilon 1e-6. Per grid it runs, in this order, in fresh processes:

* ``python -m ltlplan mdp SCENARIO.yaml --formula '!obstacle U goal' --cell 1 --json OUT.json``: the wall
  time of the whole process, start to exit, and its peak resident memory (``getrusage(RUSAGE_CHILDREN)``
  of a wrapper process that runs only it), and the JSON's size;
* in one more process, the command's stages timed through the library, with the same calls (scenario,
  grid MDP, synthesis with the solver's stages, the JSON written through the command line's ``Outputs``),
  the write rate (JSON bytes / seconds of that last stage) and the values, which are also compared with
  those the command's JSON holds;
* Storm (stormpy): the model built from the same CSR matrix (``benchmarks/mdp.py``'s ``storm_model``)
  and checked in its default (unsound value iteration) and sound mode (precision 1e-6), each in a fresh
  process, with build, check and peak memory, and the largest difference of its values to ours.

The ratio is the whole command's wall time over Storm's build + check (sound mode; default in brackets).
On a shared machine (2 cores, another benchmark beside it) the times are of one round each unless
``--rounds`` says more (then minima). Fills the table of README.md, section "Performance", "Grids with
walls, gaps and mazes". Run::

    python benchmarks/mdp_family.py [--sizes 1000 2000] [--families walls walls-boxes maze] [--seed 0]
                                    [--rounds 1] [--json OUT.json] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
FAMILIES = ("walls", "walls-boxes", "maze", "maze-narrow")
MAZES = {"maze": (10, 2), "maze-narrow": (4, 2)}     # room pitch, wall thickness
FORMULA = "!obstacle U goal"


# ---------------------------------------------------------------------------------------------------------
# The grids, as occupancy arrays occ[i, j] (i along x, j along y; True = occupied)


def _walls(n: int, rng: np.random.Generator, occ: np.ndarray) -> None:
    for k in (1, 2, 3):
        x = k * n // 4
        occ[x:x + 2, :] = True
        for y in rng.integers(3, n - 6, size=3):
            occ[x:x + 2, y] = False


def _boxes(n: int, rng: np.random.Generator, occ: np.ndarray, count: int = 1000) -> None:
    g = max(1, n // 20)
    for _ in range(count):
        side = int(rng.integers(2, max(3, n // 100) + 1))
        x, y = (int(v) for v in rng.integers(0, n - side, size=2))
        occ[x:x + side, y:y + side] = True
    occ[:4, :4] = False                                   # the start's corner
    occ[n - g - 3:, n - g - 3:] = False                   # the goal's corner


def _maze(n: int, rng: np.random.Generator, occ: np.ndarray, pitch: int = 10, wall: int = 2) -> None:
    """Recursive backtracker on (n // pitch)² rooms; a room's free square is ``pitch - wall`` wide."""
    m = n // pitch
    occ[:, :] = True
    seen = np.zeros((m, m), dtype=bool)
    w = pitch - wall

    def carve(a: int, b: int, c: int, d: int) -> None:   # open the room (a, b) and the way to (c, d)
        x0, y0 = min(a, c) * pitch + wall // 2, min(b, d) * pitch + wall // 2
        x1, y1 = max(a, c) * pitch + wall // 2 + w, max(b, d) * pitch + wall // 2 + w
        occ[x0:x1, y0:y1] = False

    stack = [(0, 0)]
    seen[0, 0] = True
    carve(0, 0, 0, 0)
    steps = np.array([(1, 0), (-1, 0), (0, 1), (0, -1)])
    while stack:
        a, b = stack[-1]
        options = [(a + dx, b + dy) for dx, dy in steps[rng.permutation(4)]
                   if 0 <= a + dx < m and 0 <= b + dy < m and not seen[a + dx, b + dy]]
        if not options:
            stack.pop()
            continue
        c, d = options[0]
        seen[c, d] = True
        carve(a, b, c, d)
        stack.append((c, d))


def occupancy(family: str, n: int, seed: int = 0) -> np.ndarray:
    """Return (n, n) bool, True where occupied, for a family of the module docstring."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), dtype=bool)
    if family in MAZES:
        _maze(n, rng, occ, *MAZES[family])
    else:
        _walls(n, rng, occ)
        if family == "walls-boxes":
            _boxes(n, rng, occ)
    return occ


def goal_box(family: str, n: int) -> tuple[int, int, int, int]:
    """(x0, x1, y0, y1) in cells of the goal zone: the corner opposite to the start (inside the last room
    of a maze)."""
    if family in MAZES:
        pitch, wall = MAZES[family]
        m = n // pitch
        lo = (m - 1) * pitch + wall // 2
        return lo, lo + pitch - wall, lo, lo + pitch - wall
    g = max(1, n // 20)
    return n - g, n, n - g, n


def write_scenario(family: str, n: int, seed: int, directory: Path) -> Path:
    """Write ``<family>-<n>.pgm``, its map YAML and the scenario YAML into ``directory``; return the last."""
    occ = occupancy(family, n, seed)
    x0, x1, y0, y1 = goal_box(family, n)
    occ[x0:x1, y0:y1] = False
    stem = f"{family}-{n}"
    image = np.where(occ, 0, 254).astype(np.uint8).T[::-1]      # row 0 is the top (largest y)
    with open(directory / f"{stem}.pgm", "wb") as fh:
        fh.write(f"P5\n{n} {n}\n255\n".encode())
        fh.write(np.ascontiguousarray(image).tobytes())
    (directory / f"{stem}-map.yaml").write_text(
        f"image: {stem}.pgm\nmode: trinary\nresolution: 1.0\norigin: [0.0, 0.0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n")
    scenario = directory / f"{stem}.yaml"
    scenario.write_text(
        f"name: {stem}\nmap: {stem}-map.yaml\nregions:\n  - name: goal\n    labels: [goal]\n"
        f"    box: [[{x0}, {x1}], [{y0}, {y1}]]\ninitial: [1.5, 1.5]\n")
    return scenario


# ---------------------------------------------------------------------------------------------------------
# Workers (each in a fresh process)


def _command(scenario: Path, out: Path, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "ltlplan", "mdp", str(scenario), "--formula", FORMULA, "--cell", "1",
            "--json", str(out), *extra]


def run_command(scenario: Path, out: Path, extra: list[str]) -> dict:
    """The whole command, timed start to exit, with the peak memory of its process alone."""
    t0 = time.perf_counter()
    proc = subprocess.run(_command(scenario, out, extra), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"ltlplan mdp failed ({proc.returncode}): {proc.stderr[-2000:]}")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"wall_s": wall, "peak_mb": peak, "stdout": proc.stdout}


def library_stages(scenario: Path, out: Path, extra: list[str]) -> dict:
    """The command's stages, timed from the library in this process (same calls as ``ltlplan mdp``)."""
    from ltlplan.cli.outputs import Outputs
    from ltlplan.mdp.grid import grid_mdp
    from ltlplan.mdp.policy import synthesize
    from ltlplan.world.scenario import load_scenario

    seconds: dict[str, float] = {}
    t0 = time.perf_counter()
    region_map = load_scenario(str(scenario))
    t1 = time.perf_counter()
    seconds["scenario"] = t1 - t0
    mdp = grid_mdp(region_map, cell=1.0)
    t2 = time.perf_counter()
    seconds["grid_mdp"] = t2 - t1
    policy = synthesize(mdp, FORMULA, epsilon=1e-6)
    t3 = time.perf_counter()
    seconds["synthesize"] = t3 - t2
    seconds.update({f"solver_{k}": v for k, v in policy.stats["seconds"].items()})
    with Outputs() as outputs:
        target = outputs.add("--json", str(out))
        outputs.prepare()
        t4 = time.perf_counter()
        outputs.write_json(target, policy.json_document())
        outputs.commit()
        seconds["write"] = time.perf_counter() - t4
    np.save(out.with_suffix(".values.npy"), policy.values[0])
    return {"seconds": seconds, "states": mdp.num_states, "transitions": int(mdp.transitions.nnz),
            "probability": policy.probability, "epsilon": policy.epsilon,
            "iterations": policy.stats["iterations"], "json_bytes": out.stat().st_size,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def storm(scenario: Path, out: Path, sound: bool) -> dict:
    """Storm's build (from our CSR matrix) and check of the same model."""
    sys.path.insert(0, str(HERE))
    from mdp import storm_check, storm_model

    from ltlplan.mdp.grid import grid_mdp
    from ltlplan.world.scenario import load_scenario

    mdp = grid_mdp(load_scenario(str(scenario)), cell=1.0)
    labels = {"goal": mdp.has_label("goal"), "obstacle": mdp.has_label("obstacle")}
    t0 = time.perf_counter()
    model = storm_model(mdp, labels)
    build = time.perf_counter() - t0
    del mdp, labels
    values, check = storm_check(model, sound=sound)
    np.save(out, values)
    return {"build_s": build, "check_s": check,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def worker(kind: str, scenario: str, out: str, extra: list[str]) -> None:
    if kind == "command":
        row = run_command(Path(scenario), Path(out), extra)
    elif kind == "library":
        row = library_stages(Path(scenario), Path(out), extra)
    else:
        row = storm(Path(scenario), Path(out), sound=kind == "storm-sound")
    print(json.dumps(row))


def _spawn(kind: str, scenario: Path, out: Path, extra: list[str]) -> dict:
    proc = subprocess.run([sys.executable, __file__, "--worker", kind, str(scenario), str(out), *extra],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"worker {kind} failed: {proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def measure(family: str, n: int, seed: int, rounds: int, directory: Path, extra: list[str]) -> dict:
    scenario = write_scenario(family, n, seed, directory)
    out = directory / f"{family}-{n}.json"
    command = [_spawn("command", scenario, out, extra) for _ in range(rounds)]
    library = _spawn("library", scenario, directory / f"{family}-{n}-lib.json", extra)
    ours = np.load(directory / f"{family}-{n}-lib.values.npy")
    with open(out) as fh:
        document = json.load(fh)
    json_values = np.array(document["values"], dtype=float).ravel()
    row: dict = {"family": family, "n": n, "states": library["states"],
                 "transitions": library["transitions"], "probability": library["probability"],
                 "epsilon": library["epsilon"], "iterations": library["iterations"],
                 "command_s": min(c["wall_s"] for c in command),
                 "command_peak_mb": min(c["peak_mb"] for c in command),
                 "stages": library["seconds"], "json_bytes": out.stat().st_size,
                 "json_mb_per_s": out.stat().st_size / 1e6 / library["seconds"]["write"],
                 "json_vs_library": float(np.max(np.abs(json_values - ours)))}
    for config in ("storm", "storm-sound"):
        runs = [_spawn(config, scenario, directory / f"{family}-{n}-{config}.npy", []) for _ in range(rounds)]
        values = np.load(directory / f"{family}-{n}-{config}.npy")
        row[f"{config}_build_s"] = min(r["build_s"] for r in runs)
        row[f"{config}_check_s"] = min(r["check_s"] for r in runs)
        row[f"{config}_peak_mb"] = min(r["peak_mb"] for r in runs)
        row[f"{config}_max_diff"] = float(np.max(np.abs(values - ours)))
    for config in ("storm", "storm-sound"):
        row[f"ratio_{config}"] = row["command_s"] / (row[f"{config}_build_s"] + row[f"{config}_check_s"])
    for path in directory.glob(f"{family}-{n}*"):
        if path.suffix in (".npy", ".json"):
            path.unlink()
    return row


def markdown(rows: list[dict]) -> str:
    head = ("| grid | n | states | P(start) | `ltlplan mdp --json` s | peak MB | stages s: scenario, grid, "
            "solve (certify), write | JSON MB | write MB/s | Storm sound build + check s | peak MB "
            "| ours / Storm sound | Storm default s | ours / Storm | max diff (sound, default) | ε |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        s = r["stages"]
        lines.append(
            f"| {r['family']} | {r['n']} | {r['states']:,} | {r['probability']:.4f} | {r['command_s']:.1f} "
            f"| {r['command_peak_mb']:.0f} | {s['scenario']:.1f}, {s['grid_mdp']:.1f}, "
            f"{s['synthesize']:.1f} ({s.get('solver_certify', 0.0):.2f}), {s['write']:.1f} "
            f"| {r['json_bytes'] / 1e6:.0f} | {r['json_mb_per_s']:.0f} "
            f"| {r['storm-sound_build_s']:.1f} + {r['storm-sound_check_s']:.1f} "
            f"| {r['storm-sound_peak_mb']:.0f} "
            f"| {r['ratio_storm-sound']:.2f} "
            f"| {r['storm_build_s']:.1f} + {r['storm_check_s']:.1f} | {r['ratio_storm']:.2f} "
            f"| {r['storm-sound_max_diff']:.1e}, {r['storm_max_diff']:.1e} | {r['epsilon']:.1e} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000])
    parser.add_argument("--families", nargs="+", choices=FAMILIES, default=list(FAMILIES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--json", metavar="OUT.json")
    parser.add_argument("--keep", metavar="DIR", help="write the generated maps here and keep them")
    parser.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        kind, scenario, out, *extra = args.worker
        worker(kind, scenario, out, extra)
        return 0
    extra: list[str] = []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(args.keep) if args.keep else Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        for n in args.sizes:
            for family in args.families:
                rows.append(measure(family, n, args.seed, args.rounds, directory, extra))
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(f"cpus: {os.cpu_count()}")
    print(markdown(rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
