"""The main job: `multirate reproduce` end to end, its claims, and its refusals."""

import json

import numpy as np
import pytest
from multirate.report import OUTPUT_FILES
from multirate.reproduce import ReproduceConfig, reproduce, seek_table

from multirate import hdd
from multirate.cli import main


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "results"
    assert main(["reproduce", "--out", str(out), "--seeks", "20", "--quiet"]) == 0
    return out


def test_writes_every_file(small_run):
    names = sorted(p.name for p in small_run.iterdir())
    assert names == sorted(OUTPUT_FILES)
    for name in OUTPUT_FILES:
        assert (small_run / name).stat().st_size > 100, name
    t3 = json.loads((small_run / "table3.json").read_text())
    for cond in ("A", "B"):
        for method in ("PTC", "ZPETC", "Conventional"):
            entry = t3[cond][method]
            assert {"mean_ms", "mean_Ts", "std_Ts", "paper_ms", "paper_Ts"} <= set(entry)
            assert entry["mean_ms"] == pytest.approx(entry["mean_Ts"] * hdd.SAMPLING_PERIOD * 1e3)
        assert t3[cond]["Conventional"]["approximation"] is True
    assert t3["A"]["PTC"]["paper_Ts"] == 3.17 and t3["B"]["ZPETC"]["paper_Ts"] == 9.57
    report = (small_run / "report.html").read_text()
    for needle in (
        "fig8.png",
        "fig9.png",
        "fig11.png",
        "Sensitivity to the assumed resonance",
        "Where and why the simulation differs",
        "3.17",
        "3.77",
        "8.66",
        "9.57",
    ):
        assert needle in report
    assert "| A | PTC |" in (small_run / "table3.md").read_text()
    assert (small_run / "table3.csv").read_text().count("\n") == 9  # header + 2 x 4 methods
    assert not list(small_run.parent.glob(".results.partial-*"))


def test_figures_are_real_pngs(small_run):
    for name in ("fig8.png", "fig9.png", "fig11.png"):
        head = (small_run / name).read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def study():
    return reproduce(ReproduceConfig(seeks=30, sensitivity_seeks=10))


def test_nominal_ptc_is_exact_at_the_evaluation_instants(study):
    assert study.ptc_tracking_error < 1e-9
    g = study.command["PTC (evaluation instants)"]
    assert np.max(np.abs(g - 1)) < 1e-9


def test_following_mode_claims(study):
    checks = study.following["checks"]
    for N in (2, 4):
        assert checks[f"A, N={N}"]["evaluation_instants"] < 1e-9  # ~0 at the M instants
    single = checks["A, single-rate"]
    assert single["samples"] < 1e-9 < 1e-6 < single["between"]  # exact only at the samples
    assert checks["A, N=4"]["between"] < checks["A, N=2"]["between"] < single["between"]
    for key, c in checks.items():
        assert c["actual_stable"], key
        assert 400 < c["crossover_hz"] < 600, key


def test_ptc_seeks_faster_on_the_continuous_response(study):
    """Condition A under the documented assumptions; both conditions without the resonance.

    With the assumed 2.7 kHz mode (residue -0.3) condition B is the other way round:
    PTC's sharper input rings the mode past the 0.4 um band (see the report). Sampled
    seek times for A tie at 3 T_s: the drive's samples cannot resolve the difference.
    """
    t = study.table3
    assert t["A"]["PTC"].fine_mean_Ts < t["A"]["ZPETC"].fine_mean_Ts
    # both feedforward designs beat settling by feedback alone, as in the paper
    for cond in ("A", "B"):
        assert t[cond]["ZPETC"].mean_Ts < t[cond]["Conventional"].mean_Ts
        assert t[cond]["PTC"].mean_Ts < t[cond]["Conventional"].mean_Ts
    # PTC designed on the resonant model removes the ringing that costs condition B
    assert t["B"]["PTC, resonance model"].fine_mean_Ts < t["B"]["PTC"].fine_mean_Ts
    assert t["B"]["PTC, resonance model"].fine_mean_Ts < t["B"]["ZPETC"].fine_mean_Ts
    no_res = seek_table(ReproduceConfig(seeks=40, resonance={"kappa": 0.0}))
    for cond in ("A", "B"):
        assert no_res[cond]["PTC"].fine_mean_Ts < no_res[cond]["ZPETC"].fine_mean_Ts, cond
        assert no_res[cond]["PTC"].settled == 1.0


def test_monte_carlo_is_seeded_and_paired():
    a = seek_table(ReproduceConfig(seeks=8, seed=3))
    b = seek_table(ReproduceConfig(seeks=8, seed=3))
    np.testing.assert_array_equal(a["B"]["PTC"].samples_Ts, b["B"]["PTC"].samples_Ts)
    c = seek_table(ReproduceConfig(seeks=8, seed=4))
    assert not np.array_equal(a["B"]["PTC"].samples_Ts, c["B"]["PTC"].samples_Ts)


def test_refuses_a_non_empty_folder_unless_forced(tmp_path, capsys):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--out", str(out), "--seeks", "2", "--quiet"])
    assert info.value.code == 2
    assert "is not empty; refusing to overwrite it (use --force" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "keep me"
    assert main(["reproduce", "--out", str(out), "--seeks", "2", "--quiet", "--force"]) == 0
    assert not (out / "mine.txt").exists() and (out / "report.html").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]  # no temporary leftovers


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seeks", "0"], "--seeks must be an integer >= 1; got 0"),
        (["--seeks", "-5"], "--seeks must be an integer >= 1; got -5"),
        (["--zeta", "0"], "--zeta must be > 0; got 0.0"),
    ],
)
def test_bad_arguments_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--out", str(out), *args])
    assert info.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_unusable_out_paths_exit_2(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--out", str(f), "--seeks", "2"])
    assert info.value.code == 2 and "exists and is not a folder" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["reproduce", "--out", str(f / "sub"), "--seeks", "2"])
    assert info.value.code == 2 and "does not exist" in capsys.readouterr().err


def test_nothing_half_written_when_a_step_fails(tmp_path, monkeypatch):
    import multirate.report as report

    def boom(rep, folder):
        (folder / "table3.json").write_text("{}")
        raise RuntimeError("disk full")

    monkeypatch.setattr(report, "write_outputs", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="disk full"):
        main(["reproduce", "--out", str(out), "--seeks", "2", "--quiet"])
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
