"""Tables, headlines and summaries of the simulation studies' flat records (shared by the
registered studies of the report)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .registry import Table

__all__ = ["bode_table", "failures", "figures_of", "plain_summary", "records_tables",
           "sim_headline"]  # fmt: skip


def failures(summary: Mapping[str, Any], records: Sequence[Mapping[str, Any]]) -> str:
    """What did not succeed: the study's message, else its records that are not "ok"."""
    if summary.get("message"):
        return str(summary["message"])
    bad = []
    for r in records:
        if r.get("status", "ok") != "ok":
            who = r.get("plant", r.get("controller", "?"))
            level = r.get("offset_Nm", r.get("tau_ref_Nm"))
            at = f" at {level:g} Nm" if isinstance(level, int | float) else ""
            bad.append(f"{who}{at}: {r['status']}")
    return "; ".join(bad) or "see the table"


def _num(v: Any) -> Any:
    """A table cell: numpy scalars to Python, other values unchanged."""
    if isinstance(v, np.generic):
        return v.item()
    return v


def records_tables(name: str, title: str, records: Sequence[Mapping[str, Any]]) -> list:
    """Tables of a list of flat records: the scalar fields one row per record, and the list
    fields (same length, e.g. per frequency) pivoted into one row per list index."""
    records = [dict(r) for r in records]
    if not records:
        return []
    keys: list[str] = []
    for r in records:
        keys += [k for k in r if k not in keys]
    list_keys = [k for k in keys if any(isinstance(r.get(k), list | tuple) for r in records)]
    scalar_keys = [k for k in keys if k not in list_keys]
    tables = [
        Table(
            name,
            title,
            tuple(scalar_keys),
            tuple(tuple(_num(r.get(k)) for k in scalar_keys) for r in records),
        )
    ]
    if list_keys:
        axis = next((k for k in list_keys if k.startswith(("freq", "f_", "omega"))), list_keys[0])
        values = [k for k in list_keys if k != axis]
        axes = [tuple(r.get(axis) or ()) for r in records]
        if values and axes and all(np.allclose(a, axes[0]) for a in axes if len(a) == len(axes[0])):
            labels = [_record_label(r, scalar_keys) or str(i) for i, r in enumerate(records)]
            headers = [axis]
            cols = []
            for label, r in zip(labels, records, strict=True):
                for v in values:
                    seq = r.get(v)
                    if isinstance(seq, list | tuple) and len(seq) == len(axes[0]):
                        headers.append(f"{label}: {v}")
                        cols.append(seq)
            rows = tuple(
                (_num(axes[0][i]), *(_num(c[i]) for c in cols)) for i in range(len(axes[0]))
            )
            if cols:
                tables.append(
                    Table(
                        f"{name}_{values[0]}", f"{title}: {', '.join(values)}", tuple(headers), rows
                    )
                )
    return tables


_NOT_ID = frozenset({"status", "message", "reason"})
"""Text fields of a record that describe its outcome, not which scenario it is."""


def _record_label(record: Mapping[str, Any], keys: Sequence[str]) -> str:
    """``"nonlinear 9 Nm"``: the text fields and torque levels that identify a record."""
    words = [str(record[k]) for k in keys if isinstance(record.get(k), str) and k not in _NOT_ID]
    words += [
        f"{record[k]:g} Nm"
        for k in keys
        if k.endswith("_Nm")
        and isinstance(record.get(k), int | float)
        and not isinstance(record.get(k), bool)
    ]
    return " ".join(words)


def _grouped(records: Sequence[Mapping[str, Any]], group: str, value: Callable, unit: str) -> str:
    """``"a 1/2 unit, b 3/4 unit"``: ``value(record)`` per record, grouped by ``record[group]``."""
    groups: dict[str, list[str]] = {}
    for r in records:
        v = value(r)
        text = "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.3g}"
        groups.setdefault(str(r.get(group)), []).append(text)
    return ", ".join(f"{g} {'/'.join(v)} {unit}" for g, v in groups.items())


def _value(key: str, scale: float = 1.0) -> Callable[[Mapping[str, Any]], float | None]:
    """``record -> scale * record[key]``, None where missing or not a number; for lists the
    largest finite entry."""

    def get(record: Mapping[str, Any]) -> float | None:
        v = record.get(key)
        if isinstance(v, list | tuple):
            finite = [x for x in v if isinstance(x, int | float) and math.isfinite(x)]
            v = max(finite) if finite else None
        if isinstance(v, bool) or not isinstance(v, int | float):
            return None
        return scale * float(v)

    return get


def sim_headline(name: str, records: Sequence[Mapping[str, Any]]) -> str:
    """One line of key numbers of a simulation study's records."""
    if not records:
        return ""
    statuses = [r["status"] for r in records if isinstance(r.get("status"), str)]
    flags = sum(bool(r.get("hit_range_limit")) for r in records)
    bad = sum(bool(r.get("nonfinite")) or r.get("stable") is False for r in records)
    if statuses:  # the study names each scenario's outcome itself
        flags = bad = 0
        counts = {st: statuses.count(st) for st in dict.fromkeys(statuses) if st != "ok"}
    try:
        if name == "step":
            levels = "/".join(
                dict.fromkeys(f"{r['tau_from_Nm']:g}->{r['tau_to_Nm']:g}" for r in records)
            )
            text = f"rise time (10-90 %) at {levels} Nm: " + _grouped(
                records, "controller", _value("rise_time_s", 1e3), "ms"
            )
            text += "; overshoot " + _grouped(records, "controller", _value("overshoot_pct"), "%")
        elif name == "bode":
            offsets = "/".join(dict.fromkeys(f"{r['offset_Nm']:g}" for r in records))
            text = f"-3 dB bandwidth at offsets {offsets} Nm: " + _grouped(
                records, "plant", _value("bandwidth_hz"), "Hz"
            )
        else:
            refs = "/".join(dict.fromkeys(f"{r['tau_ref_Nm']:g}" for r in records))
            text = f"peak torque error at tau_ref {refs} Nm: " + _grouped(
                records, "plant", _value("error_amp_Nm"), "Nm"
            )
    except (KeyError, TypeError, ValueError):
        text = f"{len(records)} scenarios"
    if statuses and counts:
        text += "; not ok: " + ", ".join(f"{n} {st}" for st, n in counts.items())
    if flags:
        text += f"; {flags} scenario(s) reached the end of the spring's range"
    if bad:
        text += f"; {bad} scenario(s) unstable or non-finite"
    return text


def bode_table(result: Any, records: Sequence[Mapping[str, Any]]) -> Table | None:
    """Gain [dB] and phase [deg] per frequency of every plant and offset, when available."""
    try:
        f = np.asarray(result.freqs_hz, dtype=float)
        gain = np.asarray(result.gain, dtype=float).reshape(len(records), f.size)
        phase = np.asarray(result.phase_deg, dtype=float).reshape(len(records), f.size)
    except (AttributeError, TypeError, ValueError):
        return None
    keys = list(records[0])
    labels = [_record_label(r, keys) for r in records]
    headers = ["freq [Hz]"]
    headers += [f"{lab}: gain [dB]" for lab in labels]
    headers += [f"{lab}: phase [deg]" for lab in labels]
    with np.errstate(divide="ignore"):
        db = 20 * np.log10(gain)
    rows = tuple(
        (float(f[i]), *(float(v) for v in db[:, i]), *(float(v) for v in phase[:, i]))
        for i in range(f.size)
    )
    return Table(
        "bode_response", "Closed-loop torque tracking response (fundamental)", tuple(headers), rows
    )


def plain_summary(d: Mapping[str, Any]) -> dict[str, Any]:
    """A study's ``to_dict()`` without its time series: keeps records and small values."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "config":  # the report's own config, shown once on the page
            continue
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, list) and len(v) > 200 and not isinstance(v[0], dict):
            continue
        out[k] = v
    return out


def figures_of(obj: Any) -> list[Any]:
    """The figure(s) a ``plot()`` returned, as a list."""
    if obj is None:
        return []
    if isinstance(obj, Mapping):
        return [f for v in obj.values() for f in figures_of(v)]
    if isinstance(obj, list | tuple):
        return [f for v in obj for f in figures_of(v)]
    if hasattr(obj, "savefig"):
        return [obj]
    if hasattr(obj, "figure") and hasattr(obj.figure, "savefig"):  # an Axes
        return [obj.figure]
    return []
