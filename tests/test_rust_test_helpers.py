"""The Rust integration tests' shared helpers (rust/tests/common/mod.rs) stay shared and alive.

Each test target compiles the module on its own, so it allows dead code as a whole; this checks
what the compiler then cannot: every helper is used by some test target, every target that uses
one declares the module, and no target defines a helper of the module's again.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "rust" / "tests"
COMMON = TESTS / "common" / "mod.rs"

FN = re.compile(r"^pub fn (\w+)", flags=re.MULTILINE)
LOCAL_FN = re.compile(r"^fn (\w+)", flags=re.MULTILINE)


def helpers() -> list[str]:
    return FN.findall(COMMON.read_text(encoding="utf-8"))


def targets() -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(TESTS.glob("*.rs"))}


def test_every_target_file_is_a_cargo_test_target() -> None:
    cargo = (ROOT / "Cargo.toml").read_text(encoding="utf-8")
    declared = set(re.findall(r'path = "rust/tests/([\w]+\.rs)"', cargo))
    assert declared == set(targets()), "rust/tests/*.rs and Cargo.toml's [[test]] targets differ"


def test_every_shared_helper_is_used() -> None:
    names = helpers()
    assert len(names) >= 5, names
    users = {
        name: [
            f
            for f, text in targets().items()
            if re.search(rf"\b{name}\b", text) and "mod common;" in text
        ]
        for name in names
    }
    unused = [name for name, files in users.items() if not files]
    assert not unused, f"helpers of rust/tests/common no target uses: {unused}"


def test_no_target_defines_a_shared_helper_again() -> None:
    names = set(helpers())
    again = {f: sorted(names & set(LOCAL_FN.findall(text))) for f, text in targets().items()}
    again = {f: n for f, n in again.items() if n}
    assert not again, f"defined again next to rust/tests/common: {again}"
