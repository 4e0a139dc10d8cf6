"""`policies.learned.cards`: what a card says of where its checkpoint is and which code trained it."""

from pathlib import Path

from policies.learned.cards import checkpoint_text, code_text


def test_a_shipped_checkpoint_is_named_by_its_package_path_a_candidate_by_its_own(tmp_path) -> None:
    shipped = Path(__file__).resolve().parents[3] / "policies" / "learned" / "checkpoints" / "gcn.pt"
    assert checkpoint_text(shipped) == "policies/learned/checkpoints/gcn.pt"
    assert checkpoint_text(tmp_path / "gcn.pt") == str((tmp_path / "gcn.pt").resolve())


def test_a_resumed_run_names_every_commit_it_trained_at() -> None:
    assert code_text({"commit": "abc", "dirty": False}) == "commit abc"
    assert code_text({"commit": "abc", "dirty": True}) == "commit abc (with uncommitted changes)"
    assert code_text({"commit": "abc", "dirty": False, "commits": ["abc", "def"]}) == "commit abc, resumed at def"


def test_a_card_says_when_its_runs_did_not_record_their_code() -> None:
    assert (
        code_text({"commit": "abc", "unrecorded": 1}) == "commit abc (1 earlier invocation did not record their code)"
    )
    stand_in = {"commit": "abc", "unrecorded": 2, "stand_in": True}
    assert code_text(stand_in) == "commit abc (the export's: the run's 2 invocations did not record their code)"
    assert code_text({"commit": None, "commits": [None, None]}) == "commit None, resumed at None"  # outside git
