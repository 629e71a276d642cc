"""Model cards (experiments/rectangle_accuracy.py): the "retrain it" commands are real items of the training
queue, whose MODELS list is the one home of every shipped model's ``simgrasp train`` recipe (GR-ConvNet's
16 channels among them); the compute a card states names every machine and the precision."""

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


def test_the_card_states_each_machine_of_a_resumed_run_and_its_precision(experiment):
    ra = experiment("rectangle_accuracy")
    epyc = {"cpu": "AMD EPYC", "isa": "avx512", "cpus": 2, "torch_threads": 1}
    xeon = {"cpu": "Intel Xeon", "isa": "avx2", "cpus": 2, "torch_threads": 1}
    prov = {
        "cpu_seconds": 7200.0,
        "wall_seconds": 9000.0,
        "samples_seen": 1000,
        "machine": dict(xeon, machine="x86_64"),
        "precision": {"chosen": "fp32", "asked": "auto", "native_bf16": False},
    }
    one = ra.training_cost(prov)
    assert "Intel Xeon (avx2), 2 CPUs" in one and "fp32 channels-last (--precision auto)" in one
    assert "AMD" not in one
    run = {
        "epochs": 63,
        "cpu_seconds": 10800.0,
        "machines": [
            dict(epyc, epochs=40, cpu_seconds=7200.0, last_writer_only=True),
            dict(xeon, epochs=23, cpu_seconds=3600.0),
        ],
        "precision": {"chosen": "bf16", "asked": "auto", "native_bf16": True},
    }
    both = ra.training_cost(dict(prov, run=run))
    assert "the whole run, 63 epochs: 3.00 CPU h" in both
    assert "AMD EPYC (avx512), 2 CPUs, 1 torch threads for 40 epochs, 2.00 CPU h (recorded as" in both
    assert "Intel Xeon (avx2), 2 CPUs, 1 torch threads for 23 epochs, 1.00 CPU h" in both
    assert "bf16 autocast (--precision auto: the CPU computes bf16 natively)" in both
