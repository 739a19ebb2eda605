"""The study on the process pool against Dask, interleaved, as ratios (docs/performance.md, "Scaling").

    .venv/bin/python benchmarks/dask_vs_pool.py [--samples 36864] [--models ...] [--rounds 3]
        [--backends 2 dask dask-stock]
    .venv/bin/python benchmarks/dask_vs_pool.py --one-chunk MODEL [--rounds 3]

Backends: ``N`` local processes (``--workers N``), ``dask`` the LocalCluster that
``--workers dask`` starts, ``dask-stock`` a LocalCluster with Dask's default settings
(what ``--workers dask`` started before the settings of ``pyvalidate.study.backends``;
given to the study as a client). Every round runs each backend once, in a fresh Python
process, one after the other, so the load of a shared machine falls on all of them alike;
the ratios to the first backend are per round. The figures are not drawn (they do not depend
on the backend).

Columns: *start-up*, *evaluation* and *sensitivity* are the study's timings (``run.json``; the
pool starts its processes inside the evaluation, a LocalCluster before it, in *start-up*; a
``dask-stock`` cluster is started before the study and has none); the last ratio is of the
three together, the backend's share of the study. *CPU* is the CPU
time of the whole process tree of the case (the study, its workers, Dask's scheduler and
nannies), *faults* its minor page faults, both read from ``/proc`` (Linux only; empty
elsewhere).

``--one-chunk MODEL``: no Dask at all; one chunk of the default study (2048 designs) of MODEL,
evaluated three times in a fresh process, with and without the ``MALLOC_TRIM_THRESHOLD_=65536``
that Dask's nanny puts in its workers' environment (interleaved): CPU, system time and minor page
faults per chunk (``getrusage``), the mechanism of the gap.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

CASE = r"""
import json, sys, tempfile, shutil
from pyvalidate.study import load_study, run_study

def main():
    samples, models, backend = int(sys.argv[1]), sys.argv[2].split(","), sys.argv[3]
    cfg = load_study(overrides={"samples": samples, "models": models})
    out = tempfile.mkdtemp(prefix="dask-vs-pool-")
    client = cluster = None
    if backend == "dask-stock":
        from dask.distributed import Client, LocalCluster
        from pyvalidate.study.backends import default_workers
        cluster = LocalCluster(n_workers=default_workers(), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        res = run_study(cfg, out, workers=None if client else backend if backend == "dask" else int(backend),
                        client=client, progress=False, figures=False)
    finally:
        shutil.rmtree(out, ignore_errors=True)
        if client is not None:
            client.close()
            cluster.close()
    print(json.dumps({"n_designs": cfg.n_designs, "timings": res.timings, "backend": res.backend}))

if __name__ == "__main__":  # the Dask workers are spawned: they import this file
    main()
"""


ONE_CHUNK = r"""
import json, resource, sys, time
from pyvalidate.sensitivity import saltelli_sample
from pyvalidate.study import load_study
from pyvalidate.study.run import evaluate_chunk
model, reps = sys.argv[1], 3
cfg = load_study()
rows = saltelli_sample(cfg.parameters, cfg.base, cfg.seed)[:cfg.chunk_size]
evaluate_chunk(model, cfg.parameter_names, rows[:64], cfg.v_max, cfg.indices, cfg.variants)  # imports, caches
r0, c0 = resource.getrusage(resource.RUSAGE_SELF), time.process_time()
for _ in range(reps):
    evaluate_chunk(model, cfg.parameter_names, rows, cfg.v_max, cfg.indices, cfg.variants)
r1 = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"cpu": (time.process_time() - c0) / reps, "sys": (r1.ru_stime - r0.ru_stime) / reps,
                  "faults": (r1.ru_minflt - r0.ru_minflt) / reps}))
"""


def one_chunk(model: str, rounds: int) -> None:
    """One chunk of ``model`` in fresh processes, without and with Dask's MALLOC_TRIM_THRESHOLD_."""
    print(f"one chunk of {model} (2048 designs), mean of 3 per process; "
          f"started {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}")
    print("| round | MALLOC_TRIM_THRESHOLD_ | load | CPU (s) | system (s) | faults (k) |")
    print("|---:|---|---:|---:|---:|---:|", flush=True)
    for i in range(1, rounds + 1):
        for trim in (None, "65536"):
            env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
            env |= {"MALLOC_TRIM_THRESHOLD_": trim} if trim else {}
            load = os.getloadavg()[0]
            out = subprocess.run([sys.executable, "-c", ONE_CHUNK, model], env=env, capture_output=True,
                                 text=True, check=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            print(f"| {i} | {trim or 'not set'} | {load:.1f} | {r['cpu']:.2f} | {r['sys']:.2f} | "
                  f"{r['faults'] / 1e3:.0f} |", flush=True)


def _tree_usage(root: int, seen: dict[int, tuple[float, int]]) -> None:
    """Record (CPU seconds, minor faults) of ``root`` and every descendant into ``seen`` (last value kept)."""
    tick = os.sysconf("SC_CLK_TCK")
    parents: dict[int, int] = {}
    stats: dict[int, list[str]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            parents[int(entry)], stats[int(entry)] = int(fields[1]), fields
    tree, grew = {root}, True
    while grew:
        new = {pid for pid, ppid in parents.items() if ppid in tree} - tree
        tree |= new
        grew = bool(new)
    for pid in tree & stats.keys():
        f = stats[pid]  # after the command: state, ppid, ..., minflt at 7, utime 11, stime 12
        seen[pid] = ((int(f[11]) + int(f[12])) / tick, int(f[7]))


def run_case(samples: int, models: list[str], backend: str) -> dict:
    """One study in a fresh process; its timings, and the CPU and page faults of its process tree."""
    proc = subprocess.Popen([sys.executable, "-c", CASE, str(samples), ",".join(models), backend],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: dict[int, tuple[float, int]] = {}
    linux = Path("/proc/self/stat").is_file()

    def poll() -> None:
        while proc.poll() is None:
            _tree_usage(proc.pid, seen)
            time.sleep(0.2)

    poller = threading.Thread(target=poll, daemon=True)
    if linux:
        poller.start()
    out, err = proc.communicate()
    if linux:
        poller.join()
    if proc.returncode:
        raise SystemExit(f"case {samples} {backend} failed:\n{err}")
    r = json.loads(out.strip().splitlines()[-1])
    r["cpu_s"] = sum(c for c, _ in seen.values()) if linux else None
    r["faults"] = sum(f for _, f in seen.values()) if linux else None
    return r


def _backend_seconds(t: dict) -> float:
    """The backend's share of the study: its start-up, the evaluation and the Sobol estimates."""
    return t["evaluation_startup"] + t["evaluation"] + t["sensitivity"]


def _row(r: dict, label: str, base: dict | None) -> str:
    t, tb = r["timings"], (base or r)["timings"]
    ratio = t["evaluation"] / tb["evaluation"]
    both = _backend_seconds(t) / _backend_seconds(tb)
    cpu = f"{r['cpu_s']:.1f}" if r["cpu_s"] is not None else ""
    faults = f"{r['faults'] / 1e3:.0f}" if r["faults"] is not None else ""
    return (f"| {r['round']} | {label} | {r['load']:.1f} | {t['evaluation_startup']:.1f} | "
            f"{t['evaluation']:.1f} | {t['sensitivity']:.1f} | {cpu} | {faults} | {ratio:.2f} | {both:.2f} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=36864,
                    help="designs requested (default: 36864, the default study)")
    ap.add_argument("--models", nargs="+", default=["wcbm", "wcbm-cfa", "full-hands-off", "full-hands-on"],
                    help="models (default: all four)")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of all backends (default: 3)")
    ap.add_argument("--backends", nargs="+", default=["2", "dask", "dask-stock"],
                    help="worker counts, 'dask', 'dask-stock'; ratios are to the first "
                    "(default: 2 dask dask-stock)")
    ap.add_argument("--one-chunk", metavar="MODEL",
                    help="only the malloc experiment on one chunk of MODEL (no Dask)")
    args = ap.parse_args()
    if args.one_chunk:
        one_chunk(args.one_chunk, args.rounds)
        return 0
    print(f"{args.samples} designs requested; models {', '.join(args.models)}; "
          f"started {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}", flush=True)
    print("| round | backend | load | start-up (s) | evaluation (s) | sensitivity (s) | CPU (s) | faults (k) "
          f"| evaluation / {args.backends[0]} | start-up + evaluation + sensitivity / {args.backends[0]} |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|", flush=True)
    ratios: dict[str, list[tuple[float, float]]] = {b: [] for b in args.backends[1:]}
    rows = []
    for i in range(1, args.rounds + 1):
        base = None
        for b in args.backends:
            load = os.getloadavg()[0]
            r = run_case(args.samples, args.models, b) | {"round": i, "load": load, "label": b}
            base = base or r
            print(_row(r, b, base), flush=True)
            if r is not base:
                t, tb = r["timings"], base["timings"]
                ratios[b].append((t["evaluation"] / tb["evaluation"],
                                  _backend_seconds(t) / _backend_seconds(tb)))
            rows.append(r)
    for b, rs in ratios.items():
        for j, what in enumerate(("evaluation", "start-up + evaluation + sensitivity")):
            xs = [r[j] for r in rs]
            print(f"{what}, {b} / {args.backends[0]}: median {statistics.median(xs):.2f} "
                  f"(rounds: {', '.join(f'{x:.2f}' for x in xs)})")
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
