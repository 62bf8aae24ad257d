"""Every run is reproducible: the same scenario gives bit-identical tables across runs, across
worker counts in sweeps and after a TOML round trip; Parquet files carry the package version
and the scenario."""

import polars as pl

import cranepy
from cranepy import Scenario, tomlio
from cranepy.cli import main

SC = Scenario.paper(t_end=15.0, initial={"theta1": 0.01}, slew=cranepy.Trapezoid(start=2.0, end=6.0, peak=0.3, ramp=1.2))


def test_same_scenario_same_bits():
    a, b = cranepy.simulate(SC), cranepy.simulate(SC)
    assert a.table.equals(b.table) and a.events.equals(b.events) and a.stats == b.stats


def test_toml_round_trip_same_bits(tmp_path):
    SC.to_toml(tmp_path / "s.toml")
    back = Scenario.from_toml(tmp_path / "s.toml")
    assert cranepy.simulate(back).table.equals(cranepy.simulate(SC).table)


def test_sweep_rows_same_bits_as_single_runs_and_any_workers():
    items = [SC.replace(t_end=10.0 + i) for i in range(4)]
    one = cranepy.sweep(Scenario(), scenarios=items, workers=1, progress=False, tables=True)
    two = cranepy.sweep(Scenario(), scenarios=items, workers=2, progress=False, tables=True)
    assert one[0].equals(two[0])
    for r1, r2, sc in zip(one[1], two[1], items):
        single = cranepy.simulate(sc).table
        assert r1.table.equals(single) and r2.table.equals(single)


def test_parquet_metadata_has_version_and_scenario(tmp_path):
    r = cranepy.simulate(SC)
    r.to_parquet(tmp_path / "t.parquet")
    meta = pl.read_parquet_metadata(tmp_path / "t.parquet")
    assert meta["cranepy_version"] == cranepy.__version__
    assert tomlio.loads(meta["cranepy_scenario"]) == SC
    assert pl.read_parquet(tmp_path / "t.parquet").equals(r.table)
    r.events_to_parquet(tmp_path / "e.parquet")
    assert pl.read_parquet_metadata(tmp_path / "e.parquet")["cranepy_version"] == cranepy.__version__
    # `cranepy plot` works from the table alone, with the scenario from its metadata.
    (tmp_path / "run").mkdir()
    r.to_parquet(tmp_path / "run" / "table.parquet")
    assert main(["plot", str(tmp_path / "run"), "--out", str(tmp_path / "figs")]) == 0
    assert not list(tmp_path.glob("**/*.tmp"))
