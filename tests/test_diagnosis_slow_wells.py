"""Slow, well-damped wells for the card model (scripts/diagnosis_slow_wells.py)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
SPEC = importlib.util.spec_from_file_location("diagnosis_slow_wells",
                                              ROOT / "scripts" / "diagnosis_slow_wells.py")
SW = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(SW)


def test_slow_wells_have_the_requested_frequency_ratio_and_damping():
    # the drawing, checked on the simulated rows: the crank speed measured in the run over
    # the string's first mode recomputed from the row's own parameters (not the script's
    # N_0), the Gibbs factor read back from the parameters, the SPM floor
    from rodpump.config import params_from_dict
    from rodpump.states.population import first_mode_spm

    nn0, damping, min_spm = (0.05, 0.10), (0.4, 0.7), 2.5
    rows, failed = SW.slow_samples(4, 77, nn0, damping, per_well=1, min_spm=min_spm,
                                   progress=False)
    assert len(rows) >= 2, failed
    for r in rows:
        p = params_from_dict(json.loads(r["params"]))
        N0 = first_mode_spm(p.rods.tapers, p.fluid.density_kgm3)
        # within the motor slip change between the normal run that set the gear ratio and
        # the faulty state's run
        assert nn0[0] * 0.93 <= r["spm"] / N0 <= nn0[1] * 1.07
        assert r["spm"] >= min_spm * 0.93
        assert damping[0] <= p.rods.damping_factor <= damping[1]
        assert r["well_id"] >= 910_000_000
    # other wells than the population's: the default draw is 0.04-0.4 plus Couette
    assert len({r["well_id"] for r in rows}) == len(rows)


def test_slow_well_ids_stay_apart_from_fast_wells():
    from diagnosis_fast_wells import fast_well_id

    assert SW.slow_well_id(41, 0) != fast_well_id(41, 0)
    assert SW.slow_well_id(41, 3) != SW.slow_well_id(42, 3)


@pytest.mark.parametrize("args, msg", [
    (["--nn0", "0.2,0.1"], "--nn0"), (["--damping", "x"], "--damping"),
    (["--per-well", "0"], "--per-well"), (["--min-spm", "-1"], "--min-spm")])
def test_bad_options_one_line(tmp_path, args, msg):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "diagnosis_slow_wells.py"),
                        "--out", str(tmp_path / "x.pkl"), *args],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert msg in r.stderr.strip().splitlines()[-1]
