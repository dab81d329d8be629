"""Fresh crowds: ``sweep --seeds A:B`` runs the seeds A to B - 1, and crowds of different
sizes drawn from one seed are nested."""

import json
import sqlite3
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from crowdwalk.sims import EpisodeConfig
from crowdwalk.sims.cli import main as cli
from crowdwalk.sims.scenario.config import scenario_crowd
from crowdwalk.sims.study.grid import Grid, seed_range


def test_a_grid_of_fresh_seeds() -> None:
    grid = Grid(M=[1, 8], Z=[8], pos_unc=[0.0], vel_unc=[0.0], phase=[0], crowds=3,
                first_seed=100)
    assert list(grid.seeds) == [100, 101, 102]
    assert sorted({c.seed for c in grid.configs()}) == [100, 101, 102]
    assert len(grid.configs()) == 6


def test_seed_ranges() -> None:
    assert seed_range("100:103") == range(100, 103)
    for bad in ("5:5", "7:3", "x", "3", "-1:4", "1:b"):
        with pytest.raises(ValueError, match=r"^seeds: expected A:B with 0 <= A < B"):
            seed_range(bad)


def test_sweep_with_seeds_runs_those_crowds(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setattr(cli, "executor_factory", lambda *a: lambda: ThreadPoolExecutor(1))
    db = tmp_path / "s.sqlite"
    code = cli.main(["-q", "sweep", "--M", "4", "--Z", "8", "--seeds", "200:202",
                     "--duration", "1", "--db", str(db)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["ran"] == 2
    con = sqlite3.connect(db)
    assert sorted(r[0] for r in con.execute("SELECT seed FROM episodes")) == [200, 201]
    con.close()


@pytest.mark.parametrize(("argv", "message"), [
    (["--seeds", "5:5"], "crowdwalk sweep: --seeds: expected A:B with 0 <= A < B (the seeds "
                         "A to B - 1), received '5:5'"),
    (["--seeds", "0:3", "--crowds", "3"],
     "crowdwalk sweep: --seeds: expected either --seeds or --crowds, received both"),
])
def test_bad_seeds(tmp_path: Path, capsys, argv, message) -> None:
    db = tmp_path / "s.sqlite"
    code = cli.main(["sweep", "--M", "4", "--Z", "8", *argv, "--db", str(db)])
    captured = capsys.readouterr()
    assert code == 2 and captured.err == message + "\n" and captured.out == ""
    assert list(tmp_path.iterdir()) == []


def test_crowds_of_one_seed_are_nested() -> None:
    """The Z = 8 crowd of a seed is the first 8 people of its Z = 16 and Z = 32 crowds."""
    small = scenario_crowd(EpisodeConfig(Z=8, seed=5))
    for z in (16, 32):
        big = scenario_crowd(EpisodeConfig(Z=z, seed=5))
        np.testing.assert_array_equal(big.positions_m[:8], small.positions_m)
        np.testing.assert_array_equal(big.velocities_mps[:8], small.velocities_mps)
