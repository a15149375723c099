"""Regenerate ``element_vendor_box.csv``: a vendor-format force table (``gap_mm,force_N``) for a
30 x 12 x 12 mm N52 box pair (face 30 x 12 mm, 12 mm thick), computed with the closed form of
:func:`nsea_control.element.box_pair_force` and rounded to 0.01 N as a vendor table would be.
It is NOT measured data; the tests use it to exercise the vendor path.

Run: ``.venv/bin/python tests/data/make_element_vendor_csv.py``
"""

from pathlib import Path

import numpy as np

from nsea_control.element import box_pair_force

gaps_mm = np.concatenate([np.arange(0, 5, 0.25), np.arange(5, 25.5, 1.0)])
force = box_pair_force(gaps_mm * 1e-3, 0.012, 0.030, 0.012, 1.45)
lines = [
    "# vendor-format repel force, two 30x12x12 mm N52 boxes (computed, closed form; not measured)",
    "gap_mm,force_N",
] + [f"{g:g},{f:.2f}" for g, f in zip(gaps_mm, force, strict=True)]
Path(__file__).with_name("element_vendor_box.csv").write_text("\n".join(lines) + "\n")
