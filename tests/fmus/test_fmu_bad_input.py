"""Bad calls into a built FMU: each returns fmi2Error with a log message, never a crash."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).parent / "fmi_scripts" / "bad_calls.py"
FMI2_ERROR = 3


@pytest.fixture(scope="module")
def cases(jeffcott_fmu):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(jeffcott_fmu)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"probe process died ({proc.returncode}):\n{proc.stderr}"
    out = {}
    for line in proc.stdout.splitlines():
        d = json.loads(line)
        out[d["case"]] = d
    assert "done" in out, proc.stdout + proc.stderr
    return out, proc.stderr


@pytest.mark.parametrize("name, pattern", [
    ("nan_input", "fx: expected a finite value, found nan"),
    ("inf_input", "fx: expected a finite value, found inf"),
    ("unknown_vr_get", "unknown value reference 99999"),
    ("unknown_vr_set", "unknown value reference 99999"),
    ("zero_step", "expected a step size > 0, found 0"),
    ("negative_step", "expected a step size > 0, found -0.001"),
    ("wrong_time", "expected communication point 0 but was 1"),
    ("set_output", "is an output and cannot be set"),
    ("null_pointer", "vr or value is NULL"),
    ("dostep_before_init", "fmi2DoStep: not allowed in state instantiated"),
    ("exit_init_before_enter", "not allowed in state instantiated"),
    ("huge_step", "state became non-finite"),
    ("dostep_after_error", "not allowed after an error"),
])
def test_bad_call_is_an_error_with_a_message(cases, name, pattern):
    out, _ = cases
    assert out[name]["status"] == FMI2_ERROR
    assert any(pattern in m for m in out[name]["messages"]), out[name]["messages"]


def test_rejected_calls_leave_the_instance_usable(cases):
    out, _ = cases
    assert out["good_step_after_errors"]["status"] == 0
    assert out["reset_after_error"]["status"] == 0


def test_free_twice_and_use_after_free(cases):
    out, _ = cases
    assert any("already freed" in m for m in out["free_twice"]["messages"])
    assert out["dostep_after_free"]["status"] == FMI2_ERROR
    assert any("already freed" in m for m in out["dostep_after_free"]["messages"])
