"""The campaign store trusts nothing it did not write: copies, strays, chunks of another campaign
or at another chunk's place, rewritten or bit-flipped chunks are named and refused, and
``--resume`` sets them aside and runs their chunks again; a start killed before its manifest was
renamed is recovered; nothing the store writes follows a symbolic link out of its folder."""

import json
import re
import shutil
import textwrap

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from campaign_files import campaign_text
from offshore_crane import campaign

# The stores under test run short campaigns (seconds), which end before the planned arrival:
# the bits and the files matter here, not the metrics after it.
pytestmark = pytest.mark.filterwarnings("ignore:.*before the planned arrival:UserWarning")

# 24 runs of 8 s at dt = 10 ms in a 30-component sea, 6 chunks of 4: about 0.2 s to run.
CAMPAIGN = campaign_text(
    """
[campaign]
seed = 11
repetitions = 3
chunk_size = 4

[campaign.grid]
"ship.hs" = [0.5, 2.0]
"ship.tp" = [6.0, 9.0]
""",
    title="store",
)


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """The campaign file and a folder holding its whole, untouched store, with its rows."""
    root = tmp_path_factory.mktemp("store")
    path = root / "c.toml"
    path.write_text(textwrap.dedent(CAMPAIGN))
    out = root / "pristine"
    campaign.run_campaign(path, out, progress=False)
    return path, out, campaign.read_results(out)


@pytest.fixture
def copy(stored, tmp_path):
    """A copy of the pristine store to damage."""
    path, out, rows = stored
    target = tmp_path / "out"
    shutil.copytree(out, target)
    return path, target, rows


def chunk(folder, k):
    return folder / "chunks" / f"chunk-{k:06d}.parquet"


def refused_then_resumed(path, out, rows, pattern, set_aside):
    """The damage is named by read_results; --resume sets ``set_aside`` files aside, runs their
    chunks again and ends with the rows of an untouched campaign."""
    with pytest.raises(campaign.CampaignError, match=pattern):
        campaign.read_results(out)
    again = campaign.run_campaign(path, out, resume=True, progress=False)
    assert len(again.set_aside) == set_aside, again.set_aside
    assert len(list((out / "set-aside").iterdir())) == set_aside
    pd.testing.assert_frame_equal(again.results(), rows, check_exact=True)
    return again


def test_an_untouched_store_verifies_and_resumes_to_nothing(copy):
    path, out, rows = copy
    pd.testing.assert_frame_equal(campaign.read_results(out), rows, check_exact=True)
    again = campaign.run_campaign(path, out, resume=True, progress=False)
    assert (again.computed, again.resumed, again.set_aside) == (0, 24, ())


def test_copies_and_strays_are_refused_not_counted(copy):
    path, out, rows = copy
    shutil.copy(chunk(out, 5), out / "chunks" / "chunk-000005 (copy).parquet")
    shutil.copy(chunk(out, 2), out / "chunks" / "chunk-000099.parquet")
    (out / "chunks" / "notes.txt").write_text("mine")
    again = refused_then_resumed(
        path, out, rows, r"chunk-000005 \(copy\).parquet: is not a chunk of this campaign", 3
    )
    assert again.computed == 0  # the real chunks verified: nothing ran again
    assert len(again.results()) == 24


def test_a_chunk_copied_over_another_is_named(copy):
    path, out, rows = copy
    shutil.copy(chunk(out, 1), chunk(out, 4))
    again = refused_then_resumed(
        path, out, rows, r"chunk-000004.parquet: is chunk 1 \(runs 4-7\), not chunk 4 \(runs 16-19\)", 1
    )
    assert again.computed == 4


def test_a_chunk_of_the_same_campaign_with_another_seed_is_named(copy, tmp_path):
    path, out, rows = copy
    other = tmp_path / "other.toml"
    other.write_text(path.read_text().replace("seed = 11", "seed = 12"))
    campaign.run_campaign(other, tmp_path / "other", progress=False)
    shutil.copy(chunk(tmp_path / "other", 3), chunk(out, 3))
    refused_then_resumed(path, out, rows, "chunk-000003.parquet: belongs to another campaign", 1)


@pytest.mark.parametrize("change", ["run ids", "a NaN metric", "an infinite metric", "a status"])
def test_a_rewritten_chunk_is_named_even_with_its_metadata_kept(copy, change):
    path, out, rows = copy
    table = pq.read_table(chunk(out, 2))
    column, value = {
        "run ids": ("run_id", lambda c: pa.array([v + 100 for v in c.to_pylist()], pa.int64())),
        "a NaN metric": ("rmse_x", lambda c: pa.array([float("nan"), *c.to_pylist()[1:]], pa.float64())),
        "an infinite metric": (
            "max_fx",
            lambda c: pa.array([*c.to_pylist()[:-1], float("inf")], pa.float64()),
        ),
        "a status": ("status", lambda c: pa.array(["diverged", *c.to_pylist()[1:]], pa.string())),
    }[change]
    i = table.schema.get_field_index(column)
    changed = table.set_column(i, table.schema.field(i), value(table.column(column)))
    assert changed.column(column).to_pylist() != table.column(column).to_pylist()
    pq.write_table(changed.replace_schema_metadata(table.schema.metadata), chunk(out, 2))
    refused_then_resumed(path, out, rows, "chunk-000002.parquet: was changed after it was written", 1)


def test_a_chunk_with_another_schema_is_named(copy):
    path, out, rows = copy
    table = pq.read_table(chunk(out, 0))
    pq.write_table(
        table.drop_columns(["max_fl"]).replace_schema_metadata(table.schema.metadata), chunk(out, 0)
    )
    # A reader without the campaign file knows the columns through the checksum, which covers
    # their names and types; --resume compares them with the campaign's and names the column.
    with pytest.raises(
        campaign.CampaignError, match=re.escape("chunk-000000.parquet: was changed after it was written")
    ):
        campaign.read_results(out)
    again = campaign.run_campaign(path, out, resume=True, progress=False)
    assert again.set_aside == (
        "chunk-000000.parquet: has other columns or types than this campaign's rows (max_fl)",
    )
    pd.testing.assert_frame_equal(again.results(), rows, check_exact=True)


def test_a_store_of_an_earlier_format_says_so(copy):
    _, out, _ = copy
    manifest = json.loads((out / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps({**manifest, "format": 1}))
    with pytest.raises(campaign.CampaignError, match="format = 1: this version reads store formats 2 and 3"):
        campaign.read_results(out)


def test_a_store_of_format_2_is_read_but_not_resumed(copy):
    # Format 2 numbered runs cell-major: its rows (which hold their own cell and repetition)
    # read as written, but a resume would put this version's runs under its ids.
    path, out, rows = copy
    manifest = json.loads((out / "manifest.json").read_text())
    # Format 2's identity included the repetitions, so a real one differs from this version's:
    # the format is named, not a changed campaign file.
    old = {**manifest, "format": 2, "identity_sha256": "0" * 64}
    (out / "manifest.json").write_text(json.dumps(old))
    with pytest.raises(campaign.CampaignError, match="format = 2: this version stores format 3"):
        campaign.run_campaign(path, out, resume=True, progress=False)
    (out / "manifest.json").write_text(json.dumps({**manifest, "format": 2}))
    pd.testing.assert_frame_equal(campaign.read_results(out), rows, check_exact=True)


@pytest.mark.parametrize("value", ["5", True, 0, 5.0, None])
def test_a_damaged_manifest_count_is_named_with_its_value(copy, value):
    path, out, _ = copy
    manifest = json.loads((out / "manifest.json").read_text())
    (out / "manifest.json").write_text(json.dumps({**manifest, "repetitions": value}))
    with pytest.raises(
        campaign.CampaignError, match=f"repetitions = {re.escape(repr(value))}: must be a whole"
    ):
        campaign.run_campaign(path, out, resume=True, progress=False)


@pytest.mark.parametrize(
    ("chunk_size", "computed", "set_aside"),
    [
        # 2 repetitions are 16 runs, 4 whole chunks of 4: the third repetition is 2 new chunks.
        (4, 8, ()),
        # In chunks of 6 the smaller campaign's last chunk held runs 12-15; with 3 repetitions
        # chunk 2 is runs 12-17: it is set aside and run again whole (12 runs computed).
        (
            6,
            12,
            (
                (
                    "chunk-000002.parquet: holds runs 12-15, chunk 2 when this campaign had another number of "
                    "repetitions; it is now runs 12-17: run again whole"
                ),
            ),
        ),
    ],
)
def test_more_repetitions_on_resume_keep_the_stored_runs(stored, tmp_path, chunk_size, computed, set_aside):
    path, _, rows = stored
    text = path.read_text().replace("chunk_size = 4", f"chunk_size = {chunk_size}")
    three = tmp_path / "three.toml"
    three.write_text(text)
    two = tmp_path / "two.toml"
    two.write_text(text.replace("repetitions = 3", "repetitions = 2"))
    out = tmp_path / "out"
    first = campaign.run_campaign(two, out, progress=False)
    assert first.computed == 16
    # The runs of 2 repetitions are the first 16 of 3: the same ids, the same rows.
    pd.testing.assert_frame_equal(first.results(), rows[rows["run_id"] < 16], check_exact=True)
    more = campaign.run_campaign(three, out, resume=True, progress=False)
    assert (more.computed, more.set_aside) == (computed, set_aside)
    pd.testing.assert_frame_equal(more.results(), rows, check_exact=True)
    assert json.loads((out / "manifest.json").read_text())["repetitions"] == 3
    # Back to fewer (an extension typed too large, say): the runs of the third repetition are
    # set aside, never deleted, and the first 16 are what is stored and read.
    back = campaign.run_campaign(two, out, resume=True, progress=False)
    assert back.set_aside and all(
        "fewer repetitions than the store had" in why or "another number of repetitions" in why
        for why in back.set_aside
    )
    assert back.computed == (0 if chunk_size == 4 else 4)  # chunk 2 is runs 12-15 again
    pd.testing.assert_frame_equal(back.results(), rows[rows["run_id"] < 16], check_exact=True)
    assert len(list((out / "set-aside").iterdir())) == len(set_aside) + len(back.set_aside)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(position=st.floats(0.0, 1.0, exclude_max=True), bit=st.integers(0, 7))
# A flip in a column's name that pyarrow reads but cannot decode (a UnicodeDecodeError escaped
# the store's checks until this example found it).
@example(position=0.3046875, bit=7)
def test_a_single_bit_flip_is_refused_or_harmless(stored, tmp_path_factory, position, bit):
    # Wherever a bit flips, the store either names the chunk or reads exactly the rows written
    # (a flip in the footer's statistics, say, changes nothing that is read).
    _, out, rows = stored
    target = tmp_path_factory.mktemp("flip") / "out"
    shutil.copytree(out, target)
    data = bytearray(chunk(target, 3).read_bytes())
    i = int(position * len(data))
    data[i] ^= 1 << bit
    chunk(target, 3).write_bytes(bytes(data))
    try:
        got = campaign.read_results(target)
    except campaign.CampaignError as e:
        assert "chunk-000003.parquet" in str(e)
    else:
        pd.testing.assert_frame_equal(got, rows, check_exact=True)


@pytest.mark.parametrize(
    "leftovers",
    [["chunks/"], ["chunks/", ".manifest.json.tmp4242"], ["chunks/", ".lock", ".manifest.json.tmp7"]],
)
@pytest.mark.parametrize("resume", [False, True])
def test_a_start_killed_before_its_manifest_was_renamed_is_recovered(stored, tmp_path, leftovers, resume):
    path, _, rows = stored
    out = tmp_path / "out"
    out.mkdir()
    for name in leftovers:
        if name.endswith("/"):
            (out / name).mkdir()
        else:
            (out / name).write_text('{"format": 2, "runs"')  # a manifest cut short
    done = campaign.run_campaign(path, out, resume=resume, progress=False)
    assert done.computed == 24
    pd.testing.assert_frame_equal(done.results(), rows, check_exact=True)


def test_symbolic_links_in_the_store_are_not_followed(copy, tmp_path):
    path, out, _ = copy
    outside = tmp_path / "outside"
    outside.mkdir()
    # A dangling lock link: opening it would create a file outside.
    (out / ".lock").unlink(missing_ok=True)
    (out / ".lock").symlink_to(outside / "created-by-the-lock")
    with pytest.raises(campaign.CampaignError, match=r"\.lock: cannot be opened as the store's lock"):
        campaign.run_campaign(path, out, resume=True, progress=False)
    (out / ".lock").unlink()
    # chunks/ replaced by a link to a folder outside.
    shutil.move(out / "chunks", outside / "chunks")
    (out / "chunks").symlink_to(outside / "chunks")
    with pytest.raises(campaign.CampaignError, match="chunks: is not the store's own folder"):
        campaign.run_campaign(path, out, resume=True, progress=False)
    with pytest.raises(campaign.CampaignError, match="chunks: is a symbolic link"):
        campaign.read_results(out)
    # A chunk that is a link to a file outside: set aside (the link itself), never read.
    (out / "chunks").unlink()
    shutil.move(outside / "chunks", out / "chunks")
    shutil.move(chunk(out, 1), outside / "one.parquet")
    chunk(out, 1).symlink_to(outside / "one.parquet")
    again = campaign.run_campaign(path, out, resume=True, progress=False)
    assert again.computed == 4 and again.set_aside[0].startswith(
        "chunk-000001.parquet: is not a regular file"
    )
    assert sorted(p.name for p in outside.iterdir()) == ["one.parquet"]
