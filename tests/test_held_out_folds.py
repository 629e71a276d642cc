"""A checkpoint's held-out fold is scored only on the dataset it was trained on (simgrasp.nets.evaluate).

A regeneration under the same folder name keeps the sample names, so the fold ids alone matched: the
models of generator 2's data/sim2k were scored "on their held-out fold" of generator 4's (issue 32).
"""

import json
import shutil
from types import SimpleNamespace

import pytest
from helpers import write_fixture

from simgrasp.data import open_dataset
from simgrasp.data.splits import dataset_split
from simgrasp.errors import SimgraspError
from simgrasp.nets.evaluate import held_out_folds

FRACTIONS = [0.6, 0.2, 0.2]
MANIFEST = {"status": "complete", "seed": 0, "generator_version": "2", "config": {"seed": 0, "candidates": 8}}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A fixture dataset with a manifest, and a checkpoint stand-in that records it and its test fold."""
    root = tmp_path_factory.mktemp("held_out") / "data"
    write_fixture(root, n=10, n_objects=5)
    (root / "manifest.json").write_text(json.dumps(MANIFEST))
    reader = open_dataset(str(root))
    ids = [reader.sample_ids[i] for i in dataset_split(reader, "object", FRACTIONS, 0)["test"]]
    split = {"mode": "object", "fractions": FRACTIONS, "seed": 0, "test_ids": ids}
    ck = SimpleNamespace(provenance={"split": split, "dataset_manifest": {k: v for k, v in MANIFEST.items()}})
    return root, ck


def test_the_dataset_it_was_trained_on_gives_its_folds(trained):
    root, ck = trained
    _, folds = held_out_folds(str(root), "ck.pt", ck)
    assert len(folds["test"]) == len(ck.provenance["split"]["test_ids"])


def test_a_regeneration_under_the_same_name_is_refused_though_the_fold_ids_match(trained, tmp_path):
    root, ck = trained
    other = tmp_path / "data"
    shutil.copytree(root, other)
    (other / "manifest.json").write_text(json.dumps({**MANIFEST, "generator_version": "4"}))
    with pytest.raises(SimgraspError, match="not the dataset .* generator_version differ .* generator 2 then, 4 here"):
        held_out_folds(str(other), "ck.pt", ck)
