import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

# Property-based tests are reproducible by default (the same examples on every run, so CI
# cannot fail on a draw it never made before); RODPUMP_FUZZ=long explores at random.
from hypothesis import settings  # noqa: E402

settings.register_profile("rodpump-reproducible", derandomize=True, database=None)
settings.register_profile("rodpump-explore", derandomize=False)
settings.load_profile("rodpump-explore" if os.environ.get("RODPUMP_FUZZ") == "long"
                      else "rodpump-reproducible")


@pytest.fixture(scope="session")
def seed_params():
    from rodpump.config import load_preset

    return load_preset("seed-default")


@pytest.fixture(scope="session")
def seed_result(seed_params):
    """seed-default run to periodic steady state (shared by several tests)."""
    from rodpump.simulator.simulation import simulate

    return simulate(seed_params)


@pytest.fixture
def supply_through_file(seed_params, tmp_path):
    """``supply_through_file(**fields)``: seed-default with these supply fields, written to
    a parameter file and read back (the parameters as read)."""
    from dataclasses import replace

    from rodpump.config import params_to_toml, resolve_params

    def through(**fields):
        q = replace(seed_params, supply=replace(seed_params.supply, **fields))
        f = tmp_path / "w.toml"
        f.write_text(params_to_toml(q))
        return resolve_params(None, str(f), [])

    return through
