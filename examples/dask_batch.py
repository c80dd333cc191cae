"""A folder of records on a distributed engine: the summary of ``gyrofree batch``, computed by
dask.distributed workers through the Python package. The same code runs on a real cluster (give
``--scheduler`` the scheduler's address); without one it starts a LocalCluster.

    pip install ./crates/gyrofree-py "dask[distributed]"
    python examples/dask_batch.py --array A.json --out summary.csv RECORDS_DIR [--workers 2]

Each task reads one file, reconstructs it and computes its measures; a record that fails gives a
row with its error, as in ``gyrofree batch``. Rows come back in input order (file names sorted).
No scheduler of ours: dask ships the work and collects the rows.
"""

import argparse
import csv
import pathlib

import numpy as np

COLUMNS = [
    "file", "samples", "rate_hz", "duration_s", "pla_g", "pla_t", "prv", "prv_t", "pra", "pra_t",
    "hic15", "hic15_t1", "hic15_t2", "hic36", "bric", "damage", "quality_max", "sign_margin",
    "warnings", "suspect", "error",
]


def summarise(array_path: str, path: str) -> dict:
    """One record's summary row (runs on a worker; the array is read there, once per task)."""
    import gyrofree as gf

    row = {c: "" for c in COLUMNS}
    row["file"] = path
    try:
        array = gf.Array.from_json(array_path)
        t, m = gf.read_data(array, path)
        kin = gf.reconstruct(array, t, m)
        meas = gf.metrics(kin, array=array)
        n = len(t)
        row.update(
            samples=n,
            rate_hz=(n - 1) / (t[-1] - t[0]),
            duration_s=t[-1] - t[0],
            pla_g=meas["pla_g"], pla_t=meas["pla_time"], prv=meas["prv"], prv_t=meas["prv_time"],
            pra=meas["pra"], pra_t=meas["pra_time"], hic15=meas["hic15"],
            hic15_t1=meas["hic15_t1"], hic15_t2=meas["hic15_t2"], hic36=meas["hic36"],
            bric=meas["bric"], damage=meas["damage"],
            quality_max=float(np.max(kin.quality)),
            sign_margin=kin.diagnostics["sign_margin"],
        )
        row["warnings"] = "; ".join(w for w in kin.diagnostics["warnings"] if "ill-conditioned" not in w)
        row["suspect"] = kin.diagnostics["suspect"] or ""
    except gf.InputError as e:
        row["error"] = str(e)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--array", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", help="address of an existing dask scheduler")
    ap.add_argument("inputs", nargs="+")
    args = ap.parse_args()
    files = []
    for p in map(pathlib.Path, args.inputs):
        files.extend(sorted(str(f) for f in p.glob("*.csv")) if p.is_dir() else [str(p)])

    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(summarise, [args.array] * len(files), files)
        rows = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})
    failed = sum(1 for r in rows if r["error"])
    print(f"{len(rows)} records, {failed} failed -> {args.out}")


if __name__ == "__main__":
    main()
