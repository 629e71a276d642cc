"""The model cards' "retrain it" commands: each is a real item of the training queue, whose MODELS list is
the one home of every shipped model's ``simgrasp train`` recipe (GR-ConvNet's 16 channels among them)."""

from __future__ import annotations

import shlex
from pathlib import Path


def test_every_card_retrains_through_the_queue_that_holds_its_recipe(experiment):
    ra, tm = experiment("rectangle_accuracy"), experiment("train_models")
    recipes = dict(tm.MODELS)
    for fname, *_ in ra.SHIPPED:
        stem = Path(fname).stem
        assert stem in recipes, f"{fname} has no recipe in train_models.MODELS"
        for split in ("object", "image"):
            train, install = ra.retrain_commands("data/sim2k", stem, split)
            for cmd in (train, install):
                argv = shlex.split(cmd)
                assert argv[:2] == ["python", "experiments/train_models.py"], cmd
                args = tm.build_parser().parse_args(argv[2:])
                assert (args.data, args.only) == ("data/sim2k", stem), cmd
            assert tm.build_parser().parse_args(shlex.split(train)[2:]).split == split
            assert tm.build_parser().parse_args(shlex.split(install)[2:]).install
