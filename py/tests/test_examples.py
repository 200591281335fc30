"""The example scripts in py/examples run and write what they promise."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = REPO / "py" / "examples"


def test_compare_fl_lstm_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "x.png"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "compare_fl_lstm.py"), "--pair", "3", "--seed", "0", "--out", str(out)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and out.stat().st_size > 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out) in proc.stdout
    assert "FL" in proc.stdout and "LSTM_FT" in proc.stdout
