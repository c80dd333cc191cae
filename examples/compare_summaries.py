"""Checks that two batch summaries (CSV) hold the same rows: the same files in the same order,
numbers equal as float64, the same warnings and errors. Used by .ci/run on the dask example.

    python examples/compare_summaries.py A.csv B.csv
"""

import csv
import sys


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    a, b = rows(sys.argv[1]), rows(sys.argv[2])
    assert len(a) == len(b), f"{len(a)} rows vs {len(b)}"
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys(), (ra.keys(), rb.keys())
        for k in ra:
            x, y = ra[k], rb[k]
            if k in ("file", "warnings", "suspect", "error") or x == "" or y == "":
                assert x == y, f"{ra['file']} {k}: {x!r} vs {y!r}"
            else:
                assert float(x) == float(y), f"{ra['file']} {k}: {x} vs {y}"
    print(f"same summary: {len(a)} rows")


if __name__ == "__main__":
    main()
