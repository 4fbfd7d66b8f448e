"""Fuzzing of the case parser (long: ``pytest -m slow``).

Mutations of the shipped cases (values replaced by numbers of every size, NaN, inf,
strings, booleans, arrays and tables; lines deleted, duplicated, truncated or joined;
random bytes inserted) must each either parse, validate and mesh, or be refused with
``voxrs.CaseError`` / ``voxrs.MeshError`` whose message names a field or the file. Any
other exception, a panic (``PanicException``) or a crash fails the test. The run is
seeded and lasts ``VOXRS_FUZZ_SECONDS`` (default 180 s); what it found is in
``docs/errors.md``.
"""

from __future__ import annotations

import os
import random
import re
import time
from pathlib import Path

import pytest
import voxrs
from voxrs import _core

ROOT = Path(__file__).resolve().parent.parent
CASES = sorted((ROOT / "cases").glob("*.toml"))

VALUES = [
    "0",
    "-0.0",
    "1",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "0.5",
    "2.9",
    "100000",
    "3.0e3",
    '"x"',
    '""',
    '"story2008_a"',
    '"../../etc/passwd"',
    '"cases"',
    "true",
    "false",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "1979-05-27",
    '"\\u00e9"',
    "0x10",
    "1_000",
]


def mutate(rng: random.Random, text: str) -> str:
    lines = text.splitlines()
    for _ in range(rng.randint(1, 4)):
        k = rng.randrange(len(lines))
        op = rng.random()
        line = lines[k]
        m = re.match(r"^(\s*[A-Za-z_][\w.]*\s*=\s*)([^#]*?)(\s*(#.*)?)$", line)
        if m and op < 0.6:
            value = rng.choice(VALUES)
            if rng.random() < 0.3:
                value = repr(rng.uniform(-10, 10) * 10 ** rng.randint(-8, 8))
            lines[k] = m.group(1) + value + m.group(3)
        elif op < 0.7:
            del lines[k]
            if not lines:
                lines = [""]
        elif op < 0.8:
            lines.insert(k, line)
        elif op < 0.9:
            lines[k] = line[: rng.randint(0, len(line))]
        else:
            junk = "".join(chr(rng.randint(1, 0x2FF)) for _ in range(rng.randint(1, 8)))
            lines[k] = line + junk
    return "\n".join(lines) + "\n"


@pytest.mark.slow
def test_fuzzed_case_files_are_refused_cleanly_or_build():
    seconds = float(os.environ.get("VOXRS_FUZZ_SECONDS", "180"))
    rng = random.Random(13)
    texts = [p.read_text() for p in CASES]
    stats = {"tried": 0, "valid": 0, "case_error": 0, "mesh_error": 0}
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        text = mutate(rng, rng.choice(texts))
        stats["tried"] += 1
        try:
            data = _core.CaseData.parse(text, "fuzz.toml", str(ROOT / "cases"))
        except voxrs.CaseError as e:
            stats["case_error"] += 1
            msg = str(e)
            assert msg.startswith(("case field '", "case file fuzz.toml", "cannot read")), msg
            assert "internal error" not in msg, (msg, text)
            continue
        stats["valid"] += 1
        # Meshing is the costly part: build one valid case in four.
        if rng.random() < 0.25:
            try:
                _core.build_phonation_meshes(data)
            except voxrs.MeshError as e:
                stats["mesh_error"] += 1
                assert "internal error" not in str(e), (str(e), text)
    print(f"fuzzed case files in {seconds:.0f} s: {stats}")
    assert stats["tried"] > 0 and stats["case_error"] > 0
