"""What the command line writes: the folder checked first, atomic files, no collisions, nothing
outside the folder, stale files of an earlier run removed and reported (issue 13, item 6)."""

import json
import os

import numpy as np
import pytest

import offshore_crane as oc
from campaign_files import campaign_text
from offshore_crane import cli, reproduce
from offshore_crane.io.files import write_atomic
from offshore_crane.studies.reproduce import MANIFEST

RUN = """
[[run]]
label = "{label}"
controller = {{ kind = "tp-smc" }}
"""


def scenario(tmp_path, *labels, extra=""):
    path = tmp_path / "mine.toml"
    path.write_text(
        'title = "test"\nduration = 0.5\ndt = 0.005\n' + extra + "".join(RUN.format(label=l) for l in labels)
    )
    return path


def simulate(path, out, *options):
    return cli.main(["simulate", str(path), "--out", str(out), *options])


@pytest.fixture
def no_runs(monkeypatch):
    """Fails the test if any simulation starts: the checks must come first."""

    def refuse(*args, **kwargs):
        raise AssertionError("a simulation ran before the output folder was checked")

    monkeypatch.setattr(reproduce, "run_loaded", refuse)


def test_an_output_folder_that_is_a_file_is_refused_before_anything_runs(tmp_path, capsys, no_runs):
    out = tmp_path / "taken"
    out.write_text("mine")
    assert simulate(scenario(tmp_path, "A"), out) == 1
    assert f"{out}: the output folder is a file" in capsys.readouterr().err
    assert out.read_text() == "mine"


def test_an_output_folder_that_cannot_be_created_is_refused_before_anything_runs(tmp_path, capsys, no_runs):
    (tmp_path / "file").write_text("")
    assert simulate(scenario(tmp_path, "A"), tmp_path / "file" / "sub") == 1
    assert "the output folder cannot be created: Not a directory" in capsys.readouterr().err


@pytest.mark.parametrize("labels", [("TP-SMC", "TP_SMC"), ("TP-SMC", "tp smc")])
def test_labels_that_clean_to_one_file_name_are_refused(tmp_path, capsys, no_runs, labels):
    assert simulate(scenario(tmp_path, *labels), tmp_path / "out") == 1
    err = capsys.readouterr().err
    assert f"the run {labels[0]!r} of {tmp_path / 'mine.toml'} and the run {labels[1]!r}" in err
    assert "would both be written to runs/mine__tp_smc.csv" in err.lower()
    assert not (tmp_path / "out").exists()


def test_figures_that_share_a_name_are_refused(tmp_path, capsys, no_runs):
    path = scenario(
        tmp_path, "A", extra='figure = "ship"\nship_figure = "SHIP"\n[ship]\nkind = "sea-state"\ncode = 3\n'
    )
    assert simulate(path, tmp_path / "out", "--plot") == 1
    assert "the figure of" in capsys.readouterr().err


def test_a_figure_outside_the_folder_is_refused(tmp_path, capsys, no_runs):
    assert (
        simulate(scenario(tmp_path, "A", extra='figure = "../escaped_fig"\n'), tmp_path / "out", "--plot")
        == 1
    )
    assert "figure = '../escaped_fig': must be a plain file name" in capsys.readouterr().err
    assert not list(tmp_path.glob("escaped_fig*"))


def test_a_runs_folder_that_links_outside_is_refused(tmp_path, capsys, no_runs):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "runs").symlink_to(elsewhere)
    assert simulate(scenario(tmp_path, "A"), out, "--overwrite") == 1
    assert "runs/mine__A.csv: would be written outside the output folder" in capsys.readouterr().err
    assert not list(elsewhere.iterdir())


def test_a_second_run_replaces_its_files_removes_its_stale_ones_and_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    assert simulate(scenario(tmp_path, "A", "B"), out) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] is True
    assert sorted(manifest["files"]) == [
        "mine.mat",
        "mine_metrics.json",
        "runs/mine__A.csv",
        "runs/mine__B.csv",
    ]
    capsys.readouterr()
    assert simulate(scenario(tmp_path, "A"), out) == 0
    printed = capsys.readouterr().out
    assert "replaced 3 file(s) in" in printed and "runs/mine__A.csv" in printed
    assert "removed 1 file(s) of the earlier run that this run does not write: runs/mine__B.csv" in printed
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["mine__A.csv"]
    assert set(json.loads((out / "mine_metrics.json").read_text())["mine"]["runs"]) == {"A"}
    # No temporary file is left behind, and the files have the usual permissions.
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    mask = os.umask(0)
    os.umask(mask)
    assert (out / "mine_metrics.json").stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_second_scenario_keeps_the_first_ones_files_unless_clean(tmp_path, capsys):
    # Two scenarios simulated into one folder: each writes its CSVs, its figure and its data
    # files named after it, and the second leaves the first one's alone (issue 19).
    first, second = tmp_path / "first.toml", tmp_path / "second.toml"
    scenario(tmp_path, "A", extra='figure = "first"\n').rename(first)
    scenario(tmp_path, "A", extra='figure = "second"\n').rename(second)
    out = tmp_path / "out"
    assert simulate(first, out, "--plot") == 0
    capsys.readouterr()
    assert simulate(second, out, "--plot") == 0
    assert "kept 4 file(s) of other scenarios (--clean removes them)" in capsys.readouterr().out
    expected = {
        "first.png", "first.mat", "first_metrics.json", "runs/first__A.csv",
        "second.png", "second.mat", "second_metrics.json", "runs/second__A.csv",
    }  # fmt: skip
    assert {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.name != MANIFEST} == expected
    manifest = json.loads((out / MANIFEST).read_text())
    assert set(manifest["files"]) == expected and manifest["owners"]["first.png"] == "first"
    # A rerun of the second replaces its own files and still keeps the first one's; --clean
    # removes them.
    assert simulate(second, out, "--plot") == 0
    assert (out / "first.png").is_file()
    assert simulate(second, out, "--plot", "--clean") == 0
    assert not (out / "first.png").exists() and not (out / "runs" / "first__A.csv").exists()
    assert set(json.loads((out / MANIFEST).read_text())["files"]) == {n for n in expected if "second" in n}


def test_a_manifest_of_an_earlier_version_without_owners_keeps_the_old_rule(tmp_path, capsys):
    # Every file it lists counts as this run's: the ones it no longer writes are removed.
    out = tmp_path / "out"
    assert simulate(scenario(tmp_path, "A", "B"), out) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    del manifest["owners"]
    (out / MANIFEST).write_text(json.dumps(manifest))
    assert simulate(scenario(tmp_path, "A"), out) == 0
    assert "removed 1 file(s) of the earlier run that this run does not write: runs/mine__B.csv" in (
        capsys.readouterr().out
    )
    assert not (out / "runs" / "mine__B.csv").exists()


def test_a_folder_of_other_files_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / "notes.txt").write_text("keep")
    (out / "runs" / "old__X.csv").write_text("an earlier version's output")
    assert simulate(scenario(tmp_path, "A"), out) == 1
    assert f"{out}: the folder is not empty and holds no {MANIFEST}" in capsys.readouterr().err
    assert simulate(scenario(tmp_path, "A"), out, "--overwrite") == 0
    assert (out / "notes.txt").read_text() == "keep" and (out / "runs" / "old__X.csv").exists()
    assert (out / "runs" / "mine__A.csv").exists()


def test_a_file_of_ours_that_the_manifest_does_not_list_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert simulate(scenario(tmp_path, "A"), out) == 0
    (out / "runs" / "mine__B.csv").write_text("someone else's")
    assert simulate(scenario(tmp_path, "A", "B"), out) == 1
    assert "runs/mine__B.csv exist(s) but" in capsys.readouterr().err
    assert (out / "runs" / "mine__B.csv").read_text() == "someone else's"


def test_a_hostile_manifest_removes_nothing_but_our_own_files(tmp_path):
    out = tmp_path / "out"
    assert simulate(scenario(tmp_path, "A"), out) == 0
    outside = tmp_path / "outside.csv"
    outside.write_text("keep")
    (out / "notes.txt").write_text("keep")
    (out / MANIFEST).write_text(
        json.dumps(
            {
                "files": [
                    "../outside.csv",
                    str(outside),
                    "notes.txt",
                    "runs/../../outside.csv",
                    "runs/mine__A.csv",
                    "mine_metrics.json",
                    "mine.mat",
                ]
            }
        )
    )
    assert simulate(scenario(tmp_path, "A"), out) == 0
    assert outside.read_text() == "keep" and (out / "notes.txt").read_text() == "keep"


def test_a_failed_write_leaves_the_earlier_file_whole(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert simulate(scenario(tmp_path, "A"), out) == 0
    before = (out / "runs" / "mine__A.csv").read_bytes()
    real = np.savetxt

    def disk_full(f, data, **kwargs):
        real(f, data[: len(data) // 2], **kwargs)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savetxt", disk_full)
    capsys.readouterr()
    assert simulate(scenario(tmp_path, "A"), out) == 1
    err = capsys.readouterr().err
    assert (
        f"{out / 'runs' / 'mine__A.csv'}: cannot be written: No space left on device; 0 of 3 files were written"
        in err
    )
    assert (out / "runs" / "mine__A.csv").read_bytes() == before
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]
    # The manifest still lists everything the interrupted run may have written.
    assert "runs/mine__A.csv" in json.loads((out / MANIFEST).read_text())["files"]


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("--threads", "-1", "argument --threads: '-1' is not allowed: must be an integer from 1 to 4096"),
        ("--threads", "two", "argument --threads: 'two' is not allowed"),
        (
            "--rate",
            "1e-320",
            "argument --rate: '1e-320' is not allowed: must be 0 (every step) or a finite number >= 0.001 Hz",
        ),
        ("--rate", "nan", "argument --rate: 'nan' is not allowed"),
        ("--rate", "-5", "argument --rate: '-5' is not allowed"),
    ],
)
def test_bad_run_options_are_named(tmp_path, capsys, no_runs, option, value, message):
    with pytest.raises(SystemExit) as info:
        simulate(scenario(tmp_path, "A"), tmp_path / "out", option, value)
    assert info.value.code == 2
    assert message in capsys.readouterr().err


def test_the_python_api_checks_the_rate_and_the_folder_too(tmp_path):
    results = reproduce.run_experiments([scenario(tmp_path, "A")])
    with pytest.raises(reproduce.OutputError, match="the folder is not empty"):
        (tmp_path / "busy").mkdir()
        (tmp_path / "busy" / "x").write_text("")
        reproduce.write_outputs(results, tmp_path / "busy", plot=False)
    with pytest.raises(oc.InvalidInputError, match=r"rate = 1e-320 is not allowed"):
        reproduce.write_outputs(results, tmp_path / "new", plot=False, rate=1e-320)
    written = reproduce.write_outputs(results, tmp_path / "new", plot=False, rate=0)
    assert [p.name for p in written] == ["mine__A.csv", "reproduction.mat", "metrics.json"]
    path = tmp_path / "new" / "runs" / "mine__A.csv"
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    assert rows.shape == (101, 35)  # the state, control, reference, s, gain, ship, payload force
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t [s]", "x [m]", "y [m]"] and header[-1] == "payload_fz [N]"
    from scipy.io import loadmat

    run = loadmat(tmp_path / "new" / "reproduction.mat", simplify_cells=True)["mine"]["A"]
    assert run["units"]["ddz"] == "m/s^2" and run["metric_units"]["max_fx"] == "N"
    assert np.array_equal(run["payload_fy"], rows[:, -2])


@pytest.mark.parametrize(
    "options, message",
    [
        (["--duration", "-1"], "argument --duration: '-1' is not allowed: must be a number from 15 to 600 s"),
        (["--duration", "1e9"], "argument --duration: '1e9' is not allowed"),
        (
            ["--sway-deg", "0"],
            "argument --sway-deg: '0' is not allowed: must be a number from -60 to -0.1 or from 0.1 to 60 degrees",
        ),
        (["--sway-deg", "nan"], "argument --sway-deg: 'nan' is not allowed"),
    ],
)
def test_bad_swing_options_are_named(capsys, options, message):
    # They used to end in ValueError, IndexError (no zero crossing to time) or a 44 TiB allocation.
    with pytest.raises(SystemExit) as info:
        cli.main(["swing", *options])
    assert info.value.code == 2
    assert message in capsys.readouterr().err


# --- every writer goes through the same guard (issue 21) -------------------------------------

CAMPAIGN = campaign_text(
    """
[campaign]
seed = 3
limits = { rmse_after_arrival_x = 0.1 }
[campaign.grid]
"ship.hs" = [0.5, 2.0]
"ship.tp" = [6.0, 9.0]
""",
    title="guarded",
    duration=12.0,
    n_components=20,
)


@pytest.fixture
def finished_campaign(tmp_path):
    path = tmp_path / "guarded.toml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    assert cli.main(["campaign", str(path), "--out", str(out), "--no-plots"]) == 0
    return path, out


@pytest.mark.parametrize(
    "name",
    [
        "summary.csv",
        "exceedance.csv",
        "comparison.csv",
        "limits.csv",
        "paired_TP-SMC_vs_TP-PD.png",
        "limit_diagram_TP-SMC.png",
    ],
)
@pytest.mark.parametrize("dangling", [False, True])
def test_a_campaign_report_never_follows_a_link_out_of_its_folder(
    finished_campaign, tmp_path, capsys, name, dangling
):
    path, out = finished_campaign
    outside = tmp_path / "outside" / "target"
    outside.parent.mkdir()
    if not dangling:
        outside.write_text("keep")
    (out / name).unlink(missing_ok=True)
    (out / name).symlink_to(outside)
    capsys.readouterr()
    assert cli.main(["campaign", str(path), "--out", str(out), "--resume"]) == 1
    assert f"{out / name}: would be written outside the output folder" in capsys.readouterr().err
    assert (outside.read_text() == "keep") if not dangling else not outside.exists()


def test_a_rerun_figure_never_follows_a_link_out_of_its_folder(finished_campaign, tmp_path, capsys):
    path, out = finished_campaign
    outside = tmp_path / "elsewhere.png"
    (out / "run_3.png").symlink_to(outside)
    capsys.readouterr()
    assert cli.main(["campaign", str(path), "--out", str(out), "--run", "3", "--plot"]) == 1
    assert "run_3.png: would be written outside the output folder" in capsys.readouterr().err
    assert not outside.exists()


def test_a_full_disk_during_the_report_leaves_the_earlier_tables_whole(
    finished_campaign, capsys, monkeypatch
):
    import pandas as pd

    path, out = finished_campaign
    before = (out / "summary.csv").read_bytes()
    real = pd.DataFrame.to_csv

    def disk_full(self, target, **kwargs):
        real(self.head(1), target, **kwargs)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", disk_full)
    capsys.readouterr()
    assert cli.main(["campaign", str(path), "--out", str(out), "--resume", "--no-plots"]) == 1
    assert f"{out / 'summary.csv'}: cannot be written: No space left on device" in capsys.readouterr().err
    assert (out / "summary.csv").read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.startswith(".summary")]


def test_an_atomic_write_takes_the_umask_without_setting_it(tmp_path, monkeypatch):
    # Setting the umask to read it (as the writer once did) changes it for every thread for a
    # moment; the kernel applies it to the mode the file is opened with instead.
    def umask_is_not_thread_safe(mask):
        raise AssertionError("write_atomic set the umask")

    mask = os.umask(0o027)
    try:
        monkeypatch.setattr(os, "umask", umask_is_not_thread_safe)
        path = write_atomic(tmp_path, "a.txt", lambda f: f.write(b"x"))
    finally:
        monkeypatch.undo()
        os.umask(mask)
    assert path.read_bytes() == b"x" and path.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
