"""Checks on the CSV files the commands write."""

import csv


def assert_numeric_csv(path, text_columns=(), optional=()):
    """Every column except the named text ones parses as float.

    Empty cells only in a column that is empty throughout (a field not produced) or in an
    ``optional`` one (e.g. c_N: the sin/cos model has no constant).
    """
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows, path
    for col in rows[0]:
        if col in text_columns:
            continue
        vals = [r[col] for r in rows]
        if all(v == "" for v in vals):
            continue
        for v in vals:
            if not (v == "" and col in optional):
                float(v)  # raises on "np.float64(...)"
