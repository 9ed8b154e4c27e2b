"""Shared helpers: build the fixtures, run the master, read its results."""
import csv
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def build(fixtures: Path) -> Path:
    """Builds the master CLI and writes the fixture FMUs/scenes; returns the CLI path."""
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "master", "--bin", "master", "--example", "make_fixtures"],
                   cwd=ROOT, check=True)
    subprocess.run([str(TARGET / "release" / "examples" / "make_fixtures"), str(fixtures)], check=True)
    return TARGET / "release" / "master"


def run_master(exe: Path, scene: Path, out: Path, *args: str) -> dict:
    subprocess.run([str(exe), "run", "--quiet", "--out", str(out), *args, str(scene)], check=True,
                   stderr=subprocess.DEVNULL)
    return read_csv(out / "results.csv")


def read_csv(path: Path) -> dict:
    """results.csv -> {column name without unit: [floats]}."""
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.rsplit(" [", 1)[0] for h in rows[0]]
    cols = {n: [] for n in names}
    for r in rows[1:]:
        for n, v in zip(names, r):
            cols[n].append(float(v))
    return cols
