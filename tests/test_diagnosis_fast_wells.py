"""Near-resonant wells for the card model (scripts/diagnosis_fast_wells.py, train --extra-data)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPEC = importlib.util.spec_from_file_location("diagnosis_fast_wells",
                                              ROOT / "scripts" / "diagnosis_fast_wells.py")
FW = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(FW)


def test_gear_ratio_scaling_reaches_the_frequency_ratio(seed_params):
    # the crank speed is proportional to 1 / gear ratio (motor slip aside): scaling the
    # ratio by N / (r N_0) runs the unit at r N_0 within the slip change
    from rodpump.simulator.simulation import simulate

    p, N0 = FW.at_frequency_ratio(seed_params, 0.2)
    N = simulate(p, record_all=False).summary.spm
    assert N / N0 == pytest.approx(0.2, rel=0.03)


def test_fast_well_ids_stay_apart_from_population_wells():
    assert FW.fast_well_id(31, 0) != FW.fast_well_id(32, 0)
    assert FW.fast_well_id(31, 5) >= 900_000_000


def test_train_extra_data_bad_path_one_line(tmp_path):
    import pickle

    data = tmp_path / "set.pkl"
    data.write_bytes(pickle.dumps([{"state": "normal", "well_id": i} for i in range(12)]))
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", "train", "--data",
                        str(data), "--out", str(tmp_path / "m.json.gz"), "--source",
                        "card", "--extra-data", str(tmp_path / "nope.pkl")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"rodpump: error: --extra-data = {str(tmp_path / 'nope.pkl')!r} does not exist"]
