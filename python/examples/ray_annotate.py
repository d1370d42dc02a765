#!/usr/bin/env python3
"""Annotate a mesh collection with gpsym on Ray: one task per mesh, results streamed to a JSON
Lines file (optionally Parquet) and a merged BOP models_info.json.

    python ray_annotate.py MESHES_DIR [MORE_PATHS...] --out OUT_DIR            # local Ray
    python ray_annotate.py MESHES_DIR --out OUT_DIR --address auto             # a running cluster
    python ray_annotate.py MESHES_DIR --out OUT_DIR --address ray://head:10001 --validate
    python ray_annotate.py MESHES_DIR --out OUT_DIR --no-ray                   # one process

Outputs in OUT_DIR:
- ``analyze.jsonl``: one line per mesh, exactly ``gpsym analyze --jsonl``'s lines (the report
  of docs/report-schema.md, or ``{"source", "error"}`` for a mesh that cannot be used), in
  completion order; with ``--validate`` also ``validate.jsonl`` (``gpsym validate --jsonl``);
- ``models_info.json``: BOP models_info.json of every mesh that succeeded (ids from
  ``obj_NNNNNN`` names, else 1-based positions in the sorted inputs, as the CLI numbers them);
- ``analyze.parquet`` with ``--parquet`` (needs pyarrow): source, category, unit, diameter,
  error and the report as JSON text.

How it scales: each mesh is one Ray task (1 CPU, the Rust code on one thread, so a node runs as
many tasks as it has CPUs); at most ``--max-in-flight`` tasks are pending, so the driver's memory
is bounded whatever the collection size, and each task holds one mesh. A task whose worker dies
is retried (``--max-retries``); a mesh that gpsym rejects is an error line, not a retry. The
workers read the meshes by path: on a cluster the collection must be on a shared file system
(or pass paths every node can read).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional

import gpsym


def annotate(path: str, validate: bool, samples: int) -> Dict[str, Any]:
    """One mesh: the analyze line, its BOP entry, and the validate line if asked for."""
    try:
        a = gpsym.Analysis.from_file(path)
    except gpsym.GpsymError as e:
        err = {"source": path, "error": str(e)}
        return {"analyze": err, "validate": err if validate else None, "bop": None}
    out: Dict[str, Any] = {"analyze": a.to_dict(), "bop": a.bop, "validate": None}
    if validate:
        try:
            out["validate"] = gpsym.validate(a, samples=samples)
        except gpsym.GpsymError as e:
            out["validate"] = {"source": path, "error": str(e)}
    return out


def object_ids(files: List[str]) -> Dict[str, int]:
    """The CLI's BOP object ids: the number of ``obj_NNNNNN``, else the 1-based position."""
    ids = {}
    for i, f in enumerate(files):
        stem = Path(f).stem
        digits = stem[4:] if stem.startswith("obj_") else ""
        ids[f] = int(digits) if digits.isdigit() else i + 1
    return ids


class Writer:
    """Streams result lines to the JSONL files, flushed per line; collects the BOP entries."""

    def __init__(self, out: Path, files: List[str], validate: bool) -> None:
        out.mkdir(parents=True, exist_ok=True)
        self.analyze = open(out / "analyze.jsonl", "w", encoding="utf-8")
        self.validate = open(out / "validate.jsonl", "w", encoding="utf-8") if validate else None
        self.ids = object_ids(files)
        self.models_info: Dict[int, Any] = {}
        self.rows: List[Dict[str, Any]] = []
        self.errors = 0

    def add(self, r: Dict[str, Any]) -> None:
        a = r["analyze"]
        self.analyze.write(json.dumps(a) + "\n")
        self.analyze.flush()
        if self.validate is not None:
            self.validate.write(json.dumps(r["validate"]) + "\n")
            self.validate.flush()
        if "error" in a:
            self.errors += 1
        else:
            self.models_info[self.ids[a["source"]]] = r["bop"]
        self.rows.append(
            {
                "source": a["source"],
                "category": a.get("category"),
                "unit": a.get("unit"),
                "diameter": a.get("diameter"),
                "error": a.get("error"),
                "report": None if "error" in a else json.dumps(a),
            }
        )

    def close(self, out: Path, parquet: bool) -> None:
        self.analyze.close()
        if self.validate is not None:
            self.validate.close()
        info = {str(k): self.models_info[k] for k in sorted(self.models_info)}
        tmp = out / ".models_info.json.tmp"
        tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
        os.replace(tmp, out / "models_info.json")
        if parquet:
            import pyarrow as pa
            import pyarrow.parquet as pq

            pq.write_table(pa.Table.from_pylist(self.rows), out / "analyze.parquet")


def run_local(files: Iterable[str], w: Writer, validate: bool, samples: int) -> None:
    for f in files:
        w.add(annotate(f, validate, samples))


def run_ray(files: List[str], w: Writer, args: argparse.Namespace) -> None:
    import ray

    # One Rust thread per task: Ray gives each task one CPU.
    env = {"env_vars": {"RAYON_NUM_THREADS": str(args.threads_per_task)}}
    if args.address:
        ray.init(address=args.address, runtime_env=env)
    else:
        ray.init(num_cpus=args.num_cpus, runtime_env=env, include_dashboard=False)
    task = ray.remote(num_cpus=args.threads_per_task, max_retries=args.max_retries)(annotate)
    window = args.max_in_flight or 4 * max(1, int(ray.cluster_resources().get("CPU", 1)))
    pending = []
    todo = iter(files)
    try:
        while True:
            while len(pending) < window:
                f = next(todo, None)
                if f is None:
                    break
                pending.append(task.remote(f, args.validate, args.samples))
            if not pending:
                break
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                w.add(ray.get(ref))
    finally:
        ray.shutdown()


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("inputs", nargs="+", help="mesh files or directories (searched recursively)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
    p.add_argument("--no-ray", action="store_true", help="run in this process, one mesh at a time")
    p.add_argument("--validate", action="store_true", help="also validate A(M)GPD over SO(3)")
    p.add_argument("--samples", type=int, default=100_000, help="SO(3) samples for --validate")
    p.add_argument("--parquet", action="store_true", help="also write analyze.parquet (pyarrow)")
    p.add_argument("--threads-per-task", type=int, default=1)
    p.add_argument("--max-retries", type=int, default=3, help="retries of a task whose worker died")
    p.add_argument("--max-in-flight", type=int, default=0, help="pending tasks (default 4 x CPUs)")
    args = p.parse_args(argv)

    t0 = time.perf_counter()
    files = gpsym.find_meshes(args.inputs)
    w = Writer(args.out, files, args.validate)
    if args.no_ray:
        run_local(files, w, args.validate, args.samples)
    else:
        run_ray(files, w, args)
    w.close(args.out, args.parquet)
    dt = time.perf_counter() - t0
    print(
        f"{len(files)} meshes in {dt:.1f} s ({60 * len(files) / dt:.1f} meshes/min), "
        f"{w.errors} error(s); wrote {args.out}",
        file=sys.stderr,
    )
    return 1 if w.errors else 0


if __name__ == "__main__":
    sys.exit(main())
